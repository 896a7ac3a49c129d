#!/usr/bin/env bash
# docs/recognition.md's side-by-side table of binpick's recognition and the PCL reference pipeline, from
# the evaluations both runs of scripts/evaluate-recognition.sh left in OUT_DIR:
#   bash scripts/evaluate-recognition.sh OUT_DIR
#   PIPELINE=pcl bash scripts/evaluate-recognition.sh OUT_DIR
#   bash scripts/compare-with-pcl.sh OUT_DIR
# One row per part and scene: AR, recall and seconds per frame of each, means over the seeds
# (SEEDS, default "1 2 3") whose both evaluations exist; PARTS as for evaluate-recognition.sh.
# Needs jq and the build (for the zoo's part names).
set -euo pipefail
out=${1:?usage: compare-with-pcl.sh OUT_DIR}
seeds=${SEEDS:-1 2 3}
command -v jq >/dev/null || { echo "compare-with-pcl: needs jq (apt-get install jq)" >&2; exit 1; }
printf '| part | scene | AR binpick | AR PCL | recall binpick | recall PCL | precision binpick | precision PCL | s/frame binpick | s/frame PCL |\n'
printf '|---|---|---|---|---|---|---|---|---|---|\n'
root="$(cd "$(dirname "$0")/.." && pwd)"
zoo=$("$root/build/binpick" parts --help | sed -nE 's/.*--name TEXT:\{([^}]*)\}.*/\1/p' | tr ',' ' ')
for row in $(for part in ${PARTS:-$zoo mustard_bottle tomato_soup_can}; do echo "spread:$part pile:$part"; done); do
  scene=${row%%:*} part=${row#*:}
  ours=() theirs=()
  for seed in $seeds; do
    seq="$out/${scene}_${part}_$seed"
    [[ -f $seq/eval.json && -f $seq/eval_pcl.json ]] || continue
    ours+=("$seq/eval.json") theirs+=("$seq/eval_pcl.json")
  done
  ((${#ours[@]})) || continue
  jq -rn --arg part "$part" --arg scene "$scene" --slurpfile a <(cat "${ours[@]}") --slurpfile b <(cat "${theirs[@]}") '
    def mean(f): (map(f) | add / length);
    def r: . * 100 | round / 100 | tostring;
    def t: mean(.total.timings_s.recognition / (.frames | length));
    "| \($part) | \($scene) | \($a | mean(.total.ar) | r) | \($b | mean(.total.ar) | r) | " +
    "\($a | mean(.total.recall_visible) | r) | \($b | mean(.total.recall_visible) | r) | " +
    "\($a | mean(.total.precision) | r) | \($b | mean(.total.precision) | r) | \($a | t | r) | \($b | t | r) |"'
done
