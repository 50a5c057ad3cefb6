#!/usr/bin/env bash
# report.html at scale (issue 18 item 2): grows the results of a finished run to N cases by
# repeating its cases under new ids (`ID-rK`, verdicts and fields unchanged; the per-case files
# in flights/ are linked under the new names), regenerates every report with `rflysat report`
# and prints the sizes of results.json, report.html and junit.xml, the report time, and how
# long headless Chromium takes to load report.html: the browser's whole run (start-up
# included) and the page's own navigation-to-load-end time (performance.timing, read after
# the load event from a copy of the page with one timing script appended).
# Usage: benches/report-html.sh RUN_DIR [N (default 10000)]
#   e.g. rflysat run campaigns/bench-1000.yaml --jobs 2 --out /tmp/b1k && benches/report-html.sh /tmp/b1k
set -euo pipefail
cd "$(dirname "$0")/.."
src=${1:?usage: benches/report-html.sh RUN_DIR [N]}
n=${2:-10000}
bin=$PWD/target/release/rflysat
[ -x "$bin" ] || cargo build --release --quiet
tmp=$(mktemp -d)
trap '[ -n "${KEEP:-}" ] || rm -rf "$tmp"' EXIT
mkdir -p "$tmp/out/flights"
python3 - "$src" "$tmp/out" "$n" <<'EOF'
import json, os, sys
src, out, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
r = json.load(open(os.path.join(src, "results.json")))
base = r["cases"]
cases = []
for k in range(-(-n // len(base))):
    for c in base:
        if len(cases) == n:
            break
        c = dict(c)
        old = c["id"]
        if k:
            c["id"] = f"{old}-r{k}"
        c["index"] = len(cases)
        cases.append(c)
        f = os.path.join(src, "flights", old + ".json")
        if os.path.exists(f):
            d = json.load(open(f))
            d["id"] = c["id"]
            with open(os.path.join(out, "flights", c["id"] + ".json"), "w") as w:
                json.dump(d, w)
r["cases"] = cases
r["campaign"]["cases_selected"] = n
r["campaign"]["cases_in_campaign"] = n
with open(os.path.join(out, "results.json"), "w") as w:
    json.dump(r, w, separators=(",", ":"))
EOF
t0=$(date +%s.%N)
"$bin" report "$tmp/out/results.json" > /dev/null 2>"$tmp/report.err" || [ $? -eq 1 ]
t1=$(date +%s.%N)
size() { python3 -c "import os,sys; print(f'{os.path.getsize(sys.argv[1]) / 1e6:.2f} MB')" "$1"; }
echo "report-html: $n cases (from $src), load average $(cut -d' ' -f1-3 /proc/loadavg), rflysat report $(python3 -c "print(f'{$t1-$t0:.2f}')") s"
echo "  results.json (written by this script, compact) $(size "$tmp/out/results.json"), report.html $(size "$tmp/out/report.html") (goal < 5 MB), junit.xml $(size "$tmp/out/junit.xml")"
if ! command -v chromium >/dev/null 2>&1; then
  echo "  chromium not installed: no load time"
  exit 0
fi
chrome() { timeout 120 chromium --headless --no-sandbox --disable-gpu "$@" 2>/dev/null; }
# Browser start-up alone, to read the whole-run figure against.
echo '<!doctype html><title>empty</title>' > "$tmp/empty.html"
t0=$(date +%s.%N); chrome --dump-dom "file://$tmp/empty.html" > /dev/null || true; t1=$(date +%s.%N)
empty=$(python3 -c "print(f'{$t1-$t0:.2f}')")
t0=$(date +%s.%N); chrome --dump-dom "file://$tmp/out/report.html" > "$tmp/dom.html" || true; t1=$(date +%s.%N)
whole=$(python3 -c "print(f'{$t1-$t0:.2f}')")
rows=$(grep -o '<tr' "$tmp/dom.html" | wc -l)
# The page's own timing: a copy with a script that, after the load event, writes
# loadEventEnd - navigationStart into the DOM.
cp "$tmp/out/report.html" "$tmp/out/timed.html"
cat >> "$tmp/out/timed.html" <<'EOF'
<script>window.addEventListener("load",function(){setTimeout(function(){var t=performance.timing;var p=document.createElement("pre");p.id="bench-load-ms";p.textContent=String(t.loadEventEnd-t.navigationStart);document.body.appendChild(p);},0);});</script>
EOF
chrome --virtual-time-budget=10000 --dump-dom "file://$tmp/out/timed.html" > "$tmp/timed.html" || true
ms=$(python3 -c "import re,sys; m=re.search(r'id=\"bench-load-ms\">(\d+)<', open(sys.argv[1]).read()); print(m.group(1) if m else 'n/a')" "$tmp/timed.html")
echo "  headless Chromium: page navigation to load end ${ms} ms (goal < 2000); whole browser run ${whole} s (empty page ${empty} s); $rows table rows in the DOM; load average $(cut -d' ' -f1-3 /proc/loadavg)"
