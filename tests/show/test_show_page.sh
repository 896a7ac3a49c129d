#!/usr/bin/env bash
# `binpick show` for real: a step on the demo capture, its page written, then rendered by
# headless Chromium (Debian's chromium, WebGL in SwiftShader) without a network. The page
# counts the pixels its first frame drew and writes what it drew into its status line; the
# reference is the step's report (its detections, the chosen grasp's two fingers, the next
# view). Exit 77 (ctest: skipped, with the reason) without chromium.
# Usage: test_show_page.sh BINPICK ROOT
set -euo pipefail
bin=$1 root=$2
command -v chromium >/dev/null || { echo "SKIP: chromium not found (Debian package chromium)"; exit 77; }
dir=$(mktemp -d /tmp/binpick-show.XXXXXX)
trap 'rm -rf "$dir"' EXIT
"$bin" step --cell "$root/data/cells/default.yaml" --cloud "$root/data/sequences/demo/frame_000.pcd" --state "$dir/state" \
  --out "$dir/STEP.json" >/dev/null
"$bin" show "$dir/STEP.json" --out "$dir/step.html"
# No network at view time: nothing in the page is fetched.
if grep -Eq '<script[^>]* src=|<link[^>]* href=|https?://[^" ]*\.(js|css)' "$dir/step.html"; then
  echo "FAIL: the page fetches something"; exit 1
fi
chromium --headless --no-sandbox --disable-gpu --use-angle=swiftshader --enable-unsafe-swiftshader --no-first-run \
  --user-data-dir="$dir/profile" --window-size=1000,700 --virtual-time-budget=10000 --dump-dom "file://$dir/step.html" \
  >"$dir/dom.html" 2>"$dir/chromium.log" || { tail -20 "$dir/chromium.log"; echo "FAIL: chromium failed"; exit 1; }
status=$(grep -o '<div id="status">[^<]*</div>' "$dir/dom.html" | sed -e 's/<[^>]*>//g')
echo "page: $status"
detections=$(python3 -c "import json, sys; print(len(json.load(open(sys.argv[1]))['detections']))" "$dir/STEP.json")
[[ $status =~ ^scene\ drawn:\ ([0-9]+)\ of\ ([0-9]+)\ pixels\;\ ([0-9]+)\ points,\ ([0-9]+)\ objects,\ 2\ fingers,\ the\ next\ view$ ]] ||
  { tail -20 "$dir/chromium.log"; echo "FAIL: the page did not draw its scene (status: '$status')"; exit 1; }
drawn=${BASH_REMATCH[1]} pixels=${BASH_REMATCH[2]} points=${BASH_REMATCH[3]} objects=${BASH_REMATCH[4]}
((objects == detections)) || { echo "FAIL: $objects objects drawn, the report has $detections"; exit 1; }
((points > 50000)) || { echo "FAIL: $points points of the capture"; exit 1; }
# The bin, the parts and the table fill a quarter of the view (142k-170k of 557k-613k pixels,
# as the window's viewport varies); an empty canvas draws none.
((drawn * 8 > pixels)) || { echo "FAIL: $drawn of $pixels pixels drawn"; exit 1; }
echo "PASS: $objects objects, the grasp and the next view drawn over $points points ($drawn of $pixels pixels)"
