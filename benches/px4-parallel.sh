#!/usr/bin/env bash
# PX4 SITL throughput, two instances against one (issue 13 item 7): flies the same N hover cases
# (campaigns/px4-sitl.yaml's sequence) once on one PX4 rig (--jobs 1) and once on a pool of two
# PX4 rigs, each PX4 started by rflysat, and prints cases per minute of each and their ratio
# (goal >= 1.8x). Printed, never asserted: the figure depends on the machine and on its load.
#
#   benches/px4-parallel.sh [N]        # N cases (default 4)
#
# Environment: BIN (default target/release/rflysat, built here unless given), PX4 (default
# ../shared/px4-sitl), INSTANCE (default 252: PX4 instances INSTANCE and INSTANCE+1, outside the
# blocks tests/px4_sitl.rs gives its processes (0-251), so their ports never meet).
# Exit 0 when both runs completed, 1 otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-4}
px4=${PX4:-../shared/px4-sitl}
i0=${INSTANCE:-252}
i1=$((i0 + 1))
if [ ! -x "$px4/bin/px4" ]; then
  echo "no PX4 SITL build at $px4 (set PX4=DIR)" >&2
  exit 1
fi
if [ -z "${BIN:-}" ]; then
  nice cargo build --release --quiet
  BIN=target/release/rflysat
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

write_campaign() { # FILE RIG...
  local f=$1
  shift
  {
    echo "name: PX4 throughput benchmark"
    echo "id: px4-parallel"
    echo "defaults: {mode: hil, seed: 1, max_time_s: 50}"
    echo "frames: [rflysim-quadx-default]"
    echo "sequences:"
    echo "  hover:"
    echo "    - wait: {s: 8}"
    echo "    - arm"
    echo "    - takeoff: {alt_m: 2.5}"
    echo "    - wait_until: {condition: {altitude_above: {alt_m: 2.2}}, timeout_s: 15}"
    echo "    - wait: {s: 10}"
    echo "    - land"
    echo "    - wait: {s: 2}"
    echo "cases:"
    for k in $(seq 1 "$n"); do
      echo "  - {id: HOVER-$k, frame: rflysim-quadx-default, faults: [], sequence: hover}"
    done
    echo "rigs:"
    for i in "$@"; do
      echo "  - {name: px4-$i, transport: tcp, address: \"127.0.0.1:$((4560 + i))\", autopilot: px4, connect_timeout_s: 60}"
    done
    echo "gates: {no_fall: true, mission_completed: true}"
  } >"$f"
}

fly() { # NAME CAMPAIGN JOBS -> prints seconds
  local start end rc=0
  start=$(date +%s.%N)
  "$BIN" run "$2" --px4 "$px4" --jobs "$3" --out "$tmp/$1" --quiet || rc=$?
  end=$(date +%s.%N)
  if [ "$rc" -ne 0 ]; then
    echo "$1: rflysat run exited $rc" >&2
    return 1
  fi
  echo "$end - $start" | bc -l
}

write_campaign "$tmp/one.yaml" "$i0"
write_campaign "$tmp/two.yaml" "$i0" "$i1"
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) (shared: other work changes the figure)"
one_s=$(fly one "$tmp/one.yaml" 1)
two_s=$(fly two "$tmp/two.yaml" 2)
# PX4's own CPU time per case, from results.json (rig_run.px4_cpu_s).
cpu() {
  python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); c=[x["rig_run"].get("px4_cpu_s") or 0 for x in r["cases"]]; print("%.1f" % sum(c))' "$tmp/$1/results.json"
}
printf '%d hover cases, 1 PX4 instance : %6.1f s wall, %5.2f cases/min, PX4 CPU %s s\n' \
  "$n" "$one_s" "$(echo "60 * $n / $one_s" | bc -l)" "$(cpu one)"
printf '%d hover cases, 2 PX4 instances: %6.1f s wall, %5.2f cases/min, PX4 CPU %s s\n' \
  "$n" "$two_s" "$(echo "60 * $n / $two_s" | bc -l)" "$(cpu two)"
printf 'throughput, 2 instances vs 1: %.2fx (goal >= 1.8x)\n' "$(echo "$one_s / $two_s" | bc -l)"
echo "machine load after: $(cut -d' ' -f1-3 /proc/loadavg)"
