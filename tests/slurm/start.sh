#!/usr/bin/env bash
# Start a private one-node Slurm cluster on this host: munged, slurmctld and
# slurmd, each as a background process whose pid is recorded, with all their
# configuration, state, sockets, pid files and logs in one state folder.
#
#   bash tests/slurm/start.sh [STATE]     # STATE defaults to target/slurm
#   . STATE/env.sh                        # SLURM_CONF for sinfo, srun, salloc ...
#   bash tests/slurm/stop.sh [STATE]      # stops exactly what this started
#
# Nothing outside STATE is written or read (no /etc/slurm, /etc/munge,
# /run/munge; munged's folder alone goes under /tmp when a folder above
# STATE is private, below),
# and the TCP ports are chosen free at start, so several such
# clusters (other sessions, other worktrees) can run on one host side by side.
#
# Environment (all optional):
#   SLURM_START_TIMEOUT  seconds to wait for the node to be idle (default 60)
#   SLURM_KILLWAIT       KillWait: seconds between SIGTERM and SIGKILL when a
#                        step is cancelled or times out (default 5; Slurm's 30)
#   SLURM_PROCTRACK, SLURM_TASKPLUGIN, SLURM_SELECT   override the plugins
#   SLURM_SELECT_PARAMS  SelectTypeParameters (default CR_CPU; CR_CPU_Memory
#                        to try a cluster where memory is consumable)
#
# Needs: tests/slurm/install.sh done, root (slurmd must start tasks as the
# submitting user, and munged's key must be owned by the daemon's user).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
state=$(realpath -m "${1:-$repo/target/slurm}")
timeout=${SLURM_START_TIMEOUT:-60}

die() { echo "start.sh: $*" >&2; exit 1; }

for cmd in munged munge unmunge slurmctld slurmd sinfo ps; do
    command -v "$cmd" >/dev/null || die "$cmd not found: run tests/slurm/install.sh first"
done
[[ $(id -u) -eq 0 ]] || die "must run as root (slurmd launches tasks as their user)"

# A previous start whose daemons are still up: refuse rather than start a
# second set that would fight over the same folder.
if [[ -s $state/pids ]]; then
    while read -r name pid; do
        if ps -p "$pid" >/dev/null 2>&1; then
            die "$name (pid $pid) from an earlier start is still running; run tests/slurm/stop.sh $state"
        fi
    done <"$state/pids"
fi

