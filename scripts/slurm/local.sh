#!/usr/bin/env bash
# A single-node Slurm on this machine (docs/slurm.md): munge, slurmctld and slurmd from Debian's
# packages, with a slurm.conf generated for this host in a folder of their own.
#   scripts/slurm/local.sh up DIR    install if needed, start, wait for the node; prints the
#                                    line to eval: export SLURM_CONF=DIR/slurm.conf
#   scripts/slurm/local.sh down DIR  stop every daemon that `up DIR` started
# Needs root: the daemons run as root (../shared/notes/slurm-on-this-machine.md).
set -euo pipefail
cmd=${1:-}; tmp=${2:-}
case $cmd in up | down) ;; *) echo "local.sh: expected 'up DIR' or 'down DIR', got '${*}'" >&2; exit 2 ;; esac
[ -n "$tmp" ] || { echo "local.sh $cmd: expected a folder for the daemons' files" >&2; exit 2; }
if [ "$cmd" = down ]; then
  for p in "$tmp/slurmd.pid" "$tmp/slurmctld.pid" "$tmp/munged.pid"; do
    [ -f "$p" ] && kill "$(cat "$p")" 2>/dev/null || true
  done
  sleep 1
  for p in "$tmp/slurmd.pid" "$tmp/slurmctld.pid" "$tmp/munged.pid"; do
    [ -f "$p" ] && kill -9 "$(cat "$p")" 2>/dev/null || true
  done
  exit 0
fi
[ "$(id -u)" -eq 0 ] || { echo "local.sh up: needs root to run munged, slurmctld and slurmd" >&2; exit 1; }
mkdir -p "$tmp"
tmp=$(cd "$tmp" && pwd)
{
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "== apt-get install slurm-wlm munge"
  # The vcan suite's guest may be installing its own packages beside this: wait for dpkg's lock.
  apt-get -o DPkg::Lock::Timeout=600 update -qq || { sleep 30; apt-get -o DPkg::Lock::Timeout=600 update -qq; }
  DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -qq slurm-wlm munge >/dev/null
fi

# munge: a key of its own unless the machine has one, and a daemon of its own on its own socket.
mkdir -p /etc/munge /run/munge /var/log/munge /var/lib/munge
[ -s /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
chown munge:munge /etc/munge/munge.key /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
chmod 400 /etc/munge/munge.key
sock=$tmp/munge.socket
munged --force --socket="$sock" --pid-file="$tmp/munged.pid" --log-file="$tmp/munged.log" 2>"$tmp/munged.err" \
  || { cat "$tmp/munged.err"; exit 1; }
munge -S "$sock" -n | unmunge -S "$sock" | grep -q 'STATUS: *Success' || { echo "local.sh up: munge does not work"; exit 1; }

host=$(hostname -s)
export SLURM_CONF=$tmp/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=emu
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
SlurmctldPort=$((20000 + RANDOM % 20000))
SlurmdPort=$((40000 + RANDOM % 20000))
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$(nproc) RealMemory=4000 State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
mkdir -p "$tmp/state" "$tmp/spool"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && break
  sleep 1
done
sinfo -h -o %t | grep -q idle || { echo "local.sh up: the node did not come up"; cat "$tmp"/slurm*.log; exit 1; }
echo "== Slurm $(sinfo -V | awk '{print $2}') up on $host ($(nproc) CPUs)"

} >&2
echo "export SLURM_CONF=$SLURM_CONF"
