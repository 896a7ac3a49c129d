#!/usr/bin/env bash
# Merges the N shards of collect-trials.sbatch into OUT_DIR/trials.jsonl and trains the model
# on it. Every shard K < N must have finished (OUT_DIR/shard_K.done), and their records must
# agree: collected as N shards of the same piles, with the same seed and pile size, from this
# cell file (its SHA-256), each holding the trials its record counts. A shard of another N in OUT_DIR is an
# error too. Exit 2 naming the shard for any of these; `binpick train` rejects a trial that
# appears twice.
# Usage: scripts/slurm/merge-trials.sh OUT_DIR N MODEL.json CELL.yaml
set -euo pipefail
[[ $# -eq 4 ]] || { echo "usage: $0 OUT_DIR N MODEL.json CELL.yaml" >&2; exit 2; }
out=$1 n=$2 model=$3 cell=$4
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin=${BINPICK:-$(command -v binpick || echo "$root/build/binpick")}
fail() { echo "merge-trials: $*" >&2; exit 2; }
[[ $n =~ ^[1-9][0-9]*$ ]] || fail "N must be a whole number >= 1, got '$n'"
[[ -f $cell ]] || fail "$cell: cell file not found"
field() { sed -n "s/^$2=//p" "$1"; }  # a record's value
cell_sha256=$(sha256sum <"$cell" | cut -d' ' -f1)
piles='' seed='' count=''
shards=()
for ((k = 0; k < n; ++k)); do
  record="$out/shard_$k.done"
  [[ -f $record && -f "$out/shard_$k.jsonl" ]] || fail "$out/shard_$k: task $k did not finish (submit it again: sbatch --array=$k ...)"
  [[ $(field "$record" shards) == "$n" ]] || fail "$record: shards: collected as one of $(field "$record" shards) shards, not $n"
  [[ $(field "$record" shard) == "$k" ]] || fail "$record: shard: holds shard $(field "$record" shard), not $k"
  [[ $(field "$record" cell_sha256) == "$cell_sha256" ]] || fail "$record: cell_sha256: collected with another cell file than $cell"
  [[ -z $piles || $(field "$record" piles) == "$piles" ]] || fail "$record: piles: $(field "$record" piles), shard 0 has $piles"
  [[ -z $seed || $(field "$record" seed) == "$seed" ]] || fail "$record: seed: $(field "$record" seed), shard 0 has $seed"
  [[ -z $count || $(field "$record" count) == "$count" ]] || fail "$record: count: $(field "$record" count), shard 0 has $count"
  piles=$(field "$record" piles) seed=$(field "$record" seed) count=$(field "$record" count)
  lines=$(wc -l <"$out/shard_$k.jsonl")
  [[ $lines == "$(field "$record" trials)" ]] || fail "$out/shard_$k.jsonl: holds $lines trials, its record $(field "$record" trials)"
  shards+=("$out/shard_$k.jsonl")
done
for record in "$out"/shard_*.done; do
  k=${record##*/shard_} k=${k%.done}
  ((k < n)) || fail "$record: shard $k of another collection (N > $n) is in $out"
done
cat "${shards[@]}" >"$out/trials.jsonl.tmp"
mv "$out/trials.jsonl.tmp" "$out/trials.jsonl"
echo "merge-trials: $n shards of $piles piles, seed $seed: $(wc -l <"$out/trials.jsonl") trials" >&2
"$bin" train --cell "$cell" --no-simulation --trials-file "$out/trials.jsonl" --out "$model"
