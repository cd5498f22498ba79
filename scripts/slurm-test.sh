#!/usr/bin/env bash
# A real Slurm cluster runs docs/scale-out.md's recipe: a single-node cluster (Debian's munge,
# slurmctld and slurmd) configured in a temporary directory, a 4-task job array of
# `mjcontrol rollout --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"`, then
# `mjcontrol gather`, and the traces compared byte for byte with a one-process rollout. Every
# daemon it started is stopped on the way out.
#
# Needs root (slurmd runs jobs as their user and manages cgroups-less processes as root here) and
# the packages slurmctld, slurmd and munge (scripts/setup.sh --slurm installs them); where either
# is missing it says so and exits 0. It uses the release binary (cargo build --release).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
skip() {
  echo "scripts/slurm-test.sh: skipped: $*"
  exit 0
}
[ "$(id -u)" = 0 ] || skip "needs root to run slurmd"
for daemon in munged slurmctld slurmd; do
  command -v "$daemon" >/dev/null 2>&1 ||
    [ -x "/usr/sbin/$daemon" ] ||
    skip "$daemon is not installed (scripts/setup.sh --slurm installs it)"
done
export PATH="/usr/sbin:$PATH"
mjcontrol="$root/target/release/mjcontrol"
[ -x "$mjcontrol" ] || (cd "$root" && cargo build --release --quiet --bin mjcontrol)

tmp="$(mktemp -d /tmp/mjcontrol-slurm.XXXXXX)"
pids=()
cleanup() {
  local status=$?
  # Stop what this script started, by the pids it recorded.
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "$status" != 0 ]; then
    echo "scripts/slurm-test.sh: failed; the daemons' logs:" >&2
    tail -n 20 "$tmp"/*.log >&2 2>/dev/null || true
  fi
  rm -rf "$tmp"
  exit "$status"
}
trap cleanup EXIT
# Killed (by a timeout, say), it still stops its daemons.
trap 'exit 143' TERM INT
started=$(date +%s)

# munge: its own key, socket and state in $tmp.
mkdir -p "$tmp/munge" "$tmp/spool" "$tmp/state" "$tmp/data/episodes" "$tmp/data/traces"
chmod 700 "$tmp/munge"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
socket="$tmp/munge/munge.socket"
munged --key-file="$tmp/munge/munge.key" --socket="$socket" --pid-file="$tmp/munge/munged.pid" \
  --log-file="$tmp/munged.log" --seed-file="$tmp/munge/munged.seed" --force
for _ in $(seq 50); do [ -s "$tmp/munge/munged.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$tmp/munge/munged.pid")")

host="$(hostname -s)"
cpus="$(nproc)"
cat >"$tmp/slurm.conf" <<EOF
ClusterName=mjcontrol-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool/%n
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -f "$SLURM_CONF" -i
for _ in $(seq 100); do [ -s "$tmp/slurmctld.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$tmp/slurmctld.pid")")
slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do [ -s "$tmp/slurmd.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$tmp/slurmd.pid")")
for _ in $(seq 100); do
  sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)' && break
  sleep 0.2
done
sinfo -h -o %t | grep -qE '^(idle|mix|alloc)' || { echo "the node did not come up" >&2; exit 1; }

# The recipe: 8 episodes of arm7 beside its table, 4 shards.
data="$tmp/data"
for e in 0 1 2 3 4 5 6 7; do
  python3 - "$data/episodes/ep$e.csv" "$e" <<'EOF'
import math, sys
with open(sys.argv[1], "w") as f:
    e = int(sys.argv[2])
    for k in range(20):
        f.write(",".join(repr(0.9 * math.sin(0.3 * k + e + 0.7 * i)) for i in range(7)) + "\n")
EOF
done
args=(--model "$root/assets/arm7_tabletop.xml" --config "$root/assets/configs/arm.json" --keyframe home
  --actions "$data/episodes")
cat >"$data/job.sh" <<EOF
#!/bin/bash
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=$data/task-%a.out
export MJCONTROL_MODEL_CACHE=$data/cache
exec "$mjcontrol" rollout ${args[*]@Q} --out "$data/traces" --threads "\$SLURM_CPUS_PER_TASK" \\
  --shard "\$SLURM_ARRAY_TASK_ID/\$SLURM_ARRAY_TASK_COUNT"
EOF
sbatch --wait --parsable "$data/job.sh" >"$data/job-id"
echo "job array $(cat "$data/job-id"): 4 tasks done"
"$mjcontrol" gather "$data/traces" --actions "$data/episodes"
MJCONTROL_MODEL_CACHE=off "$mjcontrol" rollout "${args[@]}" --out "$data/one" --threads 2 >/dev/null
for e in 0 1 2 3 4 5 6 7; do
  cmp "$data/traces/ep$e.csv" "$data/one/ep$e.csv"
done
echo "scripts/slurm-test.sh: ok: 8 episodes in 4 Slurm array tasks, gathered, byte-identical to one" \
  "process ($(($(date +%s) - started)) s)"
