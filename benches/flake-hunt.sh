#!/usr/bin/env bash
# Flake hunt (issue 16): runs the whole suite (`cargo test --release`, what CI runs), or only the
# named test binaries, N times in a row while two busy loops keep the CPUs loaded, and prints how
# many runs failed. A failed run's output is kept under $FLAKE_LOG (default target/flake-hunt/)
# as run-K.log for diagnosis.
# Usage: benches/flake-hunt.sh [N=20] [TEST_BINARY...]   e.g. benches/flake-hunt.sh 10 hil report
# Everything runs under `nice -n ${FLAKE_NICE:-19}` (the busy loops too, so they compete with the
# suite as equals without taking the machine from anyone else).
# FLAKE_LOAD_1 / FLAKE_LOAD_2: a command that is CPU-bound on one core (e.g. a fuzzer) to run as
# that load instead of an idle spin, so the loaded cycles do useful work; when it ends, the load
# goes on as a busy loop. Each load runs in its own process group, stopped with the hunt.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-20}
shift || true
targets=()
for t in "$@"; do targets+=(--test "$t"); done
what=${*:-the whole suite}
nice_level=${FLAKE_NICE:-19}
log=${FLAKE_LOG:-target/flake-hunt}
mkdir -p "$log"
# Build first so every timed run is a test run, not a compile.
nice -n "$nice_level" cargo test --release --no-run --quiet "${targets[@]}"
loops=()
stop_loops() {
  for pid in "${loops[@]}"; do kill -- "-$pid" 2>/dev/null || kill "$pid" 2>/dev/null || true; done
  for pid in "${loops[@]}"; do wait "$pid" 2>/dev/null || true; done
  loops=()
}
trap stop_loops EXIT
for k in 1 2; do
  var=FLAKE_LOAD_$k
  setsid nice -n "$nice_level" bash -c "${!var:-}"$'\n''while :; do :; done' &
  loops+=($!)
done
failures=0
total_s=0
for k in $(seq 1 "$n"); do
  t0=$(date +%s.%N)
  if nice -n "$nice_level" cargo test --release --quiet "${targets[@]}" >"$log/run-$k.log" 2>&1; then
    status=ok
    rm -f "$log/run-$k.log"
  else
    status=FAILED
    failures=$((failures + 1))
  fi
  t1=$(date +%s.%N)
  s=$(python3 -c "print(f'{$t1-$t0:.1f}')")
  total_s=$(python3 -c "print(f'{$total_s+$s:.1f}')")
  echo "run $k/$n: $status in ${s} s"
  if [ "$status" = FAILED ]; then
    grep -E "^test .* FAILED|panicked|^error" "$log/run-$k.log" | head -5 | sed 's/^/    /'
  fi
done
echo "flake-hunt ($what): $failures/$n runs failed under two busy loops (total ${total_s} s, logs of failures in $log)"
[ "$failures" -eq 0 ]
