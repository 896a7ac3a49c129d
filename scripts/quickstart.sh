#!/usr/bin/env bash
# Set up, build, and run the main job on the bundled data: simulate a short sequence.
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
