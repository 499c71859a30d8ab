#!/usr/bin/env bash
# A stand-in for a pipeline stage that records how it is stopped.
#
#   probe.sh LOG RUN_S CLEANUP_S
#
# Runs for RUN_S seconds (a `sleep` child, waited for), appending one line
# per event to LOG: wall-clock time (seconds since the epoch, µs), pid,
# event. Events: start; `got SIG` for each signal received (TERM, INT, HUP,
# USR1, USR2, CONT, XCPU, ALRM); `child-exit N` when the sleep ends (143 if
# a SIGTERM killed it, 137 SIGKILL; a killed child makes the probe fail
# with the same status after lingering 2 s); on a terminating signal (TERM, INT,
# HUP) a cleanup of CLEANUP_S seconds, logged as it goes (cleanup-begin,
# cleanup-tick every 0.5 s, cleanup-done), then exit 128+signal. SIGKILL
# cannot be trapped: it shows as a cleanup that never reaches cleanup-done.
# Undisturbed it logs `done` and exits 0.
#
# The traps use only builtins ($EPOCHREALTIME, printf), so handling one
# signal forks nothing and cannot hide a second one arriving.
set -euo pipefail

log=$1 run_s=$2 cleanup_s=$3
child=

note() { printf '%s %s %s\n' "$EPOCHREALTIME" "$$" "$*" >>"$log"; }
now_us() { echo "${EPOCHREALTIME/./}"; }

cleanup() {  # signal-name status
    note "got $1"
    trap '' TERM INT HUP   # a second TERM must not cut the cleanup short
    note cleanup-begin
    local end=$(( $(now_us) + cleanup_s * 1000000 ))
    while (( $(now_us) < end )); do
        sleep 0.5
        note cleanup-tick
    done
    # Did the signal reach the child too (Slurm signals every process of the
    # step), or only this shell? Never leave it behind either way.
    if kill "$child" 2>/dev/null; then note "child was alive: killed"; else note "child already gone"; fi
    note cleanup-done
    exit "$2"
}

for s in USR1 USR2 CONT XCPU ALRM; do
    trap "note got $s" "$s"
done
trap 'cleanup TERM 143' TERM
trap 'cleanup INT 130' INT
trap 'cleanup HUP 129' HUP

note "start host=$(hostname -s) step=${SLURM_JOB_ID:-}.${SLURM_STEP_ID:-} cpus=$(nproc)"
# sleep in the background and wait, so a trap runs the moment a signal
# arrives instead of after the sleep ends. A trapped signal that does not
# end the probe (SIGCONT: Slurm sends it before SIGTERM) also makes `wait`
# return early, so wait again while the sleep lives: leaving early would
# orphan the sleep, and an orphan escapes proctrack/linuxproc (README.md).
sleep "$run_s" &
child=$!
status=0
while kill -0 "$child" 2>/dev/null; do
    wait "$child" || true
done
# The loop's last wait may have been cut short by a trap; the job table
# still holds the child's own status.
wait "$child" && status=0 || status=$?
note "child-exit $status"
if (( status > 128 )); then
    # The child was killed by a signal. Slurm signals a step's processes one
    # at a time (the child was seen to get SIGTERM ~1 ms before its parent),
    # so linger a moment for a signal meant for this shell, then fail with
    # the child's status, as a `set -e` stage script would.
    for _ in 1 2 3 4 5 6 7 8 9 10; do sleep 0.2; done
    note "exit $status"
    exit "$status"
fi
note done
