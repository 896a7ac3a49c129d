#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 60) on its corpus; new inputs go to a
# scratch corpus under the build folder, findings (crash-*, timeout-*, oom-*) to
# BUILD/fuzz-findings/TARGET/. Exits non-zero when a target finds something.
# Needs the fuzz build: CXX=clang++ cmake -S . -B build-asan -DBINPICK_SANITIZE=address,undefined -DBINPICK_FUZZ=ON
# Usage: tests/fuzz/run.sh [SECONDS]   (BINPICK_FUZZ_BUILD_DIR: default build-asan)
#        tests/fuzz/run.sh --seeds      rewrites the generated seeds of the corpus
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${BINPICK_FUZZ_BUILD_DIR:-$root/build-asan}
corpus=$root/tests/fuzz/corpus
if [[ ${1:-} == --seeds ]]; then
  exec "$build/tests/fuzz/fuzz_make_seeds" "$corpus"
fi
seconds=${1:-60}
targets=(cell_config step_state view_database discriminator_model json_files pcd)
status=0
for t in "${targets[@]}"; do
  exe=$build/tests/fuzz/fuzz_$t
  [[ -x $exe ]] || { echo "run.sh: $exe not built" >&2; exit 2; }
  scratch=$build/fuzz-corpus/$t findings=$build/fuzz-findings/$t
  mkdir -p "$scratch" "$findings"
  echo "== fuzz_$t: $seconds s"
  # -rss_limit_mb and -malloc_limit_mb: an allocation beyond 2 GiB is a finding (unbounded
  # allocation from a size field); -timeout: an input taking over 10 s is a hang.
  if ! "$exe" "$scratch" "$corpus/$t" -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 \
       -max_len=65536 -artifact_prefix="$findings/" -print_final_stats=1 >"$build/fuzz-$t.log" 2>&1; then
    echo "fuzz_$t: FOUND something, see $build/fuzz-$t.log and $findings/" >&2
    status=1
  fi
  grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|^#[0-9]+.*DONE" "$build/fuzz-$t.log" || true
done
exit $status
