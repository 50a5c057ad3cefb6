#!/usr/bin/env bash
# PX4 SITL throughput, two instances against one (issue 13 item 7): flies the same N hover cases
# (campaigns/px4-sitl.yaml's sequence) once on one PX4 rig (--jobs 1) and once on a pool of two
# PX4 rigs, each PX4 started by rflysat, and prints cases per minute of each and their ratio
# (goal >= 1.8x); then, per case of the one-instance run, the PX4-bound limit (flight seconds per
# CPU second PX4 itself used), rflysat's end-to-end real-time factor as a fraction of it (goal
# >= 0.85) and PX4's start-up time. Printed, never asserted: the figures depend on the machine
# and on its load.
#
#   benches/px4-parallel.sh [N]        # N cases (default 4)
#
# Environment: BIN, PX4 (benches/px4-common.sh), INSTANCE (default 248: PX4 instances INSTANCE
# and INSTANCE+1; a run holds its instances' locks, so another run or test on them is waited for).
# Exit 0 when both runs completed, 1 otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-4}
i0=${INSTANCE:-248}
i1=$((i0 + 1))
# shellcheck source=benches/px4-common.sh
. benches/px4-common.sh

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
# Per case of the one-instance run (one PX4 at a time), from rig_run in results.json: the
# PX4-bound limit (flight s per CPU s PX4 itself used) and rflysat's end-to-end real-time factor
# (flight s per wall s of the flight) as a fraction of it (goal >= 0.85), and PX4's start-up.
python3 - "$tmp/one/results.json" <<'PY'
import json, sys
cases = json.load(open(sys.argv[1]))["cases"]
print("%-9s %8s %7s %8s %9s %8s %10s %10s" % ("case", "flight s", "wall s", "e2e RTF",
      "PX4 CPU s", "limit", "RTF/limit", "start-up s"))
fracs = []
for c in cases:
    r = c.get("rig_run") or {}
    sim, wall, cpu, up = r.get("sim_s"), r.get("wall_s"), r.get("px4_cpu_s"), r.get("px4_startup_s")
    if not (sim and wall and cpu):
        print("%-9s no rig_run figures (%s)" % (c["id"], c.get("verdict")))
        continue
    rtf, limit = sim / wall, sim / cpu
    fracs.append(rtf / limit)
    print("%-9s %8.1f %7.2f %7.1fx %9.2f %7.1fx %10.2f %10.2f" % (c["id"], sim, wall, rtf, cpu,
          limit, rtf / limit, up if up is not None else float("nan")))
if fracs:
    print("end-to-end RTF / PX4-bound limit: mean %.2f, min %.2f (goal >= 0.85)"
          % (sum(fracs) / len(fracs), min(fracs)))
PY
echo "machine load after: $(cut -d' ' -f1-3 /proc/loadavg)"