# Unix sockets (munged's, slurmstepd's in the spool folder, named
# <node>_<job>.<step>) are limited to 107 bytes of path; fail early and
# clearly instead of with a bind error deep inside a daemon's log.
(( ${#state} <= 64 )) || die "state folder path too long for Unix sockets (${#state} > 64 chars): $state"

# A fresh cluster every start: the job and node state of an old run would
# only get in the way of a test. Remove just the parts this script makes.
rm -rf "$state"/{munge,ctld,spool,run,log} "$state"/{slurm.conf,env.sh,pids}
mkdir -p "$state"/{ctld,spool,run,log}
# munged refuses a key or socket folder that group or others can write to
# and a key that others can read, and wants the socket's folder and every
# folder above it searchable by all (clients of every user connect to it):
# 755, key 600. Where a folder above STATE is private (a clone inside
# `mktemp -d`, mode 700), its folder goes under /tmp instead (sticky and
# searchable by all), recorded in STATE/munge-dir for stop.sh to remove.
searchable_by_all() {  # every folder from / down to $1 has o+x
    local d=$1
    while [[ $d != / ]]; do
        [[ $(( 8#$(stat -c %a "$d") & 1 )) -eq 1 ]] || return 1
        d=$(dirname "$d")
    done
}
old_munge=$(cat "$state/munge-dir" 2>/dev/null || true)
[[ $old_munge == /tmp/chain-munge.* ]] && rm -rf "$old_munge"
rm -f "$state/munge-dir"
if searchable_by_all "$state"; then
    munge_dir=$state/munge
    mkdir -m 755 "$munge_dir"
else
    munge_dir=$(mktemp -d /tmp/chain-munge.XXXXXX)
    chmod 755 "$munge_dir"
    echo "$munge_dir" >"$state/munge-dir"
fi

node=$(hostname -s)
cpus=$(nproc)
mem_mb=$(awk '/^MemTotal:/ { print int($2 / 1024) }' /proc/meminfo)

# Two free TCP ports (slurmctld, slurmd): the first pair, from a start that
# depends on the state folder, that no socket on this host listens on. Read
# from /proc/net/tcp{,6} (state 0A = LISTEN) so no extra tool is needed.
# (Debian's awk is mawk, without strtonum: the hex is decoded by bash.)
listening=$(cat /proc/net/tcp /proc/net/tcp6 2>/dev/null |
            while read -r _ local _ st _; do
                if [[ $st == 0A ]]; then echo $((16#${local##*:})); fi
            done | sort -un)
is_free() { ! grep -qx "$1" <<<"$listening"; }
port=$(( 20000 + $(cksum <<<"$state" | cut -d' ' -f1) % 20000 ))
until is_free "$port" && is_free $((port + 1)); do
    port=$((port + 2))
    (( port < 65000 )) || port=20000
done
ctld_port=$port
slurmd_port=$((port + 1))

# Process tracking and task binding. proctrack/cgroup and task/cgroup need a
# writable cgroup hierarchy, which a container (this one included: gVisor,
# cgroupfs read-only) does not give; proctrack/linuxproc finds a step's
# processes through /proc's parent links and needs nothing, task/affinity
# pins each step to its CPUs with sched_setaffinity.
proctrack=${SLURM_PROCTRACK:-proctrack/linuxproc}
taskplugin=${SLURM_TASKPLUGIN:-task/affinity}
# cons_tres with CR_CPU: CPUs are the consumable, so `srun -n1 --exclusive`
# steps of one allocation each take one CPU and run side by side. Memory is
# deliberately not consumable (no CR_*_Memory): a step with no --mem would
# otherwise be given all of the node's memory and serialise the others.
select=${SLURM_SELECT:-select/cons_tres}
select_params=${SLURM_SELECT_PARAMS:-CR_CPU}
killwait=${SLURM_KILLWAIT:-5}

cat >"$state/slurm.conf" <<EOF
# Written by tests/slurm/start.sh for a private one-node test cluster.
ClusterName=chaintest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_dir/munge.socket.2
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/run/slurmctld.pid
SlurmdPidFile=$state/run/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No accounting daemon, no mail: a test cluster records nothing.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MailProg=/bin/true
MpiDefault=none
ProctrackType=$proctrack
TaskPlugin=$taskplugin
SelectType=$select
SelectTypeParameters=$select_params
SchedulerType=sched/backfill
# The node counts as configured (CPUs, memory) even if slurmd measures it
# a little differently, instead of being drained.
SlurmdParameters=config_overrides
ReturnToService=2
# Cancel and time-out: SIGTERM, KillWait seconds for cleanup, then SIGKILL;
# no grace minutes past a time limit.
KillWait=$killwait
OverTimeLimit=0
InactiveLimit=0
# Finished jobs leave squeue/scontrol after MinJobAge seconds.
MinJobAge=300
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=UNLIMITED State=UP
EOF

cat >"$state/env.sh" <<EOF
# Source this to talk to the cluster that tests/slurm/start.sh started.
export SLURM_CONF=$state/slurm.conf
EOF
export SLURM_CONF=$state/slurm.conf

# From here on, a failure stops whatever was already started, so a failed
# start never leaves daemons behind.
started=0
cleanup() {
    if [[ $started -eq 0 && -s $state/pids ]]; then
        bash "$here/stop.sh" "$state" >&2 || true
    fi
}
trap cleanup EXIT

show_logs() {
    local f
    for f in "$state"/log/*; do
        [[ -s $f ]] || continue
        echo "----- $f (last 30 lines)" >&2
        tail -n 30 "$f" >&2
    done
}

# Each daemon runs in the foreground (-F / -D) as a background job of this
# script, so $! is the daemon itself: no pid file race, no daemonising fork
# to chase. setsid puts it in its own session, away from this terminal's
# Ctrl-C and the caller's process group.
launch() {
    local name=$1; shift
    setsid "$@" </dev/null >>"$state/log/$name.stderr" 2>&1 &
    echo "$name $!" >>"$state/pids"
}

alive_or_die() {
    local name pid
    while read -r name pid; do
        ps -p "$pid" >/dev/null 2>&1 || { show_logs; die "$name (pid $pid) exited during start"; }
    done <"$state/pids"
}

# MUNGE: a fresh 1024-byte key for this cluster only.
dd if=/dev/urandom of="$munge_dir/munge.key" bs=1024 count=1 status=none
chmod 600 "$munge_dir/munge.key"
launch munged munged -F \
    --key-file="$munge_dir/munge.key" \
    --socket="$munge_dir/munge.socket.2" \
    --pid-file="$munge_dir/munged.pid" \
    --seed-file="$munge_dir/munged.seed" \
    --log-file="$state/log/munged.log"

# slurmctld talks to munged at once; wait until a credential round-trips.
t0=$SECONDS
until munge -n -S "$munge_dir/munge.socket.2" 2>/dev/null |
      unmunge -S "$munge_dir/munge.socket.2" >/dev/null 2>&1; do
    alive_or_die
    (( SECONDS - t0 < timeout )) || { show_logs; die "munged not answering after ${timeout}s"; }
    sleep 0.2
done

# -c: no state to recover (the folder is new); -D: foreground.
launch slurmctld slurmctld -D -c -f "$state/slurm.conf"
launch slurmd slurmd -D -f "$state/slurm.conf" -N "$node"

until [[ $(sinfo -h -N -n "$node" -o %T 2>/dev/null) == idle ]]; do
    alive_or_die
    if (( SECONDS - t0 >= timeout )); then
        sinfo -N -l >&2 || true
        show_logs
        die "node $node not idle after ${timeout}s"
    fi
    sleep 0.5
done
started=1

echo "start.sh: node $node idle (${cpus} CPUs, ${mem_mb} MB) after $((SECONDS - t0)) s;" \
     "ports $ctld_port/$slurmd_port; pids: $(tr '\n' ' ' <"$state/pids")" >&2
echo "start.sh: . $state/env.sh   # then sinfo, salloc, srun" >&2
