#!/usr/bin/env bash
# A real Slurm on this machine for `somalab sweep --slurm` (README.md, "Sweeps"): starts munged,
# slurmctld and slurmd on localhost with a minimal configuration in a temporary directory,
# submits a 24-run sweep of dep-oscillators as a job array, waits for it, collects it, and checks
# that its sweep.csv equals the same sweep run locally (every column but wall time).
#
# Needs Debian's slurm-wlm and munge (`apt-get install slurm-wlm munge`) and root (the daemons
# run as root here). Exit 0: passed; 1: failed; 77: skipped, with the reason on stderr.
#
# Usage: scripts/slurm-local-test.sh [path/to/somalab]   (default: target/release/somalab)
set -euo pipefail
cd "$(dirname "$0")/.."

skip() { echo "SKIP slurm-local-test: $*" >&2; exit 77; }
fail() { echo "FAIL slurm-local-test: $*" >&2; exit 1; }

for tool in munged slurmctld slurmd sbatch squeue scontrol; do
  command -v "$tool" >/dev/null 2>&1 || skip "$tool not found (apt-get install slurm-wlm munge)"
done
[ "$(id -u)" -eq 0 ] || skip "the daemons need root here"

bin=${1:-target/release/somalab}
[ -x "$bin" ] || cargo build --release -q -p somalab
bin=$(readlink -f "$bin")

T=$(mktemp -d /tmp/somalab-slurm.XXXXXX)
pids=()
cleanup() {
  local rc=$?
  scontrol -f "$T/slurm.conf" shutdown >/dev/null 2>&1 || true
  for p in "${pids[@]}"; do kill "$p" >/dev/null 2>&1 || true; done
  # slurmctld writes its state files on the way out: wait for the daemons before removing them.
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [ -f "$T/munged.pid" ]; then
    local m
    m=$(cat "$T/munged.pid")
    kill "$m" >/dev/null 2>&1 || true
    for _ in $(seq 1 50); do kill -0 "$m" 2>/dev/null || break; sleep 0.1; done
  fi
  if [ $rc -eq 0 ]; then
    rm -rf "$T" 2>/dev/null || { sleep 1; rm -rf "$T"; } || echo "slurm-local-test: could not remove $T" >&2
  else
    echo "kept for inspection: $T" >&2
  fi
  exit $rc
}
trap cleanup EXIT

# munge: a key and a socket of its own.
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/log"
chmod 700 "$T/munge"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1 count=1024 status=none
chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/socket" \
  --pid-file="$T/munged.pid" --log-file="$T/log/munged.log" --seed-file="$T/munge/seed" \
  || skip "munged did not start ($(tail -n 3 "$T/log/munged.log" 2>/dev/null))"

# Free ports for slurmctld and slurmd.
read -r ctl_port node_port < <(python3 - <<'EOF'
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])
EOF
)
host=$(hostname -s)
cpus=$(nproc)
cat >"$T/slurm.conf" <<EOF
ClusterName=somalab-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctl_port
SlurmdPort=$node_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge/socket
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool/slurmd-%n
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MaxArraySize=1001
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1024 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$T/slurm.conf"

slurmctld -D -f "$SLURM_CONF" >"$T/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$T/log/slurmd.out" 2>&1 &
pids+=($!)
up=0
for _ in $(seq 1 60); do
  if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then up=1; break; fi
  sleep 0.5
done
if [ $up -ne 1 ]; then
  echo "--- slurmctld" >&2; tail -n 20 "$T/log/slurmctld.log" "$T/log/slurmctld.out" >&2 || true
  echo "--- slurmd" >&2; tail -n 20 "$T/log/slurmd.log" "$T/log/slurmd.out" >&2 || true
  skip "slurmctld and slurmd did not bring the node up within 30 s"
fi
echo "slurm up: node $host, $cpus CPUs, ports $ctl_port/$node_port"

spec=(dep-oscillators --grid brain.kappa=0.25,0.35,0.45 --grid brain.tau=0.5,1
      --seeds 1..4 --set run.duration=20)
"$bin" sweep "${spec[@]}" --slurm --array-parallelism 2 --out "$T/slurm-sweep"
grep -q -- '--array=0-23%2' "$T/slurm-sweep/slurm/sweep.sbatch" || fail "not a 24-task array"

deadline=$((SECONDS + 300))
while :; do
  status=$("$bin" sweep status "$T/slurm-sweep")
  case "$status" in *"24 of 24 runs finished"*) break ;; esac
  [ $SECONDS -lt $deadline ] || fail "the array did not finish in 300 s: $status"
  sleep 1
done
echo "$status"
# Every array task ran and left its output.
[ "$(ls "$T"/slurm-sweep/slurm/task-*.out | wc -l)" -eq 24 ] || fail "not 24 array task outputs"
"$bin" sweep collect "$T/slurm-sweep"
"$bin" sweep "${spec[@]}" --quiet --out "$T/local-sweep"

python3 - "$T/slurm-sweep/sweep.csv" "$T/local-sweep/sweep.csv" <<'EOF' || fail "sweep.csv differs"
import csv, sys
def rows(p):
    with open(p) as f:
        r = list(csv.DictReader(f))
    for x in r: x.pop("wall_s")
    return r
a, b = rows(sys.argv[1]), rows(sys.argv[2])
assert len(a) == 24, len(a)
assert a == b, "the Slurm sweep and the local one differ"
assert all(x["complete"] == "true" for x in a)
print(f"slurm-local-test: the job array's sweep.csv equals the local one ({len(a)} rows)")
EOF
