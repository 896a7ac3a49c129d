#!/usr/bin/env bash
# Set up, build, and run the whole test suite with ctest.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BINPICK_BUILD_DIR:-$root/build}
"$root/scripts/setup.sh"
ctest --test-dir "$build_dir" --output-on-failure -j "${BINPICK_JOBS:-$(nproc)}"
