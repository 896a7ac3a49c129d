#!/usr/bin/env bash
# Trial collection on Slurm, for real: a single-node Slurm (munged, slurmctld, slurmd from
# Debian's munge and slurm-wlm) started in a temporary folder, scripts/slurm/collect-trials.sbatch
# run as a 4-task array through sbatch, scripts/slurm/merge-trials.sh merging the shards and
# training. The reference: the same piles collected unsharded, line for line the same trials.
# Exit 77 (ctest: skipped, with the reason) where Slurm cannot start here.
# Usage: test_slurm_collection.sh BINPICK ROOT
set -euo pipefail
bin=$1 root=$2
skip() { echo "SKIP: $*"; exit 77; }
for tool in munged mungekey slurmctld slurmd sbatch sinfo; do
  command -v "$tool" >/dev/null || skip "$tool not found (Debian packages slurm-wlm and munge)"
done
[[ $(id -u) -eq 0 ]] || skip "slurmd starts jobs as their user and must run as root"

dir=$(mktemp -d /tmp/binpick-slurm.XXXXXX)
chmod 0755 "$dir"  # munged's socket must be reachable
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$dir"
}
trap cleanup EXIT
logs() { for f in "$dir"/*.log; do echo "== $f"; tail -20 "$f"; done; }

# munge: its own key and socket.
mungekey --create --keyfile "$dir/munge.key" --force
chmod 0400 "$dir/munge.key"
munged --foreground --force --key-file="$dir/munge.key" --socket="$dir/munge.socket" --pid-file="$dir/munged.pid" \
  --log-file="$dir/munged.log" --seed-file="$dir/munged.seed" >"$dir/munged.out.log" 2>&1 &
pids+=($!)

# Slurm: one node (this machine, as localhost), one partition, ports of its own.
host=$(hostname -s)
port=$((20000 + $$ % 20000))
mkdir -p "$dir/state" "$dir/spool"
cat >"$dir/slurm.conf" <<CONF
ClusterName=binpick-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"
slurmctld -D -i -f "$SLURM_CONF" >"$dir/slurmctld.out.log" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$host" >"$dir/slurmd.out.log" 2>&1 &
pids+=($!)
for _ in $(seq 60); do
  [[ $(sinfo -h -o %t 2>/dev/null) == idle ]] && break
  sleep 1
done
[[ $(sinfo -h -o %t 2>/dev/null) == idle ]] || { logs; skip "the single-node Slurm did not come up (logs above)"; }

# Four shards of 4 piles of 9 hex bolts (some grasps hold, some not: both classes to train
# on), through sbatch, one task cancelled and submitted again alone; the reference collected
# in one run.
cell="$dir/hex_bolt.yaml"
sed -E -e "s/^  part: .*/  part: hex_bolt\n  seed: 1/" -e "s#\.\./#$root/data/#" "$root/data/cells/default.yaml" >"$cell"
out="$dir/trials"
submit() {  # submit ARRAY [sbatch options]: the collection's tasks ARRAY of 4 shards
  local array=$1; shift
  sbatch --array="$array" --cpus-per-task=1 --export="ALL,BINPICK=$bin" --output="$dir/task-%a.log" "$@" \
    "$root/scripts/slurm/collect-trials.sbatch" "$cell" 4 5 4 "$out"
}
job=$(submit 0-3 --parsable) || { logs; exit 1; }
scancel "${job}_2"  # two CPUs: task 2 waits for one of the first two, and is killed
for _ in $(seq 600); do
  [[ -z $(squeue -h -j "$job" 2>/dev/null) ]] && break
  sleep 1
done
[[ -z $(squeue -h -j "$job" 2>/dev/null) ]] || { logs; echo "FAIL: the array did not finish"; exit 1; }
for k in 0 1 3; do
  [[ -f "$out/shard_$k.done" ]] || { cat "$dir/task-$k.log"; echo "FAIL: shard $k missing"; exit 1; }
done
[[ ! -f "$out/shard_2.done" ]] || { echo "FAIL: the cancelled task 2 finished"; exit 1; }
expect_refused() {  # expect_refused TEXT N [CELL]: the merge with N shards exits 2 naming TEXT
  local code=0
  BINPICK=$bin "$root/scripts/slurm/merge-trials.sh" "$out" "$2" "$dir/refused.json" "${3:-$cell}" >"$dir/refused.log" 2>&1 || code=$?
  [[ $code -eq 2 ]] && grep -qF "$1" "$dir/refused.log" && [[ ! -f "$dir/refused.json" ]] ||
    { cat "$dir/refused.log"; echo "FAIL: merging $2 shards: exit $code, expected 2 naming '$1'"; exit 1; }
}
expect_refused "shard_2: task 2 did not finish" 4
submit 2 --wait >/dev/null || { logs; cat "$dir/task-2.log"; exit 1; }
[[ -f "$out/shard_2.done" ]] || { cat "$dir/task-2.log"; echo "FAIL: task 2 submitted again left no shard"; exit 1; }
expect_refused "shard_0.done: shards: collected as one of 4 shards, not 3" 3
expect_refused "shard_0.done: shards: collected as one of 4 shards, not 5" 5
{ cat "$cell"; echo "# edited"; } >"$dir/edited.yaml"
expect_refused "shard_0.done: cell_sha256: collected with another cell file" 4 "$dir/edited.yaml"
"$bin" train --cell "$cell" --piles 4 --seed 5 --collect-only --trials-file "$dir/reference.jsonl" --threads 2 >/dev/null 2>&1
BINPICK=$bin "$root/scripts/slurm/merge-trials.sh" "$out" 4 "$dir/model.json" "$cell" >"$dir/merge.log" 2>&1 || { cat "$dir/merge.log"; exit 1; }
[[ -f "$dir/model.json" ]] || { cat "$dir/merge.log"; echo "FAIL: no model"; exit 1; }
if ! diff <(sort "$dir/reference.jsonl") <(cat "$out"/shard_*.jsonl | sort) >/dev/null; then
  echo "FAIL: the shards' trials differ from the unsharded collection's"; exit 1
fi
echo "PASS: $(wc -l <"$dir/reference.jsonl") trials in 4 Slurm tasks (task 2 cancelled and submitted again), the same as unsharded; merged and trained"
