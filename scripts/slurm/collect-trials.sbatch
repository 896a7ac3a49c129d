#!/usr/bin/env bash
# A Slurm array job of labelled grasp trials: task K of N collects the piles p < PILES with
# p % N == K (`binpick train --piles PILES --shard K/N --collect-only`) into
# OUT_DIR/shard_K.jsonl. A task writes to shard_K.partial.jsonl and renames it when done, so a
# task killed half-way leaves whole trial lines in the partial file and no shard_K.jsonl; run
# it again (`sbatch --array=K ...`) and it starts that shard over.
# Submit: sbatch --array=0-3 scripts/slurm/collect-trials.sbatch CELL.yaml PILES SEED OUT_DIR
# Merge:  scripts/slurm/merge-trials.sh OUT_DIR N MODEL.json CELL.yaml   (all N shards must be there)
# Environment: BINPICK (default: binpick on PATH).
#SBATCH --job-name=binpick-trials
#SBATCH --cpus-per-task=2
#SBATCH --output=binpick-trials-%A_%a.log
set -euo pipefail
[[ $# -eq 4 ]] || { echo "usage: sbatch --array=0-(N-1) $0 CELL.yaml PILES SEED OUT_DIR" >&2; exit 2; }
cell=$1 piles=$2 seed=$3 out=$4
: "${SLURM_ARRAY_TASK_ID:?submit as an array job (sbatch --array=0-N)}" "${SLURM_ARRAY_TASK_COUNT:?}"
# Slurm runs a copy of this script from its spool folder: the repository is not beside it.
bin=${BINPICK:-$(command -v binpick || true)}
[[ -x $bin ]] || { echo "collect-trials: set BINPICK (sbatch --export=ALL,BINPICK=/path/to/binpick) or put binpick on PATH" >&2; exit 2; }
k=$SLURM_ARRAY_TASK_ID n=$SLURM_ARRAY_TASK_COUNT
mkdir -p "$out"
partial="$out/shard_$k.partial.jsonl"
rm -f "$partial"
"$bin" train --cell "$cell" --piles "$piles" --shard "$k/$n" --seed "$seed" --collect-only \
  --trials-file "$partial" --threads "${SLURM_CPUS_PER_TASK:-2}"
mv "$partial" "$out/shard_$k.jsonl"
