#!/usr/bin/env bash
# Post-injection statistics of the sensor-fault cases, real and simulated, measured one way
# (`rflysat stats`, docs/sensor-faults.md): for ST022-ST029 the data set's HITL case folders
# (HITL ULog sensors + TrueData motion), its SITL case folders (SITL ULogs exist for ST022 and
# ST025 only; the others give the truth response alone) and the SIL flight of
# campaigns/rflysimsafe-dataset.yaml; then the paper's RT001 and RT003 in SIL
# (campaigns/paper-rt.yaml). Prints one markdown table row per flight.
#
#   benches/sensor-stats.sh            # BIN=target/release/rflysat (built here unless BIN is given)
#
# Columns: faulted channel (accel_x for 123544 cases, gyro_z for 123545, mag_x for 123546, the
# axis the fault named otherwise), its noise std before and after the injection, its rate as
# logged, lag-1 autocorrelation, band shares 0..Nyquist; body-rate RMS after the injection
# (true rates), tilt mean/max of the attitude estimate, velocity and position error RMS.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${BIN:-}" ]; then
  nice cargo build --release --quiet
  BIN=target/release/rflysat
fi
ds=../shared/data/rflysimsafe
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
row() { # LABEL CHANNEL PATH
  "$BIN" stats "$3" --json 2>/dev/null | python3 -c '
import json, sys
label, ch = sys.argv[1], sys.argv[2]
s = json.load(sys.stdin); r = s["response"]
c = next((c for c in s["channels"] if c["name"] == ch), None)
f = lambda v, d=3: "–" if v is None or v != v else f"{v:.{d}f}"
noise = [f(c["pre_std"]), f(c["post_std"]), f(c["rate_hz"], 1), f(c["lag1_autocorr"], 2),
         " ".join(f(b[2], 2) for b in c["bands"])] if c else ["–"] * 5
print("| " + " | ".join([label, ch] + noise + [f(r["rate_rms_radps"]), f(r["tilt_mean_deg"], 1)
      + " / " + f(r["tilt_max_deg"], 1), f(r["vel_err_rms_mps"]), f(r["pos_err_rms_m"])]) + " |")
' "$1" "$2" || echo "| $1 | $2 | (no statistics: $("$BIN" stats "$3" 2>&1 >/dev/null | tail -1)) |"
}
channel() {
  case $1 in
    ST02[234]) echo accel_x ;;
    ST02[567]) echo gyro_z ;;
    *) echo mag_x ;;
  esac
}
echo "| flight | channel | std before | std after | rate Hz | lag-1 | band shares | body-rate RMS rad/s | tilt mean / max ° | vel err RMS m/s | pos err RMS m |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for c in ST022 ST023 ST024 ST025 ST026 ST027 ST028 ST029; do
  ch=$(channel $c)
  [ -d "$ds/HITL/$c" ] && row "$c HITL" "$ch" "$ds/HITL/$c"
  [ -d "$ds/SITL/$c" ] && row "$c SITL" "$ch" "$ds/SITL/$c"
  "$BIN" fly campaigns/rflysimsafe-dataset.yaml --case "$c" --trace "$tmp/$c.csv" >/dev/null 2>&1 || true
  row "$c SIL" "$ch" "$tmp/$c.csv"
done
for c in RT001 RT003; do
  "$BIN" fly campaigns/paper-rt.yaml --case "$c" --trace "$tmp/$c.csv" >/dev/null 2>&1 || true
  if [ $c = RT001 ]; then ch=accel_x; else ch=gyro_x; fi
  row "$c SIL" "$ch" "$tmp/$c.csv"
done
