#!/usr/bin/env bash
# Reproduces docs/view_planning.md's view-planning table over the parts zoo: for every part and seed, a pile
# of COUNT objects and PICKS picks (the highest object each time, as the simulator picks), once
# captured from planned views (with the oracle: a capture from every kept candidate) and once
# from the cell's fixed pose: the same pile and the same picks. Per pile, over the frames after
# the first: occluded cells revealed by the planned and by the fixed view (both against the map
# of the planned frames before), the oracle's, the rank correlation of the predictions, and
# recognition recall (`binpick eval --mode incremental`: objects found / objects in the bin)
# from the planned and from the fixed captures. Then the totals.
# With LOOP_SEEDS, then the closed loop (`binpick run`, the shipped part-agnostic model) on a
# pile of COUNT per part and seed, planned and fixed views: steps and picks until the pile ends,
# objects left, bin emptied.
# Usage: scripts/evaluate-views.sh [OUT_DIR]   (default: build/view-eval)
# Environment: PARTS (default: every zoo family), SEEDS (default "1 2 ... 10"), COUNT (20),
# PICKS (4), LOOP_SEEDS (default: none), THREADS (2), BIN (build/binpick). Needs jq.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${BIN:-$root/build/binpick}"
out="${1:-$root/build/view-eval}"
[[ -x "$bin" ]] || { echo "evaluate-views: build first (bash scripts/setup.sh)" >&2; exit 1; }
command -v jq >/dev/null || { echo "evaluate-views: needs jq (apt-get install jq)" >&2; exit 1; }
mkdir -p "$out"
# shellcheck source=zoo-cells.sh
source "$root/scripts/zoo-cells.sh"
parts=${PARTS:-$zoo}
seeds=${SEEDS-1 2 3 4 5 6 7 8 9 10}  # SEEDS="" with LOOP_SEEDS: the loops only
count=${COUNT:-20}
picks=${PICKS:-4}
threads=${THREADS:-2}

run() {  # log command...
  local log=$1
  shift
  "$@" >>"$log" 2>&1 || { cat "$log" >&2; exit 1; }
}

rows="$out/rows.jsonl"
: >"$rows"
printf '| part | seed | revealed planned / fixed | ratio | oracle share | rank corr. | recall planned / fixed |\n|---|---|---|---|---|---|---|\n'
for part in $parts; do
  for seed in $seeds; do
    cell_for "$part" "$seed" "$out"
    base="$out/${part}_$seed"
    for kind in planned fixed; do
      seq="${base}_$kind"
      flags=()
      [[ $kind == planned ]] && flags=(--view-oracle)
      if [[ ! -f "$seq/sequence.json" ]]; then
        run "$seq.log" "$bin" simulate --cell "$cell" --count "$count" --picks "$picks" --seed "$seed" --out "$seq" \
          --threads "$threads" --force "${flags[@]}"
      fi
      [[ -f "$seq/eval.json" ]] || run "$seq.log" "$bin" eval --sequence "$seq" --mode incremental --threads "$threads" --out "$seq/eval.json"
    done
    jq -cn --arg part "$part" --argjson seed "$seed" \
      --slurpfile planned "${base}_planned/eval.json" --slurpfile fixed "${base}_fixed/eval.json" \
      --slurpfile views <(jq -s 'map(select(.view) | .view)' "${base}_planned"/frame_*.json) '
      def recall(e): (e.frames | map(select(.frame > 0))) as $f | (($f | map(.found) | add) / ($f | map(.objects) | add));
      ($views[0]) as $v |
      {part: $part, seed: $seed,
       revealed: ($v | map(.revealed) | add), fixed: ($v | map(.revealed_by_fixed) | add),
       oracle: ($v | map(.oracle) | add), predicted: ($v | map(.predicted) | add),
       rank_correlation: ($v | map(.rank_correlation | select(. != null)) | if length > 0 then add / length else null end),
       recall_planned: recall($planned[0]), recall_fixed: recall($fixed[0])}' >>"$rows"
    tail -n 1 "$rows" | jq -r '
      def r: . * 100 | round / 100 | tostring;
      "| \(.part) | \(.seed) | \(.revealed) / \(.fixed) | \(if .fixed > 0 then .revealed / .fixed | r else "-" end) | " +
      "\(if .oracle > 0 then .revealed / .oracle | r else "-" end) | \(if .rank_correlation then .rank_correlation | r else "-" end) | " +
      "\(.recall_planned | r) / \(.recall_fixed | r) |"'
  done
done
[[ ! -s $rows ]] || jq -rs '
  def r: . * 100 | round / 100 | tostring;
  def median: sort | if length % 2 == 1 then .[length / 2 | floor] else (.[length / 2 - 1] + .[length / 2]) / 2 end;
  "\nPiles: \(length). Revealed, planned / fixed: \(map(.revealed) | add) / \(map(.fixed) | add) = " +
  "\((map(.revealed) | add) / (map(.fixed) | add) | r); worst pile \(map(select(.fixed > 0) | .revealed / .fixed) | min | r); " +
  "piles below 1.0: \(map(select(.revealed < .fixed)) | length).\n" +
  "Share of the oracle: \((map(.revealed) | add) / (map(.oracle) | add) | r); median rank correlation " +
  "\(map(.rank_correlation | select(. != null)) | median | r).\n" +
  "Recall, planned / fixed: median \(map(.recall_planned) | median | r) / \(map(.recall_fixed) | median | r); " +
  "piles where planned < fixed: \(map(select(.recall_planned < .recall_fixed)) | length)."' "$rows"

[[ -n ${LOOP_SEEDS:-} ]] || exit 0
loops="$out/loops.jsonl"
: >"$loops"
printf '\n| part | seed | steps planned / fixed | picks planned / fixed | left planned / fixed |\n|---|---|---|---|---|\n'
for part in $parts; do
  for seed in $LOOP_SEEDS; do
    cell_for "$part" "$seed" "$out"
    base="$out/loop_${part}_$seed"
    for kind in planned fixed; do
      flags=()
      [[ $kind == fixed ]] && flags=(--fixed-view)
      [[ -f "${base}_$kind.json" ]] || run "${base}_$kind.log" "$bin" run --cell "$cell" --model "$root/data/models/part_agnostic.json" \
        --count "$count" --seed "$seed" --threads "$threads" --out "${base}_$kind.json" "${flags[@]}"
    done
    jq -cn --arg part "$part" --argjson seed "$seed" --slurpfile p "${base}_planned.json" --slurpfile f "${base}_fixed.json" \
      '{part: $part, seed: $seed, steps: [$p[0].steps | length, $f[0].steps | length], picks: [$p[0].picks, $f[0].picks],
        left: [$p[0].remaining, $f[0].remaining]}' >>"$loops"
    tail -n 1 "$loops" | jq -r '"| \(.part) | \(.seed) | \(.steps | join(" / ")) | \(.picks | join(" / ")) | \(.left | join(" / ")) |"'
  done
done
jq -rs '"\nLoops: \(length). Steps planned / fixed: \(map(.steps[0]) | add) / \(map(.steps[1]) | add); picks \(map(.picks[0]) | add) / " +
  "\(map(.picks[1]) | add); objects left \(map(.left[0]) | add) / \(map(.left[1]) | add); bins emptied " +
  "\(map(select(.left[0] == 0)) | length) / \(map(select(.left[1] == 0)) | length)."' "$loops"
