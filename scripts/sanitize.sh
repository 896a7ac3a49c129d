#!/usr/bin/env bash
# The sanitizer builds (clang): every test under AddressSanitizer + UndefinedBehaviorSanitizer
# (with the fuzz targets, each replaying its corpus), then the tests of the parallel parts
# (renderer, view database, point-pair voting, estimator, incremental recognition, view planner, grasp selection)
# under ThreadSanitizer.
# Environment: BINPICK_ASAN_DIR (default build-asan), BINPICK_TSAN_DIR (default build-tsan),
# BINPICK_JOBS (default nproc).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
asan=${BINPICK_ASAN_DIR:-$root/build-asan}
tsan=${BINPICK_TSAN_DIR:-$root/build-tsan}
jobs=${BINPICK_JOBS:-$(nproc)}
export CCACHE_BASEDIR=$root CCACHE_NOHASHDIR=1  # as scripts/setup.sh
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0
export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=$root/tests/sanitizers/tsan.supp

"$root/scripts/setup.sh" >/dev/null  # the packages (and the Release build, which test.sh has done)
CXX=clang++ cmake -S "$root" -B "$asan" -DCMAKE_BUILD_TYPE=Release -DBINPICK_SANITIZE=address,undefined -DBINPICK_FUZZ=ON \
  -DBINPICK_BUILD_BENCHMARKS=OFF -DBINPICK_WITH_PYTHON=OFF
cmake --build "$asan" -j "$jobs"
# (the consumer-project test builds a plain project against the instrumented install tree; the
# fault tests kill the CLI at random moments, which tests the file handling, not the memory; the
# Slurm test tests the job scripts, and its trials under ASan take ten minutes; the service's
# hundred steps take thirteen, and its socket test runs the same request handling; the vendor
# robots' loops take eleven, and RobotCells runs their cells' robots, grippers and grasp choice;
# the learning curve (3.5 min) runs the closed loop the other Picking tests run, once per model,
# and the CLI's PCL reference (3.5 min) runs what PclReference.* run, through the eval command
# Cli.EvalReportsConsistentTotals runs)
ctest --test-dir "$asan" --output-on-failure -j "$jobs" \
  -E "consumer_project|Faults\.|Slurm\.|Cli\.ServeAnswersAHundredSteps|VendorRobotLoop|ClosedLoopLearningCurve|Cli\.EvalOfThePclReference"

CXX=clang++ cmake -S "$root" -B "$tsan" -DCMAKE_BUILD_TYPE=Release -DBINPICK_SANITIZE=thread -DBINPICK_BUILD_BENCHMARKS=OFF \
  -DBINPICK_WITH_SIM=OFF -DBINPICK_WITH_PYTHON=OFF
cmake --build "$tsan" -j "$jobs" --target test_render test_perception test_ppf test_estimator test_incremental test_planning test_grasping
ctest --test-dir "$tsan" --output-on-failure -j "$jobs" -R "Estimator|IncrementalRecognizer|ViewPlanner|GraspSelection|AnyThreadCount"
