#!/usr/bin/env bash
# A one-machine Slurm cluster for trying and testing deploy/slurm (tests/slurm.rs): munge,
# slurmctld and slurmd on localhost, from Debian's slurm-wlm and munge packages (.ci/setup
# installs them). Process tracking by /proc (proctrack/linuxproc), no cgroups, no task plugin,
# no accounting; the configuration, state, spool and logs live in one folder.
#
#   deploy/slurm/local-cluster.sh start   # prints `export SLURM_CONF=…` for sbatch/squeue
#   deploy/slurm/local-cluster.sh stop
#
# PATHLAB_SLURM_DIR picks the folder (default /tmp/pathlab-slurm). Needs root (slurmd starts
# jobs as their user; munged and the daemons here run as root or munge).
set -euo pipefail
DIR="${PATHLAB_SLURM_DIR:-/tmp/pathlab-slurm}"
CONF="$DIR/slurm.conf"
# Ports away from the defaults (6817/6818), so a real cluster's daemons are not in the way.
CTLD_PORT="${PATHLAB_SLURMCTLD_PORT:-16817}"
SLURMD_PORT="${PATHLAB_SLURMD_PORT:-16818}"

die() { echo "local-cluster.sh: $*" >&2; exit 1; }

stop() {
    # munged only where this script started it (start_munge copies its pid file here).
    for pidfile in "$DIR/run/slurmd.pid" "$DIR/run/slurmctld.pid" "$DIR/run/munged.pid"; do
        if [ -s "$pidfile" ]; then
            local pid
            pid="$(cat "$pidfile")"
            kill "$pid" 2>/dev/null || true
            # Until it has exited (slurmctld saves its state first), so its port is free.
            for _ in $(seq 100); do
                [ -e "/proc/$pid" ] && ! grep -q '^State:.*Z' "/proc/$pid/status" 2>/dev/null || break
                sleep 0.1
            done
            rm -f "$pidfile"
        fi
    done
}

start_munge() {
    command -v munged >/dev/null || die "munged is missing: apt-get install -y munge (see .ci/setup)"
    if [ ! -s /etc/munge/munge.key ]; then
        mkdir -p /etc/munge
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 400 /etc/munge/munge.key
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
    if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
        if id munge >/dev/null 2>&1; then
            runuser -u munge -- /usr/sbin/munged || die "munged did not start"
        else
            /usr/sbin/munged --force || die "munged did not start"
        fi
        for _ in $(seq 50); do
            munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
            sleep 0.1
        done
        munge -n | unmunge >/dev/null || die "munge does not answer (munged log: /var/log/munge/munged.log)"
        mkdir -p "$DIR/run"
        cp /run/munge/munged.pid "$DIR/run/munged.pid" 2>/dev/null || true
    fi
}

write_conf() {
    local host cpus mem
    host="$(hostname -s)"
    cpus="$(nproc)"
    mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
    mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/run"
    cat > "$CONF" <<CONF
ClusterName=pathlab
SlurmctldHost=$host
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SlurmdTimeout=300
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
}

start() {
    command -v slurmctld >/dev/null || die "slurmctld is missing: apt-get install -y slurm-wlm (see .ci/setup)"
    [ "$(id -u)" -eq 0 ] || die "needs root (slurmd runs jobs as their user)"
    stop
    local port
    for port in "$CTLD_PORT" "$SLURMD_PORT"; do
        if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
            die "port $port is in use (another Slurm, or this script's cluster in another folder: stop it, or set PATHLAB_SLURMCTLD_PORT/PATHLAB_SLURMD_PORT)"
        fi
    done
    start_munge
    write_conf
    export SLURM_CONF="$CONF"
    # -c: a clean start (no jobs from an earlier run).
    slurmctld -c -f "$CONF" || die "slurmctld did not start: $(tail -5 "$DIR/log/slurmctld.log" 2>/dev/null)"
    slurmd -f "$CONF" || die "slurmd did not start: $(tail -5 "$DIR/log/slurmd.log" 2>/dev/null)"
    local host state="" daemon
    host="$(hostname -s)"
    for _ in $(seq 100); do
        state="$(sinfo -h -n "$host" -o %t 2>/dev/null || true)"
        case "$state" in idle*|mix*|alloc*) break ;; esac
        sleep 0.2
    done
    case "$state" in
        idle*|mix*|alloc*) ;;
        *) die "the node did not come up (state '$state'); slurmctld: $(tail -3 "$DIR/log/slurmctld.log" 2>/dev/null); slurmd: $(tail -3 "$DIR/log/slurmd.log" 2>/dev/null)" ;;
    esac
    for daemon in slurmctld slurmd; do
        kill -0 "$(cat "$DIR/run/$daemon.pid" 2>/dev/null || echo 0)" 2>/dev/null \
            || die "$daemon is not running: $(tail -3 "$DIR/log/$daemon.log" 2>/dev/null)"
    done
    echo "export SLURM_CONF=$CONF"
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    *) die "usage: $0 start|stop" ;;
esac
