#!/usr/bin/env bash
# Reproduces docs/grasping.md's picking table: for every zoo part (and, with ../shared/data, the YCB
# meshes), `binpick run` on piles of COUNT objects, one pile per seed (SEEDS, not used for
# training; they also draw the zoo part's dimensions), with the discriminator MODEL and with
# the baseline on the same piles. Per part and policy, from the runs' RUN.json: bins emptied,
# picks held / picks, picks per object, objects left in the bin (+ those knocked out of it),
# fallbacks used, vision + planning seconds per pick.
# Usage: scripts/evaluate-picking.sh [MODEL [OUT_DIR]]
#   (default: data/models/part_agnostic.json, build/picking-eval)
# Environment: PARTS (default: every zoo family, then the YCB meshes), SEEDS (default
# "101 102 103 104 105"), COUNT (20), POLICIES (default "model baseline"), THREADS (2), BIN (build/binpick),
# CELL (the cell in data/cells/ the zoo parts' cells start from: default, ur5, baxter_left).
# Needs jq (Debian package).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${BIN:-$root/build/binpick}"
model="${1:-$root/data/models/part_agnostic.json}"
out="${2:-$root/build/picking-eval}"
[[ -x "$bin" ]] || { echo "evaluate-picking: build first (bash scripts/setup.sh)" >&2; exit 1; }
[[ -f "$model" ]] || { echo "evaluate-picking: $model: model not found (scripts/train-models.sh)" >&2; exit 1; }
command -v jq >/dev/null || { echo "evaluate-picking: needs jq (apt-get install jq)" >&2; exit 1; }
mkdir -p "$out"
# shellcheck source=zoo-cells.sh
source "$root/scripts/zoo-cells.sh"

# The YCB meshes' large bin (60 x 45 cm) has no robot: the default cell's arm, standing as far
# beyond its long side's outer wall (0.24 m) as it stands beside the default bin.
with_robot() {  # cell
  grep -q '^robot:' "$1" && return 0
  printf '\n' >>"$1"
  sed -n '/^robot:/,/^$/p' "$root/data/cells/default.yaml" |
    sed -e "s#\.\./#$root/data/#" -e 's/xyz: \[0, -0.40, 0\]/xyz: [0, -0.475, 0]/' >>"$1"
}

printf '| part | policy | bins emptied | held / picks | picks per object | objects left | fallbacks | vision + planning s/pick |\n'
printf '|---|---|---|---|---|---|---|---|\n'
for part in ${PARTS:-$zoo $ycb_parts}; do
  for policy in ${POLICIES:-model baseline}; do
    args=(--model "$model"); [[ $policy == baseline ]] && args=(--no-model)
    runs=()
    for seed in ${SEEDS:-101 102 103 104 105}; do
      cell_for "$part" "$seed" "$out"
      with_robot "$cell"
      run="$out/${CELL:+${CELL}_}${part}_${policy}_$seed.json"
      if ! "$bin" run --cell "$cell" --count "${COUNT:-20}" --seed "$seed" "${args[@]}" --threads "${THREADS:-2}" \
        --out "$run" >"${run%.json}.log" 2>&1; then
        # A pile too large for the bin (the part's drawn dimensions) is left out and said so.
        grep -q "do not fit the bin" "${run%.json}.log" || { cat "${run%.json}.log" >&2; exit 1; }
        echo "evaluate-picking: $part seed $seed left out: $(grep -o '[0-9]* objects do not fit.*' "${run%.json}.log")" >&2
        continue
      fi
      runs+=("$run")
    done
    (( ${#runs[@]} )) || continue
    jq -rs --arg part "$part" --arg policy "$policy" '
      def sum(f): (map(f) | add);
      "| \($part) | \($policy) | \(sum(.bins_emptied))/\(sum(.piles)) | \(sum(.successes))/\(sum(.picks)) | " +
      "\(sum(.picks) / sum(.objects) * 100 | round / 100) | \(sum(.remaining))" +
      "\(if sum(.spilled // 0) > 0 then " + \(sum(.spilled)) knocked out" else "" end) | \(sum(.fallbacks | add // 0)) | " +
      "\(sum(.vision_planning_seconds_per_pick * .picks) / ([sum(.picks), 1] | max) * 1000 | round / 1000) |"' "${runs[@]}"
  done
done
