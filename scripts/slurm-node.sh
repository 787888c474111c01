#!/usr/bin/env bash
# A real one-node Slurm cluster on this machine, for the tests and for trying the Slurm engine:
# munged, slurmctld and slurmd from Debian's packages, every file of theirs in one folder.
#   scripts/slurm-node.sh start DIR   installs the packages when missing (root), configures and
#                                     starts the daemons, waits until the node is idle, and prints
#                                     the line to use it: export SLURM_CONF=DIR/slurm.conf
#   scripts/slurm-node.sh stop DIR    stops the daemons by the PIDs in their pid files
#   scripts/slurm-node.sh status DIR  the node's state (exit 1 when the cluster is not up)
# SIMBUS_SLURM_PORT (default 6817) is slurmctld's port; slurmd takes the next one. No systemd,
# no cgroups, no accounting database: what a single machine needs and nothing more. The settings
# and why each matters are in docs/cluster.md.
set -euo pipefail

usage() { echo "usage: $0 start|stop|status DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
action=$1
mkdir -p "$2"
dir=$(cd "$2" && pwd)
conf="$dir/slurm.conf"
export SLURM_CONF="$conf"

install_packages() {
    local missing=()
    for tool in slurmctld slurmd sbatch munged; do
        command -v "$tool" > /dev/null || PATH="$PATH:/usr/sbin" command -v "$tool" > /dev/null || missing+=("$tool")
    done
    [ ${#missing[@]} -eq 0 ] && return
    if [ "$(id -u)" -ne 0 ]; then
        echo "$0: ${missing[*]} missing; install slurmctld slurmd slurm-client munge (as root)" >&2
        exit 1
    fi
    echo "$0: installing slurmctld slurmd slurm-client munge" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q > /dev/null
    apt-get install -y -q --no-install-recommends slurmctld slurmd slurm-client munge > /dev/null
}

write_conf() {
    local host port cpus
    host=$(hostname -s)
    port=${SIMBUS_SLURM_PORT:-6817}
    cpus=$(nproc)
    if ! getent hosts "$host" > /dev/null; then
        echo "$0: the host name $host does not resolve; add it to /etc/hosts (127.0.0.1 $host)" >&2
        exit 1
    fi
    mkdir -p "$dir/state" "$dir/spool"
    cat > "$conf" <<EOF
# A one-node cluster written by scripts/slurm-node.sh.
ClusterName=simbus
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
# No cgroups or systemd here: processes are tracked by their parents, tasks are not bound.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
# No sacct without a database: finished tasks' states stay in this file.
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobcomp.txt
ReturnToService=2
MpiDefault=none
# Without these an array's tasks start with seconds between them.
SchedulerParameters=batch_sched_delay=0
Epilog=/bin/true
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

running() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2> /dev/null; }

start_munge() {
    mkdir -p "$dir/munge"
    chown munge:munge "$dir/munge"
    # munged refuses a socket folder others cannot enter (mode 700: "Socket is inaccessible").
    chmod 755 "$dir/munge"
    if ! runuser -u munge -- test -x "$dir/munge"; then
        echo "$0: the munge user cannot enter $dir/munge (a folder above it is not searchable by others, as mktemp -d's are): start the cluster in a folder others can enter" >&2
        exit 1
    fi
    running "$dir/munge/munged.pid" && return
    runuser -u munge -- /usr/sbin/munged --socket="$dir/munge/munge.socket" --pid-file="$dir/munge/munged.pid" \
        --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed" --force
    munge -n --socket="$dir/munge/munge.socket" | unmunge --socket="$dir/munge/munge.socket" > /dev/null
}

wait_idle() {
    local state
    for _ in $(seq 1 150); do
        state=$(sinfo -h -o %T 2> /dev/null || true)
        case "$state" in
            idle*|mixed*|allocated*) return 0 ;;
        esac
        sleep 0.1
    done
    echo "$0: the node is not up after 15 s (state: ${state:-none}); see $dir/slurmctld.log and $dir/slurmd.log" >&2
    return 1
}

stop_pid() {
    local file=$1 pid
    running "$file" || return 0
    pid=$(cat "$file")
    kill -TERM "$pid"
    for _ in $(seq 1 100); do
        kill -0 "$pid" 2> /dev/null || return 0
        sleep 0.1
    done
    kill -KILL "$pid" 2> /dev/null || true
}

case "$action" in
    start)
        install_packages
        export PATH="$PATH:/usr/sbin"
        write_conf
        start_munge
        running "$dir/slurmctld.pid" || slurmctld -f "$conf"
        running "$dir/slurmd.pid" || slurmd -f "$conf"
        wait_idle
        echo "export SLURM_CONF=$conf"
        ;;
    stop)
        stop_pid "$dir/slurmd.pid"
        stop_pid "$dir/slurmctld.pid"
        stop_pid "$dir/munge/munged.pid"
        ;;
    status)
        running "$dir/slurmctld.pid" && running "$dir/slurmd.pid" || { echo "down"; exit 1; }
        sinfo -h -o %T
        ;;
    *) usage ;;
esac
