#!/usr/bin/env bash
# A sharded job on a real Slurm cluster of one node, started here and stopped
# after: configs/slurm_fish.sh submits `scales prepare`, an array of `scales
# grow --shard I/N` (one task per shard) after it and `scales merge` after
# them; the merged output must be byte-identical to `scales run` of the same
# config. Prints SKIPPED and exits 77 (ctest's skip code) where Slurm or munge
# is not installed or cannot start (no root).
#
# usage: sharded_run.sh SCALES_BINARY CONFIG SHARDS
set -uo pipefail
scales=$(realpath "$1") config=$(realpath "$2") shards=$3

skip() { echo "SKIPPED: $*"; exit 77; }
for tool in munged slurmctld slurmd sbatch squeue sinfo scancel; do
  command -v "$tool" >/dev/null 2>&1 || skip "$tool is not installed (apt-get install slurmctld slurmd slurm-client munge)"
done
# slurmd and munged run as root: through passwordless sudo where this is not root.
if [ "$(id -u)" != 0 ]; then
  sudo -n true 2>/dev/null && exec sudo -n bash "$0" "$@"
  skip "slurmd and munged need root (or passwordless sudo)"
fi

work=$(mktemp -d /tmp/scales-slurm.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
  # The jobs first (their steps and `scales` processes), then the daemons.
  if [ -n "${SLURM_CONF:-}" ]; then
    squeue -h -o %i 2>/dev/null | xargs -r scancel 2>/dev/null
    sleep 1
  fi
  for pid in "${pids[@]}"; do [ -n "$pid" ] && kill "$pid" 2>/dev/null; done
  sleep 1
  for pid in "${pids[@]}"; do [ -n "$pid" ] && kill -9 "$pid" 2>/dev/null; done
  rm -rf "$work"
}
trap cleanup EXIT
# The pid a daemon writes to `file` once it runs (empty after 10 s).
pid_of() {
  for _ in $(seq 50); do
    [ -s "$1" ] && { cat "$1"; return; }
    sleep 0.2
  done
}

# munge with a key of its own, on a socket of its own.
mkdir -p "$work/munge"
dd if=/dev/urandom of="$work/munge/key" bs=1024 count=1 status=none
chmod 400 "$work/munge/key"
munged --force --key-file="$work/munge/key" --socket="$work/munge/socket" \
       --pid-file="$work/munge/pid" --log-file="$work/munge/log" --seed-file="$work/munge/seed" \
  || skip "munged did not start: $(tail -1 "$work/munge/log" 2>/dev/null)"
pids+=("$(pid_of "$work/munge/pid")")

# One node, this host, on ports of our own (not a site's 6817/6818).
host=$(hostname -s)
cpus=$(nproc)
port=$(( 20000 + RANDOM % 20000 ))
mkdir -p "$work/state" "$work/spool"
cat > "$work/slurm.conf" <<CONF
ClusterName=scales-ci
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$(( port + 1 ))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
# Every second (default 60 s): dependent jobs start as soon as their
# dependency ends; a job whose dependency failed is cancelled, not kept.
SchedulerParameters=sched_interval=1,kill_invalid_depend
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -f "$SLURM_CONF" || skip "slurmctld did not start: $(tail -2 "$work/slurmctld.log" 2>/dev/null)"
pids+=("$(pid_of "$work/slurmctld.pid")")
slurmd -f "$SLURM_CONF" || skip "slurmd did not start: $(tail -2 "$work/slurmd.log" 2>/dev/null)"
pids+=("$(pid_of "$work/slurmd.pid")")
for _ in $(seq 60); do
  state=$(sinfo -h -o %t 2>/dev/null | head -1)
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || skip "the Slurm node did not come up (state '$state'): $(tail -2 "$work/slurmd.log")"

fail() { echo "FAILED: $*"; for f in "$work"/*.log "$work"/job/*.out; do [ -f "$f" ] && { echo "--- $f"; tail -5 "$f"; }; done; exit 1; }

# The farm's way: the shipped submission script, waiting for its merge.
WAIT=1 SCALES="$scales" WORK="$work/job" THREADS=1 \
  bash "$(dirname "$0")/../../configs/slurm_fish.sh" "$shards" "$config" "$work/merged.ply" > "$work/submit.out" 2>&1 \
  || fail "configs/slurm_fish.sh: $(cat "$work/submit.out")"
for ((i = 0; i < shards; ++i)); do
  [ -s "$work/job/part_$i.bin" ] || fail "shard $i/$shards wrote no part"
done
"$scales" run "$config" -o "$work/run.ply" --no-progress -q > "$work/run.log" 2>&1 || fail "run"
cmp "$work/run.ply" "$work/merged.ply" || fail "the merged output differs from scales run's"
echo "ok: prepare, $shards Slurm array tasks and merge; merged output byte-identical to scales run ($(stat -c %s "$work/merged.ply") bytes)"
