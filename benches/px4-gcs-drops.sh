#!/usr/bin/env bash
# PX4's ground-station link under lockstep load: flies the motor-1-stopped case of
# tests/px4_sitl.rs (motor 1 stopped at 5 m; PX4's failure detector says "Failsafe activated"
# about 0.8 s later) N times on real PX4 SITL, `PAR` runs at a time, and prints per run whether
# PX4's failsafe reached results.json, and the machine's UDP receive-buffer overflows
# (/proc/net/snmp Udp RcvbufErrors, all sockets of the machine) over the runs. Printed, never
# asserted: it measures how often PX4's words are lost on the UDP link, and on whose sockets.
#
#   benches/px4-gcs-drops.sh [N] [PAR]    # N runs (default 8), PAR at once (default 2)
#
# Environment: BIN, PX4 (benches/px4-common.sh), INSTANCE (default 240: PX4 instances
# INSTANCE … INSTANCE+PAR-1; a run holds its instances' locks, so another run on them is waited for).
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-8}
par=${2:-2}
i0=${INSTANCE:-240}
# shellcheck source=benches/px4-common.sh
. benches/px4-common.sh

rcvbuf_errors() {
  awk '/^Udp:/ { if (h) { print $6; exit } h = 1 }' /proc/net/snmp
}

write_campaign() { # FILE INSTANCE
  cat >"$1" <<EOF
name: PX4 GCS link drops
id: px4-gcs-drops
defaults: {mode: hil, seed: 1, max_time_s: 45}
frames: [rflysim-quadx-default]
faults:
  motor1_stop: {kind: motor_efficiency, with: {efficiency: [0.0, 1.0, 1.0, 1.0]}}
sequences:
  motor_stop:
    - wait: {s: 8}
    - arm
    - takeoff: {alt_m: 5}
    - wait_until: {condition: {altitude_above: {alt_m: 4.5}}, timeout_s: 15}
    - wait: {s: 2}
    - inject: {fault: motor1_stop}
    - wait: {s: 10}
cases:
  - {id: MOTOR1, frame: rflysim-quadx-default, faults: [motor1_stop], sequence: motor_stop}
rigs:
  - {name: px4-$2, transport: tcp, address: "127.0.0.1:$((4560 + $2))", autopilot: px4, connect_timeout_s: 60}
gates: {no_fall: true}
EOF
}

verdict() { # RESULTS.JSON -> "failsafe" | "NO-FAILSAFE" | "error: ..."
  python3 - "$1" <<'EOF'
import json, sys
try:
    c = json.load(open(sys.argv[1]))["cases"][0]
except Exception as e:
    print("error: %s" % e); sys.exit()
if c.get("verdict") == "error":
    print("error: %s" % c.get("error")); sys.exit()
print("failsafe" if c.get("failsafes") else "NO-FAILSAFE")
EOF
}

# Per-socket drop counters (/proc/net/udp "drops") sampled while the runs fly, so the
# overflows can be told apart: PX4's own sockets (its ground-station port 18570+i, onboard
# port 14580+i) or the others (rflysat's ephemeral ground-station socket).
sampler() {
  python3 - "$tmp/drops" "$tmp/stop" <<'EOF'
import os, sys, time
out, stop = sys.argv[1], sys.argv[2]
peak = {}
while not os.path.exists(stop):
    for name in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            lines = open(name).read().splitlines()[1:]
        except OSError:
            continue
        for l in lines:
            f = l.split()
            key = (int(f[1].split(":")[1], 16), f[9])  # local port, inode
            peak[key] = max(peak.get(key, 0), int(f[-1]))
    time.sleep(0.1)
px4 = sum(d for (p, _), d in peak.items() if 18570 <= p < 18570 + 250 or 14580 <= p < 14580 + 250)
other = sum(d for (p, _), d in peak.items()) - px4
open(out, "w").write("%d %d\n" % (px4, other))
EOF
}

echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
sampler &
sampler_pid=$!
echo "binary: $BIN; UDP receive buffer asked for: see src/hil/link.rs UDP_RECEIVE_BUFFER_BYTES"
before=$(rcvbuf_errors)
missed=0
k=0
while [ "$k" -lt "$n" ]; do
  pids=()
  for j in $(seq 0 $((par - 1))); do
    [ $((k + j)) -lt "$n" ] || break
    d="$tmp/run-$((k + j))"
    mkdir -p "$d"
    write_campaign "$d/c.yaml" $((i0 + j))
    "$BIN" run "$d/c.yaml" --px4 "$px4" --out "$d/out" --quiet >/dev/null 2>&1 &
    pids+=($!)
  done
  for p in "${pids[@]}"; do wait "$p" || true; done
  for j in $(seq 0 $((${#pids[@]} - 1))); do
    v=$(verdict "$tmp/run-$((k + j))/out/results.json")
    echo "run $((k + j + 1)): $v"
    [ "$v" = failsafe ] || missed=$((missed + 1))
  done
  k=$((k + ${#pids[@]}))
done
after=$(rcvbuf_errors)
touch "$tmp/stop"
wait "$sampler_pid" || true
read -r px4_drops other_drops <"$tmp/drops" || true
echo "PX4's failsafe missing in $missed of $n runs; Udp RcvbufErrors $before -> $after (+$((after - before))); drops seen per socket: PX4's sockets ${px4_drops:-?}, others (rflysat's) ${other_drops:-?}"
