#!/usr/bin/env bash
# Reproduces docs/grasping.md's trial table: for every zoo part (its dimensions drawn from SEED), the
# grasp trials of PILES piles of COUNT objects (`binpick train --collect-only`: a grasp drawn
# at random among the feasible ones of an object at its true pose, executed in the simulated
# cell). Per part: trials held / trials, and the seconds it took. A part with few trials has
# few feasible grasps; one with few held has grasps that do not hold it.
# Usage: scripts/evaluate-trials.sh [OUT_DIR]   (default: build/trials-eval)
# Environment: PARTS (default: every zoo family), SEED (1), PILES (2), COUNT (12), THREADS (2), BIN (build/binpick).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${BIN:-$root/build/binpick}"
out="${1:-$root/build/trials-eval}"
[[ -x "$bin" ]] || { echo "evaluate-trials: build first (bash scripts/setup.sh)" >&2; exit 1; }
mkdir -p "$out/cells"
seed=${SEED:-1}
# shellcheck source=zoo-cells.sh
source "$root/scripts/zoo-cells.sh"
printf '| part | held / trials | s |\n|---|---|---|\n'
for part in ${PARTS:-$zoo}; do
  cell_for "$part" "$seed" "$out"
  trials="$out/${part}_$seed.jsonl"
  rm -f "$trials"
  start=$(date +%s)
  # A part with no feasible grasp in these piles makes train exit 2; its row shows 0 trials.
  "$bin" train --cell "$cell" --collect-only --trials-file "$trials" --piles "${PILES:-2}" --count "${COUNT:-12}" \
    --seed "$seed" --threads "${THREADS:-2}" >"$out/${part}_$seed.log" 2>&1 || true
  n=0 held=0
  [[ -f "$trials" ]] && n=$(wc -l <"$trials") && held=$(grep -c '"success":true' "$trials" || true)
  printf '| %s | %d / %d | %d |\n' "$part" "$held" "$n" $(($(date +%s) - start))
done
