#!/usr/bin/env bash
# Behaviour-preservation check for refactorings (issue #15): flies every shipped campaign that
# runs in SIL and compares each results.json byte for byte with a reference made earlier (by
# the same script, typically from main's binary before the change).
#
#   benches/results-identity.sh record REF_DIR   # write REF_DIR/<campaign>/results.json
#   benches/results-identity.sh check  REF_DIR   # fly again, print identical/DIFFERENT per campaign
#
# Environment: BIN (default: target/release/rflysat, built here unless BIN is given),
# CAMPAIGNS (default below; px4-sitl needs a rig and bench-1000 is a throughput benchmark, both
# are left out), JOBS (default 2). rflysimsafe-dataset reads ../shared/data/rflysimsafe.
# Exit status: 0 every campaign identical, 1 some results.json differs or is missing, 2 usage.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-}
ref=${2:-}
if [ -z "$ref" ] || { [ "$mode" != record ] && [ "$mode" != check ]; }; then
  echo "usage: $0 record|check REF_DIR" >&2
  exit 2
fi
campaigns=${CAMPAIGNS:-"paper-rt safety-margin rflysimsafe-dataset bench-montecarlo"}
jobs=${JOBS:-2}
if [ -z "${BIN:-}" ]; then
  nice cargo build --release --quiet
  BIN=target/release/rflysat
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0
for c in $campaigns; do
  t0=$(date +%s)
  # Exit 1 (a gate failed) is an outcome of the campaign, not of this script.
  rc=0
  nice "$BIN" run "campaigns/$c.yaml" --jobs "$jobs" --out "$tmp/$c" --quiet || rc=$?
  t1=$(date +%s)
  if [ "$rc" -gt 1 ] || [ ! -f "$tmp/$c/results.json" ]; then
    echo "$c: run failed (exit $rc)"
    status=1
    continue
  fi
  if [ "$mode" = record ]; then
    mkdir -p "$ref/$c"
    cp "$tmp/$c/results.json" "$ref/$c/results.json"
    echo "$c: recorded (exit $rc, $((t1 - t0)) s, $(wc -c < "$ref/$c/results.json") bytes, sha256 $(sha256sum "$ref/$c/results.json" | cut -c1-16))"
  elif [ ! -f "$ref/$c/results.json" ]; then
    echo "$c: no reference in $ref"
    status=1
  elif cmp -s "$ref/$c/results.json" "$tmp/$c/results.json"; then
    echo "$c: identical (exit $rc, $((t1 - t0)) s, $(wc -c < "$tmp/$c/results.json") bytes)"
  else
    echo "$c: DIFFERENT — first difference: $(cmp "$ref/$c/results.json" "$tmp/$c/results.json" | head -1)"
    status=1
  fi
done
exit $status
