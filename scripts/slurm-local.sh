#!/usr/bin/env bash
# slurm-local.sh — a throwaway single-node Slurm cluster on 127.0.0.1 for tests/slurm.rs and CI.
#
#   scripts/slurm-local.sh start           write a config, start munged (unless running),
#                                          slurmctld and slurmd; wait until the node is idle
#   scripts/slurm-local.sh wait JOB [S]    wait (≤ S s, default 600) until JOB has left the
#                                          queue; exit 1 unless every task ended COMPLETED
#   scripts/slurm-local.sh stop            stop what `start` started, remove the state folder
#
# Needs root and Slurm + munge installed (Debian: `apt-get install slurm-wlm`, done by .ci/run);
# no systemd, no cgroups, no accounting database. Every file lives in $SLURM_LOCAL_DIR
# (default /tmp/porestudy-slurm), the config too: clients find it through
# SLURM_CONF=$SLURM_LOCAL_DIR/slurm.conf, which `start` prints on stdout. Ports: slurmctld on
# $SLURM_LOCAL_PORT (default 6817), slurmd on the next one, so two clusters with different
# folders and ports can coexist.
set -euo pipefail
export PATH=$PATH:/usr/sbin:/sbin

DIR=${SLURM_LOCAL_DIR:-/tmp/porestudy-slurm}
PORT=${SLURM_LOCAL_PORT:-6817}
export SLURM_CONF=$DIR/slurm.conf
NODE=localhost # fixed node name (slurmd -N), whatever the machine's hostname

die() { echo "slurm-local: $*" >&2; exit 1; }

start() {
  [ "$(id -u)" = 0 ] || die "must run as root (SlurmUser=root)"
  for c in munged slurmctld slurmd sbatch squeue scontrol sinfo; do
    command -v "$c" >/dev/null || [ -x "/usr/sbin/$c" ] ||
      die "$c not found: install Slurm and munge (Debian: apt-get install slurm-wlm)"
  done
  mkdir -p "$DIR"/{ctld,spool,log}
  local cpus mem
  cpus=$(nproc)
  mem=$(awk '/MemTotal/ {printf "%d", $2 / 1024 / 2}' /proc/meminfo)
  # The facts behind these lines: without cgroup delegation every cgroup plugin must be off
  # (proctrack/linuxproc, task/none); without slurmdbd, job results go to a text log
  # (jobcomp/filetxt), which `wait` reads.
  cat >"$SLURM_CONF" <<EOF
ClusterName=porestudy-local
SlurmctldHost=$NODE(127.0.0.1)
SlurmUser=root
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
StateSaveLocation=$DIR/ctld
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/log/jobcomp.txt
MailProg=/bin/true
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerParameters=sched_interval=1
ReturnToService=2
MinJobAge=300
InactiveLimit=0
NodeName=$NODE NodeAddr=127.0.0.1 NodeHostname=$NODE CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
  # munge: reuse a running daemon, else start one (and remember it for `stop`).
  if ! (munge -n | unmunge) >/dev/null 2>&1; then
    install -d -o munge -g munge -m 0755 /run/munge
    install -d -o munge -g munge -m 0700 /etc/munge /var/log/munge
    install -d -o munge -g munge -m 0711 /var/lib/munge
    [ -s /etc/munge/munge.key ] || runuser -u munge -- mungekey --create --keyfile=/etc/munge/munge.key
    runuser -u munge -- munged
    for _ in $(seq 50); do (munge -n | unmunge) >/dev/null 2>&1 && break; sleep 0.1; done
    (munge -n | unmunge) >/dev/null 2>&1 || die "munged did not start (see /var/log/munge/munged.log)"
    cp /run/munge/munged.pid "$DIR/munged.pid" 2>/dev/null || true
  fi
  # -c: ignore any saved state, a fresh cluster every time.
  slurmctld -c -f "$SLURM_CONF" || die "slurmctld did not start"
  for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.2; done
  scontrol ping 2>/dev/null | grep -q UP || { tail -5 "$DIR/log/slurmctld.log" >&2; die "slurmctld not answering on port $PORT"; }
  slurmd -N "$NODE" -f "$SLURM_CONF" || die "slurmd did not start"
  local st
  for _ in $(seq 120); do
    st=$(sinfo -h -n "$NODE" -o %T 2>/dev/null | head -1 || true)
    case "$st" in idle | mixed | allocated) echo "SLURM_CONF=$SLURM_CONF"; return ;; esac
    sleep 0.5
  done
  tail -5 "$DIR/log/slurmd.log" >&2 || true
  die "node $NODE not idle after 60 s (state '$st')"
}

wait_job() {
  local job=$1 limit=${2:-600} t0=$SECONDS
  while squeue -h -j "$job" 2>/dev/null | grep -q .; do
    [ $((SECONDS - t0)) -le "$limit" ] || { scancel "$job"; die "job $job still queued after $limit s"; }
    sleep 0.25
  done
  # one line per finished task; the job and each array task carry JobId=/ArrayJobId= fields
  local lines
  lines=$(grep -E "(JobId|ArrayJobId)=$job( |$)" "$DIR/log/jobcomp.txt" 2>/dev/null || true)
  [ -n "$lines" ] || die "job $job: no record in $DIR/log/jobcomp.txt"
  if grep -v "JobState=COMPLETED" <<<"$lines" >&2; then die "job $job: some tasks did not complete"; fi
}

stop_pid() { # pidfile: TERM, then KILL after 10 s
  [ -s "$1" ] || return 0
  local p
  p=$(cat "$1")
  kill "$p" 2>/dev/null || return 0
  for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || return 0; sleep 0.2; done
  kill -9 "$p" 2>/dev/null || true
}

stop() {
  [ -d "$DIR" ] || return 0
  scancel --quiet --user=root 2>/dev/null || true
  stop_pid "$DIR/slurmd.pid"
  stop_pid "$DIR/slurmctld.pid"
  stop_pid "$DIR/munged.pid"
  rm -rf "$DIR"
}

case "${1:-}" in
  start) start ;;
  wait) [ $# -ge 2 ] || die "usage: $0 wait JOBID [TIMEOUT_S]"; wait_job "$2" "${3:-600}" ;;
  stop) stop ;;
  *) echo "usage: $0 start | wait JOBID [TIMEOUT_S] | stop" >&2; exit 2 ;;
esac
