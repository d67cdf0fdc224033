#!/bin/bash
# A single-node Slurm on this machine (Debian's slurm-wlm), to try the Table I job array for real.
# Run as root. Writes /etc/slurm/slurm.conf for this host (all its CPUs, one partition "debug"), then starts
# munged, slurmctld and slurmd in the background and prints their process ids (stop them with
# `kill <pid>` when done). Uses no cgroups (proctrack/linuxproc), so it works inside a container.
set -euo pipefail
command -v slurmctld >/dev/null || apt-get install -y slurm-wlm
host="$(hostname -s)"
cpus="$(nproc)"
mem_mb="$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))"
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=sparkrl
SlurmctldHost=${host}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=${host} CPUs=${cpus} RealMemory=${mem_mb} State=UNKNOWN
PartitionName=debug Nodes=${host} Default=YES MaxTime=INFINITE State=UP
CONF
[ -s /etc/munge/munge.key ] || mungekey --create
chown -R munge:munge /etc/munge /run/munge 2>/dev/null || true
pgrep -x munged >/dev/null || su -s /bin/sh munge -c munged 2>/dev/null || munged --force
slurmctld
slurmd
sleep 2
echo "munged $(pgrep -x munged | tr '\n' ' ')slurmctld $(pgrep -x slurmctld) slurmd $(pgrep -x slurmd)"
sinfo
