#!/usr/bin/env bash
# Set up, build, and run the main jobs on the bundled data: simulate a short sequence, then one
# picking step on a bundled capture with the robot of the default cell and the shipped
# part-agnostic grasp model: detections, the chosen grasp, the next view and the picture.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BINPICK_BUILD_DIR:-$root/build}
"$root/scripts/setup.sh"
out=$build_dir/quickstart/sequence
mkdir -p "$(dirname "$out")"
"$build_dir/binpick" simulate --cell "$root/data/cells/default.yaml" \
  --count 9 --picks 2 --seed 1 --out "$out" --force
echo "quickstart: wrote $out:"
ls -l "$out"

quick=$build_dir/quickstart
"$build_dir/binpick" step --cell "$root/data/cells/default.yaml" --cloud "$root/data/sequences/demo/frame_000.pcd" \
  --state "$quick/state" --reset --model "$root/data/models/part_agnostic.json" \
  --out "$quick/STEP.json" --picture "$quick/step.png"
echo "quickstart: the step's report is $quick/STEP.json (detections, grasp, next_view), its picture $quick/step.png"
