#!/usr/bin/env bash
# Stop the daemons that tests/slurm/start.sh started, by the pids it
# recorded in STATE/pids, and check that none is left.
#
#   bash tests/slurm/stop.sh [STATE]      # STATE defaults to target/slurm
#
# Only those pids are signalled: never a process found by name, since other
# sessions on this host may run Slurm or MUNGE of their own. Each gets
# SIGTERM, then up to SLURM_STOP_WAIT seconds (default 10), then SIGKILL.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
state=$(realpath -m "${1:-$repo/target/slurm}")
wait_s=${SLURM_STOP_WAIT:-10}

[[ -e $state/pids ]] || { echo "stop.sh: no $state/pids: nothing was started there" >&2; exit 0; }

# A recorded pid is ours only while it still runs the program we started: a
# pid reused by an unrelated process after ours exited must not be killed.
# A zombie (exited, not yet reaped by whoever adopted it) counts as gone.
ours() {  # name pid
    local out st comm
    out=$(ps -p "$2" -o stat=,comm= 2>/dev/null) || return 1
    read -r st comm <<<"$out"
    [[ $st != Z* && $comm == "$1" ]]
}

# Jobs still running would leave their slurmstepd (which slurmd forks off
# and does not wait for) behind; cancel them while slurmctld is still up
# and give the steps KillWait to end.
if [[ -e $state/slurm.conf ]] && ours slurmctld "$(awk '$1 == "slurmctld" { print $2 }' "$state/pids")"; then
    export SLURM_CONF=$state/slurm.conf
    if [[ -n $(squeue -h -o %i 2>/dev/null) ]]; then
        scancel --full --quiet $(squeue -h -o %i) 2>/dev/null || true
        for _ in $(seq 1 $((wait_s * 4))); do
            [[ -z $(squeue -h -o %i 2>/dev/null) ]] && break
            sleep 0.25
        done
    fi
fi

# slurmd first (it reports to slurmctld), munged last (both use it).
names=()
pids=()
for name in slurmd slurmctld munged; do
    pid=$(awk -v n="$name" '$1 == n { print $2 }' "$state/pids")
    [[ -n $pid ]] || continue
    if ours "$name" "$pid"; then
        kill -TERM "$pid" 2>/dev/null || true
        names+=("$name")
        pids+=("$pid")
    fi
done

# Wait for each to exit; KILL the ones that do not in time.
t_term=$EPOCHREALTIME
deadline=$((SECONDS + wait_s))
for i in "${!pids[@]}"; do
    while ours "${names[$i]}" "${pids[$i]}" && (( SECONDS < deadline )); do
        sleep 0.1
    done
    if ours "${names[$i]}" "${pids[$i]}"; then
        echo "stop.sh: ${names[$i]} (pid ${pids[$i]}) ignored SIGTERM for ${wait_s}s; SIGKILL" >&2
        kill -KILL "${pids[$i]}" 2>/dev/null || true
    fi
done

t_exited=$EPOCHREALTIME

# The daemons were adopted by pid 1 when start.sh exited; an exited one is
# a zombie until pid 1 reaps it (this container's init takes a few seconds).
# Wait for the pids to vanish from `ps -p` altogether; a zombie is dead, so
# one that outlasts the wait is reported, not failed.
left=()
zombies=()
for i in "${!pids[@]}"; do
    for _ in $(seq 1 $((wait_s * 10))); do
        ps -p "${pids[$i]}" >/dev/null 2>&1 || break
        sleep 0.1
    done
    if ours "${names[$i]}" "${pids[$i]}"; then
        left+=("${names[$i]}:${pids[$i]}")
    elif ps -p "${pids[$i]}" >/dev/null 2>&1; then
        zombies+=("${pids[$i]}")
    fi
done
if [[ ${#left[@]} -gt 0 ]]; then
    echo "stop.sh: still running: ${left[*]}" >&2
    exit 1
fi
[[ ${#zombies[@]} -eq 0 ]] || echo "stop.sh: exited, not yet reaped by pid 1: ${zombies[*]}" >&2
mv "$state/pids" "$state/pids.stopped"
# munged's folder, where start.sh put it under /tmp (STATE/munge-dir).
munge_dir=$(cat "$state/munge-dir" 2>/dev/null || true)
[[ $munge_dir == /tmp/chain-munge.* ]] && rm -rf "$munge_dir"
rm -f "$state/munge-dir"
awk -v a="$t_term" -v b="$t_exited" -v c="$EPOCHREALTIME" -v w="${names[*]:-nothing} (${pids[*]:-})" \
    'BEGIN { printf "stop.sh: stopped %s: exited %.1f s after SIGTERM, gone from ps after %.1f s\n", w, b - a, c - a }' >&2
