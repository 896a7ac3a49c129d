#!/usr/bin/env bash
# Reproduces docs/recognition.md's recognition table over the parts zoo: for every zoo family (and, when
# ../shared/data is present, two YCB meshes), a spread scene (9 objects) and a pile (20), one
# pick each, noise on, for each seed. The seed draws the part's dimensions (zoo parts), the drop
# and the noise, so every seed is another instance nobody tuned for. Then `binpick eval` with
# the cell's segmenter (or SEGMENTER's: eval_SEGMENTER.json, so segmenters share the sequences),
# and one table row per part and scene: the means over the seeds.
# Usage: scripts/evaluate-recognition.sh [OUT_DIR]   (default: build/recognition-eval)
# Environment: PARTS (default: every zoo family, then the YCB meshes), SEEDS (default "1 2 3"),
# SCENES (default "spread pile"), SEGMENTER (default: the cell's), HYPOTHESES (cvfh, ppf or
# cvfh+ppf; default: the cell's; eval_..._HYPOTHESES.json), SENSORS (sensor profiles, default
# "kinect": the cells' own; e.g. "kinect industrial_structured_light active_stereo
# time_of_flight": a table for each, their sequences in OUT_DIR/SENSOR), THREADS (default 2),
# PIPELINE (binpick, or pcl: the PCL reference pipeline on the same sequences, eval[_SEGMENTER]_pcl.json).
# BIN (default: build/binpick).
# Needs jq (Debian package).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${BIN:-$root/build/binpick}"
out="${1:-$root/build/recognition-eval}"
ycb="$(dirname "$root")/shared/data/objects/ycb"
[[ -x "$bin" ]] || { echo "evaluate-recognition: build first (bash scripts/setup.sh)" >&2; exit 1; }
command -v jq >/dev/null || { echo "evaluate-recognition: needs jq (apt-get install jq)" >&2; exit 1; }
mkdir -p "$out"

# shellcheck source=zoo-cells.sh
source "$root/scripts/zoo-cells.sh"
default_parts="$zoo $ycb_parts"
[[ -n $ycb_parts ]] || echo "evaluate-recognition: $ycb not found, YCB meshes skipped" >&2
parts=${PARTS:-$default_parts}
seeds=${SEEDS:-1 2 3}
scenes=${SCENES:-spread pile}
segmenter=${SEGMENTER:+--segmenter $SEGMENTER}
pipeline=${PIPELINE:+--pipeline $PIPELINE}
hypotheses=${HYPOTHESES:+--hypotheses $HYPOTHESES}

for sensor in ${SENSORS:-kinect}; do
  dir=$out; [[ $sensor != kinect ]] && dir=$out/$sensor
  mkdir -p "$dir"
  [[ -n ${SENSORS:-} ]] && printf '\n%s\n\n' "$sensor"
  printf '| part | scene | AR | MSSD | MSPD | recall | precision | confidently wrong | ambiguous | s/frame |\n|---|---|---|---|---|---|---|---|---|---|\n'
  for part in $parts; do
    for scene in $scenes; do
      count=9; [[ $scene == pile ]] && count=20
      evals=()
      for seed in $seeds; do
        cell_for "$part" "$seed" "$out" "$sensor"
        seq="$dir/${scene}_${part}_$seed"
        if [[ ! -d "$seq" ]]; then
          if ! "$bin" simulate --cell "$cell" --count $count --picks 1 --seed "$seed" --out "$seq" \
            --threads "${THREADS:-2}" >"$seq.log" 2>&1; then
            # A part drawn too large for the bin to hold the scene is passed over, and said so.
            grep -q "do not fit the bin" "$seq.log" || { cat "$seq.log" >&2; exit 1; }
            echo "evaluate-recognition: $scene $part seed $seed passed over: $(tail -1 "$seq.log")" >&2
            continue
          fi
        fi
        # shellcheck disable=SC2086
        result="$seq/eval${SEGMENTER:+_$SEGMENTER}${PIPELINE:+_$PIPELINE}${HYPOTHESES:+_$HYPOTHESES}.json"
        "$bin" eval --sequence "$seq" $segmenter $pipeline $hypotheses --threads "${THREADS:-2}" --out "$result" >>"$seq.log" 2>&1 ||
          { cat "$seq.log" >&2; exit 1; }
        evals+=("$result")
      done
      ((${#evals[@]})) || continue
      jq -rs --arg part "$part" --arg scene "$scene" '
        def mean(f): (map(f) | add / length);
        "| \($part) | \($scene) | " +
        ([mean(.total.ar), mean(.total.ar_mssd), mean(.total.ar_mspd), mean(.total.recall_visible),
          mean(.total.precision), mean(.total.confidently_wrong_share), mean(.total.ambiguous / ([.total.detections, 1] | max)),
          mean(.total.timings_s.recognition / (.frames | length))]
         | map(. * 1000 | round / 1000 | tostring) | join(" | ")) + " |"' "${evals[@]}"
    done
  done
done
