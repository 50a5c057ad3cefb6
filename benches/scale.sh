#!/usr/bin/env bash
# Scale benchmark (issue 18): N SIL cases of 30 s (bench-1000's matrix with more seeds) on 2 jobs.
# Prints the peak RSS of the whole `rflysat run` (flying, results, every report; goal < 150 MB)
# and by phase (loaded and expanded, flown: run.json's peak_rss_loaded_mb and peak_rss_mb),
# the flying time (run.json's total_wall_s), the time after flying (results.json + reports) and
# its share of the flying time (goal < 10 %), the time `rflysat report` takes to regenerate the
# reports alone, the sizes of results.json / report.html / junit.xml / flights/, and how long
# headless Chromium takes to load report.html (when chromium is installed).
# The Chromium figure is the page's own clock (performance.now() from navigation start) at the
# load event and at the first frame after it, so the browser's start-up is not counted.
# Usage: benches/scale.sh [N (default 100000, a multiple of 20)] [--no-ulog]
# RFLYSAT_BIN=path measures that binary instead of building this checkout's.
# Disk: each case's ULog is ~0.5-0.7 MB; use --no-ulog for 100,000 cases unless ~60 GB are free.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-100000}
shift || true
extra=("$@")
if [ $((n % 20)) -ne 0 ]; then echo "N must be a multiple of 20" >&2; exit 2; fi
if [ -n "${RFLYSAT_BIN:-}" ]; then
  bin=$(realpath "$RFLYSAT_BIN")
else
  cargo build --release --quiet
  bin=$PWD/target/release/rflysat
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed -e "s/count: 50, start: 1/count: $((n / 20)), start: 1/" -e "s/^id: bench-1000/id: bench-$n/" \
  campaigns/bench-1000.yaml > "$tmp/bench.yaml"
# Wall time and peak RSS (MB) of one command, measured by the parent (rusage of children).
measure() {
  python3 - "$@" <<'EOF'
import resource, subprocess, sys, time
t = time.monotonic()
rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL).returncode
wall = time.monotonic() - t
rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
if rc not in (0, 1):
    sys.exit(f"exit {rc}")
print(f"{wall:.2f} {rss:.1f}")
EOF
}
read -r wall rss < <(measure "$bin" run "$tmp/bench.yaml" --jobs 2 --out "$tmp/out" --quiet "${extra[@]}")
fly=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['total_wall_s'])" "$tmp/out/run.json")
# run.json's peaks: once the campaign is loaded and expanded, and when run.json is written
# (the flying and results.json included, the reports not).
phases=$(python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(f\"loaded {r.get('peak_rss_loaded_mb') or 0:.1f} MB, flown {r.get('peak_rss_mb') or 0:.1f} MB\")" "$tmp/out/run.json")
read -r rep_wall rep_rss < <(measure "$bin" report "$tmp/out/results.json")
size() { du -sh "$1" 2>/dev/null | cut -f1; }
python3 - "$n" "$wall" "$rss" "$fly" "$rep_wall" "$rep_rss" <<'EOF'
import sys
n, wall, rss, fly, rep, rep_rss = sys.argv[1], *map(float, sys.argv[2:])
after = wall - fly
print(f"bench-{n}: 2 jobs, end to end {wall:.1f} s, peak RSS {rss:.1f} MB (goal < 150)")
print(f"  flying {fly:.1f} s; after flying (results.json + reports) {after:.2f} s = {100 * after / fly:.2f} % of flying (goal < 10 %)")
print(f"  rflysat report alone: {rep:.2f} s, peak RSS {rep_rss:.1f} MB")
EOF
echo "  peak RSS by phase (run.json): $phases; the rest is the reports"
echo "  results.json $(size "$tmp/out/results.json"), report.html $(size "$tmp/out/report.html"), junit.xml $(size "$tmp/out/junit.xml"), flights/ $(size "$tmp/out/flights")"
if command -v chromium >/dev/null 2>&1; then
  # A copy of report.html with a few lines that note the page's clock at its load event and at
  # the next frame (the rows and plots laid out) on the root element, read back from the DOM.
  python3 - "$tmp/out/report.html" "$tmp/timed.html" <<'EOF'
import sys
s = open(sys.argv[1], encoding="utf-8").read()
probe = ("<script>addEventListener('load',function(){var t=performance.now();"
         "requestAnimationFrame(function(){var r=document.documentElement;"
         "r.setAttribute('data-load-ms',t.toFixed(0));"
         "r.setAttribute('data-frame-ms',performance.now().toFixed(0));});});</script>")
i = s.rfind("</body>")
open(sys.argv[2], "w", encoding="utf-8").write(s[:i] + probe + s[i:])
EOF
  for run in 1 2 3; do
    t0=$(date +%s.%N)
    timeout 120 chromium --headless --no-sandbox --disable-gpu --dump-dom "file://$tmp/timed.html" > "$tmp/dom.html" 2>/dev/null || true
    t1=$(date +%s.%N)
    load=$(grep -o 'data-load-ms="[0-9]*"' "$tmp/dom.html" | head -n 1 | tr -dc 0-9)
    frame=$(grep -o 'data-frame-ms="[0-9]*"' "$tmp/dom.html" | head -n 1 | tr -dc 0-9)
    echo "  headless Chromium, run $run: load event ${load:-?} ms, first frame after it ${frame:-?} ms (page clock); with the browser's start-up and the DOM dump $(python3 -c "print(f'{$t1-$t0:.2f}')") s ($(wc -c < "$tmp/dom.html") bytes of DOM)"
  done
fi
