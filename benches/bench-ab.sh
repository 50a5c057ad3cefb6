#!/usr/bin/env bash
# Before/after figure of `rflysat bench` in one run, under one load: flies the hover and the
# motor-fault cases with binary A and binary B alternately, REPS rounds (each round `bench
# --runs RUNS` of A then of B), and prints per binary the median real-time factor over the
# rounds, the ratio B/A and the load average before and after. On a shared machine the
# absolute figures move with the load; the ratio measured this way is the comparable one.
#
#   benches/bench-ab.sh OLD_BIN NEW_BIN [REPS] [RUNS]      # defaults: 7 rounds, --runs 3
set -euo pipefail
a=${1:?usage: $0 OLD_BIN NEW_BIN [REPS] [RUNS]}
b=${2:?usage: $0 OLD_BIN NEW_BIN [REPS] [RUNS]}
reps=${3:-7}
runs=${4:-3}
load() { cut -d' ' -f1-3 /proc/loadavg; }
echo "load average before: $(load)"
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
for _ in $(seq "$reps"); do
  echo "A $("$a" bench --json --runs "$runs")" >>"$tmp"
  echo "B $("$b" bench --json --runs "$runs")" >>"$tmp"
done
echo "load average after:  $(load)"
python3 - "$tmp" <<'EOF'
import json, statistics, sys
rows = {"A": [], "B": []}
for line in open(sys.argv[1]):
    k, j = line.split(" ", 1)
    rows[k].append(json.loads(j))
med = {k: {c: statistics.median(r[c]["realtime_factor"] for r in v)
           for c in ("hover", "motor_fault")} for k, v in rows.items()}
for c in ("hover", "motor_fault"):
    a, b = med["A"][c], med["B"][c]
    print(f"{c:<12} A {a:7.0f}x  B {b:7.0f}x  B/A {b / a:.3f}  ({len(rows['A'])} rounds each)")
EOF
