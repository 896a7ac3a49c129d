#!/usr/bin/env bash
# A Slurm array job of labelled grasp trials: task K of N collects the piles p < PILES with
# p % N == K (`binpick train --piles PILES --shard K/N --collect-only`) into
# OUT_DIR/shard_K.jsonl, then records what it collected in OUT_DIR/shard_K.done (shard, shards,
# piles, seed, count, the cell file's SHA-256, trials). N is an argument, not the array's size, so
# that one task can be submitted again alone (`sbatch --array=K ... N ...`): a task killed
# half-way leaves no shard_K.done, and run again it starts its shard over.
# Submit: sbatch --array=0-3 scripts/slurm/collect-trials.sbatch CELL.yaml PILES SEED 4 OUT_DIR
# Merge:  scripts/slurm/merge-trials.sh OUT_DIR 4 MODEL.json CELL.yaml   (checks every shard)
# Environment: BINPICK (default: binpick on PATH); COUNT: objects per pile (default: binpick
# train's).
#SBATCH --job-name=binpick-trials
#SBATCH --cpus-per-task=2
#SBATCH --output=binpick-trials-%A_%a.log
set -euo pipefail
usage="usage: sbatch --array=0-(N-1) collect-trials.sbatch CELL.yaml PILES SEED N OUT_DIR"
[[ $# -eq 5 ]] || { echo "$usage" >&2; exit 2; }
cell=$1 piles=$2 seed=$3 n=$4 out=$5
: "${SLURM_ARRAY_TASK_ID:?submit as an array job (sbatch --array=0-(N-1))}"
k=$SLURM_ARRAY_TASK_ID
[[ $n =~ ^[1-9][0-9]*$ ]] || { echo "collect-trials: N must be a whole number >= 1, got '$n'" >&2; exit 2; }
((k < n)) || { echo "collect-trials: array task $k is not a shard of N = $n (submit --array=0-$((n - 1)))" >&2; exit 2; }
# Slurm runs a copy of this script from its spool folder: the repository is not beside it.
bin=${BINPICK:-$(command -v binpick || true)}
[[ -x $bin ]] || { echo "collect-trials: set BINPICK (sbatch --export=ALL,BINPICK=/path/to/binpick) or put binpick on PATH" >&2; exit 2; }
mkdir -p "$out"
partial="$out/shard_$k.partial.jsonl"
rm -f "$partial" "$out/shard_$k.jsonl" "$out/shard_$k.done"
count=${COUNT:-}
"$bin" train --cell "$cell" --piles "$piles" --shard "$k/$n" --seed "$seed" ${count:+--count "$count"} --collect-only \
  --trials-file "$partial" --threads "${SLURM_CPUS_PER_TASK:-2}"
[[ -f $partial ]] || : >"$partial"  # piles whose grasps found no trial
trials=$(wc -l <"$partial")
mv "$partial" "$out/shard_$k.jsonl"
# The record last (written, then renamed): a shard without it did not finish.
printf 'shard=%s\nshards=%s\npiles=%s\nseed=%s\ncount=%s\ncell_sha256=%s\ntrials=%s\n' "$k" "$n" "$piles" "$seed" \
  "${count:-default}" "$(sha256sum <"$cell" | cut -d' ' -f1)" "$trials" >"$out/shard_$k.done.tmp"
mv "$out/shard_$k.done.tmp" "$out/shard_$k.done"
