#!/usr/bin/env bash
# Monte Carlo benchmark (issue #9): fly campaigns/bench-montecarlo.yaml (one case family,
# 10,000 seeds of ~20 s each) on 2 jobs and print one JSON line: flights, wall_s,
# flights_per_s, crashes, crash rate and its Wilson 95 % interval (from results.json).
# Usage: benches/montecarlo-10k.sh [JOBS]   (default 2). Not part of the test suite.
# Measured 2026-12-15 on the 2-core CI-class machine, idle:
#   {"jobs": 2, "flights": 10000, "errors": 0, "wall_s": 70.81, "flights_per_s": 141.2,
#    "crashes": 825, "crash_rate": 0.0825, "crash_rate_wilson95": [0.0773, 0.0881]}
# (271 s under a load average of ~8 from concurrent builds.)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${1:-2}
cargo build --release --quiet
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
t0=$(date +%s.%N)
target/release/rflysat run campaigns/bench-montecarlo.yaml --jobs "$jobs" --out "$tmp/mc" --quiet || [ $? -le 1 ]
t1=$(date +%s.%N)
python3 - "$tmp/mc/results.json" "$t0" "$t1" "$jobs" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
wall = float(sys.argv[3]) - float(sys.argv[2])
f = r["monte_carlo"][0]
print(json.dumps({
    "campaign": r["campaign"]["id"],
    "jobs": int(sys.argv[4]),
    "flights": f["flights"],
    "errors": f["errors"],
    "wall_s": round(wall, 2),
    "flights_per_s": round(f["flights"] / wall, 1),
    "crashes": f["crashes"],
    "crash_rate": f["crash_rate"],
    "crash_rate_wilson95": [f["crash_rate_interval"]["lo"], f["crash_rate_interval"]["hi"]],
}))
PY
