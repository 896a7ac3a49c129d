#!/usr/bin/env bash
# Long runs stay flat (CONTRIBUTING.md, "Long runs"): `binpick run` over 200+ picks in one process (piles
# of 20 refilled: per pick its time and the resident memory after it; a late pile against the
# same pile in a fresh process), and `binpick step` over two 100-frame sequences, one process
# per step as a robot's software calls it (per step its time, peak resident memory, the
# state's size and the merged cloud's points). Writes OUT/run.json, OUT/steps.csv,
# OUT/steps-still.csv and prints the windows CONTRIBUTING.md compares. Needs python3.
# Usage: scripts/long-run.sh [OUT]   (default: build/long-run)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/build/binpick"
out="${1:-$root/build/long-run}"
[[ -x "$bin" ]] || { echo "long-run: build first (bash scripts/setup.sh)" >&2; exit 1; }
mkdir -p "$out"

# 31 piles of 20 (seeds 1-31), then pile 28 (seed 29) alone in a fresh process: the same
# picks, so that their times compare the process after 28 piles with a new one.
# (Outputs already in OUT are kept: delete them to measure again.)
cell="$root/data/cells/default.yaml"
[[ -f "$out/run.json" ]] ||
  "$bin" run --cell "$cell" --no-model --count 20 --refills 30 --seed 1 --out "$out/run.json" >"$out/run.log" 2>&1 ||
  { cat "$out/run.log" >&2; exit 1; }
[[ -f "$out/fresh.json" ]] ||
  "$bin" run --cell "$cell" --no-model --count 20 --seed 29 --out "$out/fresh.json" >"$out/fresh.log" 2>&1 ||
  { cat "$out/fresh.log" >&2; exit 1; }

# Two 100-frame sequences in the large bin: 100 objects with one pick before each frame (the
# pile empties), and one unchanged pile of 100 captured 100 times (each with its own noise):
# there the steps do the same work throughout, so step 100 against step 10 measures the run.
steps() {  # steps SEQUENCE CSV
  rm -rf "$out/state"
  echo "step,seconds,peak_rss_mb,state_kb,memory_points" >"$2"
  for k in $(seq 0 99); do
    frame=$(printf "frame_%03d" "$k")
    /usr/bin/time -f "%e %M" -o "$out/time.txt" "$bin" step --cell "$1/cell.yaml" --state "$out/state" \
      --cloud "$1/$frame.pcd" --out "$out/step.json" >/dev/null 2>"$out/step.log" || { cat "$out/step.log" >&2; exit 1; }
    read -r seconds kb <"$out/time.txt"
    points=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['memory_points'])" "$out/step.json")
    echo "$k,$seconds,$((kb / 1024)),$(($(stat -c %s "$out/state/state.bin") / 1024)),$points" >>"$2"
  done
}
large="$root/data/cells/large_bin.yaml"
[[ -f "$out/seq/sequence.json" ]] ||
  "$bin" simulate --cell "$large" --count 100 --picks 99 --seed 1 --out "$out/seq" >"$out/simulate.log" 2>&1
[[ -f "$out/still/sequence.json" ]] ||
  "$bin" simulate --cell "$large" --count 100 --picks 0 --captures 100 --seed 1 --out "$out/still" >"$out/simulate-still.log" 2>&1
steps "$out/seq" "$out/steps.csv"
steps "$out/still" "$out/steps-still.csv"

python3 - "$out" <<'PY'
import csv, json, statistics, sys
out = sys.argv[1]
run = json.load(open(f"{out}/run.json"))
steps = run["steps"]
def window(rows, lo, hi, key):
    return statistics.median(key(r) for r in rows[lo:hi])
total = lambda s: sum(s["seconds"].values())
print(f"run: {run['picks']} picks in {1 + max(s['pile'] for s in steps)} piles, {run['successes']} held; "
      f"peak resident {run['peak_resident_mb']:.0f} MB")
for lo, hi in [(5, 15), (95, 105), (190, 200)]:
    if hi <= len(steps):
        print(f"  picks {lo + 1}-{hi}: median {window(steps, lo, hi, total):.3f} s per pick, "
              f"resident {window(steps, lo, hi, lambda s: s['resident_mb']):.0f} MB, "
              f"heap in use {window(steps, lo, hi, lambda s: s['heap_mb']):.0f} MB")
late = [s for s in steps if s["pile"] == 28]
fresh = json.load(open(f"{out}/fresh.json"))["steps"]
same = [s["object_id"] for s in late] == [s["object_id"] for s in fresh]
mean = lambda rows, key: statistics.mean(s["seconds"][key] if key else total(s) for s in rows)
print(f"pile 28 after 28 piles / in a fresh process ({len(late)} steps, {'the same' if same else 'DIFFERENT'} picks): "
      + ", ".join(f"{k or 'total'} {mean(late, k):.3f} / {mean(fresh, k):.3f} s" for k in ["view", "recognition", "selection", "trial", None])
      + f"; resident {late[-1]['resident_mb']:.0f} / {fresh[-1]['resident_mb']:.0f} MB")
for name in ["steps", "steps-still"]:
    rows = list(csv.DictReader(open(f"{out}/{name}.csv")))
    print(name)
    for lo, hi in [(5, 15), (45, 55), (90, 100)]:
        f = lambda key: window(rows, lo, hi, lambda r: float(r[key]))
        print(f"  step {lo + 1}-{hi}: median {f('seconds'):.2f} s, peak RSS {f('peak_rss_mb'):.0f} MB, "
              f"state {f('state_kb'):.0f} KB, merged cloud {f('memory_points'):.0f} points")
PY
