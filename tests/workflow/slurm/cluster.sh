#!/usr/bin/env bash
# A one-node SLURM cluster on localhost, for testing the workflow's SLURM profile.
#   tests/workflow/slurm/cluster.sh start   install (Debian packages) and start munge, slurmctld, slurmd
#   tests/workflow/slurm/cluster.sh stop    stop the daemons this script started (by their pid files)
# Needs root. State lives in $SLURM_TEST_DIR (default /tmp/sdconsensus-slurm).
set -euo pipefail
dir=${SLURM_TEST_DIR:-/tmp/sdconsensus-slurm}
host=$(hostname -s)

start() {
  if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "installing slurm-wlm and munge"
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
  fi
  mkdir -p "$dir"/{state,spool,log,run}
  # munge: a fresh key, a daemon of our own
  mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
  fi
  chown munge:munge /etc/munge/munge.key /var/lib/munge /var/log/munge /run/munge 2>/dev/null || true
  chmod 400 /etc/munge/munge.key
  if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    munged --force --pid-file="$dir/run/munged.pid" 2>/dev/null || \
      sudo -u munge munged --force
    sleep 1
  fi
  munge -n | unmunge >/dev/null
  # slurm.conf must be at the default path: jobs started by srun inside a batch job
  # do not see a SLURM_CONF exported by the submitting shell
  mkdir -p /etc/slurm
  if [ -f /etc/slurm/slurm.conf ] && [ ! -f "$dir/slurm.conf.orig" ]; then
    cp /etc/slurm/slurm.conf "$dir/slurm.conf.orig"
  fi
  cat > /etc/slurm/slurm.conf <<CONF
ClusterName=local
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
NodeName=$host CPUs=$(nproc) RealMemory=8000 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  slurmctld
  slurmd
  for _ in $(seq 1 30); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qE '^idle'; then
      echo "slurm up: $(sinfo -h -o '%P %D %T')"
      return 0
    fi
    sleep 1
  done
  echo "slurm did not come up; logs in $dir/log" >&2
  tail -n 20 "$dir"/log/*.log >&2 || true
  return 1
}

stop() {
  for d in slurmd slurmctld munged; do
    pidfile="$dir/run/$d.pid"
    if [ -f "$pidfile" ]; then
      kill "$(cat "$pidfile")" 2>/dev/null || true
      rm -f "$pidfile"
    fi
  done
  if [ -f "$dir/slurm.conf.orig" ]; then
    mv "$dir/slurm.conf.orig" /etc/slurm/slurm.conf
  fi
  echo "slurm stopped"
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  *) echo "usage: $0 start|stop" >&2; exit 2 ;;
esac
