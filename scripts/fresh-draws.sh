#!/usr/bin/env bash
# Runs the two tests that draw a zoo part, Zoo.RandomPartSpreadOverTheBinIsRecognized (six parts
# spread over the bin) and Sequence.RandomZooPartInAPileOf20IsRecognized (a pile of 20), on
# fresh seeds nobody has seen (BINPICK_TEST_SEED=fresh): the suite runs them on its fixed seed,
# so that a commit's verdict is the same on every run; this measures how often their bounds
# hold on parts nobody tuned for. Prints each draw's line (FAILED: and the failed bounds for a
# draw that fails) and, at the end, the pass rate per test.
# Usage: scripts/fresh-draws.sh [SPREAD_DRAWS [PILE_DRAWS]]   (default 20 and 10)
#        scripts/fresh-draws.sh --repeat EARLIER_OUTPUT
#          the same draws again (a paired comparison of two builds)
# Environment: BUILD (default: build).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
tests="$root/${BUILD:-build}/tests"
[[ -x "$tests/test_zoo" && -x "$tests/test_sequence" ]] || { echo "fresh-draws: build first (bash scripts/setup.sh)" >&2; exit 1; }
# shellcheck disable=SC2034  # read through the nameref t below
spread=(test_zoo Zoo.RandomPartSpreadOverTheBinIsRecognized)
# shellcheck disable=SC2034
pile=(test_sequence Sequence.RandomZooPartInAPileOf20IsRecognized)

run() {  # program filter [PART SEED]: one draw, fresh without PART and SEED
  local out draw=(BINPICK_TEST_SEED=fresh)
  [[ $# -eq 4 ]] && draw=(BINPICK_TEST_PART="$3" BINPICK_TEST_SEED="$4")
  if out=$(cd "$tests" && env "${draw[@]}" "./$1" --gtest_filter="$2" 2>&1); then
    grep " drawn with seed " <<<"$out"
  else
    grep -E " drawn with seed |Failure|Expected|actual" <<<"$out" | sed 's/^/FAILED: /'
    return 1
  fi
}

if [[ ${1:-} == --repeat ]]; then
  [[ -f ${2:-} ]] || { echo "fresh-draws: --repeat needs an earlier output file" >&2; exit 1; }
  for test in spread pile; do
    declare -n t=$test
    passed=0 count=0
    # the draws of this test in the earlier output, in its order
    while read -r part seed; do
      count=$((count + 1))
      run "${t[0]}" "${t[1]}" "$part" "$seed" && passed=$((passed + 1))
    done < <(awk -v name="${t[1]}" '/ drawn with seed /{ line[++n] = $0 } / draws passed$/{ if (index($0, name ": ") == 1) for (i = 1; i <= n; ++i) print line[i]; n = 0 }' "$2" |
             sed -E 's/.*BINPICK_TEST_PART=([a-z_]+) BINPICK_TEST_SEED=([0-9]+).*/\1 \2/')
    echo "${t[1]}: $passed of $count draws passed"
  done
  exit 0
fi
for test in spread pile; do
  declare -n t=$test
  [[ $test == spread ]] && count=${1:-20} || count=${2:-10}
  passed=0
  for ((k = 0; k < count; ++k)); do run "${t[0]}" "${t[1]}" && passed=$((passed + 1)); done
  echo "${t[1]}: $passed of $count draws passed"
done
