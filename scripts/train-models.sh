#!/usr/bin/env bash
# Reproduces the shipped part-agnostic grasp model (data/models/part_agnostic.json) and
# docs/grasping.md's leave-one-part-out table: grasp trials of every zoo part in the simulated cell,
# each part drawn with the dimension seeds SEEDS (other instances than the evaluations of docs/grasping.md
# use), PILES piles of COUNT objects per seed (`binpick train --collect-only`), all in one
# training set; then `binpick train --leave-one-part-out` on it and the model saved.
# Usage: scripts/train-models.sh [OUT_DIR]   (default: build/models; the model goes to data/models/)
# Environment: PARTS (default: every zoo family), SEEDS (default "11 12"), PILES (3), COUNT (12),
# THREADS (2), MODEL (default: data/models/part_agnostic.json), BIN (default: build/binpick),
# CELL (the cell in data/cells/ the trials run in, default: default; its gripper is the
# model's: CELL=baxter_left MODEL=data/models/baxter_left.json trains one for Baxter's hand).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${BIN:-$root/build/binpick}"
out="${1:-$root/build/models}"
model="${MODEL:-$root/data/models/part_agnostic.json}"
[[ -x "$bin" ]] || { echo "train-models: build first (bash scripts/setup.sh)" >&2; exit 1; }
mkdir -p "$out/cells" "$(dirname "$model")"
# shellcheck source=zoo-cells.sh
source "$root/scripts/zoo-cells.sh"
all="$out/trials.jsonl"
rm -f "$all"
for part in ${PARTS:-$zoo}; do
  for seed in ${SEEDS:-11 12}; do
    cell_for "$part" "$seed" "$out"
    trials="$out/${CELL:+${CELL}_}${part}_$seed.jsonl"
    rm -f "$trials"
    # A part with no feasible grasp in these piles makes train exit 2: it adds no trials.
    "$bin" train --cell "$cell" --collect-only --trials-file "$trials" --piles "${PILES:-3}" --count "${COUNT:-12}" \
      --seed "$seed" --threads "${THREADS:-2}" >"${trials%.jsonl}.log" 2>&1 || true
    [[ -f "$trials" ]] && cat "$trials" >>"$all"
    echo "$part seed $seed: $( [[ -f "$trials" ]] && wc -l <"$trials" || echo 0) trials" >&2
  done
done
"$bin" train --cell "$root/data/cells/${CELL:-default}.yaml" --no-simulation --trials-file "$all" --leave-one-part-out \
  --seed 1 --out "$model"
