#!/bin/bash
# Merge the shards of deploy/slurm/campaign.sbatch, write the reports and gate.
#
#   sbatch --dependency=afterany:JOBID --export=ALL,SHARDS=8 deploy/slurm/merge.sbatch RESULTS_DIR
#
# `afterany`, not `afterok`: a shard whose gate failed exits 1, and the merge must still run to
# report it. Exit code: the merge's gate code (0 held, 1 failed, 2 invalid input, 3
# infrastructure: a shard's results are missing or rig errors remain).
#SBATCH --job-name=rflysat-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:20:00
#SBATCH --output=rflysat-merge-%j.out
set -uo pipefail

results=${1:?usage: merge.sbatch RESULTS_DIR}
shards=${SHARDS:-8}
rflysat=${RFLYSAT:-rflysat}

inputs=()
missing=0
for k in $(seq 1 "$shards"); do
    if [ ! -f "$results/shard-$k/results.json" ]; then
        echo "rflysat: infrastructure: $results/shard-$k/results.json is missing (shard $k/$shards did not finish; see rflysat-*_$k.out)" >&2
        missing=1
    fi
    inputs+=("$results/shard-$k")
done
[ "$missing" -eq 0 ] || exit 3

"$rflysat" merge "${inputs[@]}" --out "$results/merged"
code=$?
if [ -f "$results/merged/results.json" ]; then
    # report exits with the gate (0/1) as merge does; anything else is infrastructure.
    "$rflysat" report "$results/merged/results.json" || [ $? -eq 1 ] || exit 3
fi
case "$code" in
    0) echo "rflysat: gate passed" ;;
    1) echo "rflysat: gate FAILED (exit 1): see the FAIL lines above and $results/merged/report.html" ;;
    2) echo "rflysat: invalid input (exit 2)" >&2 ;;
    3) echo "rflysat: infrastructure error (exit 3): rig errors remain or I/O failed" >&2 ;;
esac
exit "$code"
