#!/bin/bash
# A single-node Slurm cluster on this machine, for testing sweeps/slurm_array.sh:
# munged, slurmctld and slurmd on localhost, every file under one folder.
#
#   sweeps/slurm/cluster.sh install          # apt-get slurm-wlm and munge (as root, if missing)
#   sweeps/slurm/cluster.sh start DIR        # write DIR/slurm.conf, a munge key, start the daemons
#   export SLURM_CONF=DIR/slurm.conf         # then sbatch, squeue, scancel, sacct talk to it
#   sweeps/slurm/cluster.sh stop DIR         # stop the daemons (DIR is left for the logs)
#
# No systemd and no cgroups are needed: the daemons run in the foreground (-D)
# in the background of this shell's session, jobs are tracked by process
# tree (ProctrackType=proctrack/linuxproc) and not confined (TaskPlugin=task/none).
# The node offers all CPUs of the machine; ports SLURM_PORT and SLURM_PORT+1
# (default 16817, 16818) so that a system Slurm on 6817/6818 is not disturbed.
set -euo pipefail

usage() {
    echo "usage: $0 install | start DIR | stop DIR" >&2
    exit 2
}

need() {
    for cmd in munged slurmctld slurmd sbatch squeue scancel; do
        command -v "$cmd" >/dev/null || return 1
    done
}

install() {
    if need; then
        return 0
    fi
    if [[ $(id -u) != 0 ]]; then
        echo "slurm-wlm and munge are missing; as root: apt-get install slurm-wlm munge" >&2
        exit 1
    fi
    echo "installing slurm-wlm and munge (apt-get)" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
    need || { echo "slurm-wlm installed, but its commands are still missing" >&2; exit 1; }
}

# Waits up to $2 seconds for command $1 to succeed.
wait_for() {
    local i
    for ((i = 0; i < $2 * 10; i++)); do
        if eval "$1" >/dev/null 2>&1; then return 0; fi
        sleep 0.1
    done
    return 1
}

write_conf() {
    local dir=$1 port=${SLURM_PORT:-16817} cpus
    cpus=$(nproc)
    cat >"$dir/slurm.conf" <<CONF
# Single-node test cluster written by sweeps/slurm/cluster.sh.
ClusterName=pushrec
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$(id -un)
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
MinJobAge=3600
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
}

start() {
    local dir=$1
    install
    mkdir -p "$dir"/{munge,state,spool,run,log}
    dir=$(cd "$dir" && pwd)
    chmod 700 "$dir/munge"
    write_conf "$dir"
    if [[ ! -f $dir/munge/munge.key ]]; then
        dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
        chmod 400 "$dir/munge/munge.key"
    fi
    export SLURM_CONF=$dir/slurm.conf
    setsid munged -F --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
        --pid-file="$dir/run/munged.pid" --log-file="$dir/log/munged.log" \
        --seed-file="$dir/munge/munged.seed" >>"$dir/log/munged.out" 2>&1 </dev/null &
    echo $! >"$dir/run/munged.bg"
    wait_for "munge -S '$dir/munge/munge.socket' -n </dev/null | unmunge -S '$dir/munge/munge.socket'" 10 ||
        { echo "munged did not start; see $dir/log/munged.*" >&2; tail -5 "$dir/log/munged."* >&2; exit 1; }
    setsid slurmctld -D -f "$SLURM_CONF" >>"$dir/log/slurmctld.out" 2>&1 </dev/null &
    echo $! >"$dir/run/slurmctld.bg"
    wait_for "scontrol ping | grep -q UP" 20 ||
        { echo "slurmctld did not start; see $dir/log/slurmctld.*" >&2; tail -20 "$dir/log/slurmctld."* >&2; exit 1; }
    setsid slurmd -D -N localhost -f "$SLURM_CONF" >>"$dir/log/slurmd.out" 2>&1 </dev/null &
    echo $! >"$dir/run/slurmd.bg"
    wait_for "sinfo -h -N -o %T | grep -Eq '^(idle|mixed|allocated)'" 30 ||
        { echo "slurmd did not register; see $dir/log/slurmd.*" >&2; tail -20 "$dir/log/slurmd."* >&2; exit 1; }
    echo "Slurm up: SLURM_CONF=$SLURM_CONF ($(sinfo -h -N -o '%N %c CPUs %T'))" >&2
}

stop() {
    local dir=$1 name pid
    for name in slurmd slurmctld munged; do
        [[ -f $dir/run/$name.bg ]] || continue
        pid=$(cat "$dir/run/$name.bg")
        kill "$pid" 2>/dev/null || true
        wait_for "! kill -0 $pid" 15 || kill -9 "$pid" 2>/dev/null || true
        rm -f "$dir/run/$name.bg"
    done
}

case "${1:-}" in
    install) install ;;
    start) [[ $# == 2 ]] || usage; start "$2" ;;
    stop) [[ $# == 2 ]] || usage; stop "$2" ;;
    *) usage ;;
esac
