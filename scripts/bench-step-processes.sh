#!/usr/bin/env bash
# The cost of a picking step as a robot's software sees it when it runs `binpick step` once
# per capture: whole processes (start-up, loading, the step, saving), over the bundled demo.
# Each round: one full step (a fresh state; the view database given, so nothing is rendered),
# then the incremental steps over frames 1-3. Prints the median wall time of each step over
# ROUNDS rounds (default 5), the ratio incremental / full, and `binpick --version`'s time and
# memory. Usage: scripts/bench-step-processes.sh [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${1:-$root/build}/binpick
rounds=${ROUNDS:-5}
demo=$root/data/sequences/demo
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$bin" views --cell "$demo/cell.yaml" --out "$work/demo.views" > /dev/null 2>&1
median() { sort -n | awk '{v[NR] = $1} END {print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2)}'; }
seconds() {  # wall time of one command, in seconds
  local start end
  start=$(date +%s.%N)
  "$@" > /dev/null 2>&1
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" 'BEGIN {print b - a}'
}
for ((r = 0; r < rounds; ++r)); do
  rm -rf "$work/state"
  for k in 0 1 2 3; do
    seconds "$bin" step --cell "$demo/cell.yaml" --views "$work/demo.views" --cloud "$demo/frame_00$k.pcd" \
      --state "$work/state" >> "$work/step_$k"
  done
  seconds "$bin" --version >> "$work/version"
done
full=$(median < "$work/step_0")
printf 'step 0 (full):        %.3f s\n' "$full"
for k in 1 2 3; do
  m=$(median < "$work/step_$k")
  printf 'step %d (incremental): %.3f s  (%.2f of the full step)\n' "$k" "$m" "$(awk -v a="$m" -v b="$full" 'BEGIN {print a / b}')"
done
printf 'binpick --version:    %.4f s, ' "$(median < "$work/version")"
/usr/bin/time -f '%M KB' "$bin" --version 2>&1 > /dev/null | tail -1
