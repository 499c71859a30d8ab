#!/usr/bin/env bash
# The Slurm tests in one command: install (if needed), start a private
# cluster, run the tests, stop the cluster, whatever happened.
#
#   bash tests/slurm/run.sh [STATE]      # STATE defaults to target/slurm
#   SLURM_TESTS='pipeline faults' bash tests/slurm/run.sh    # what CI runs
#
# SLURM_TESTS (default 'smoke pipeline faults'): tests/slurm/NAME.sh, each
# given STATE: smoke.sh (the launcher, signals and limits, measured; part c
# waits on Slurm's own time limit, 60-95 s), pipeline.sh (make all QUICK=1
# through srun against a local QUICK build), faults.sh (scancel, a time
# limit, make -k or not, resuming, on a sweep). Prints the seconds each phase
# took. Fails if a test failed or the cluster could not be started or
# stopped cleanly (no daemon may be left).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
state=$(realpath -m "${1:-$here/../../target/slurm}")

phase() {  # name command...
    local name=$1 t0=$EPOCHREALTIME rc=0; shift
    "$@" || rc=$?
    awk -v n="$name" -v a="$t0" -v b="$EPOCHREALTIME" -v r="$rc" \
        'BEGIN { printf "slurm: %-8s %6.1f s%s\n", n, b - a, (r ? "  (failed, status " r ")" : "") }' >&2
    return "$rc"
}

phase install bash "$here/install.sh"
phase start bash "$here/start.sh" "$state"
# From here the daemons run: stop them on every way out, and let a failed
# stop fail the run (a daemon left behind is a failure in itself).
stop() {
    local rc=$?
    phase stop bash "$here/stop.sh" "$state" || rc=1
    exit "$rc"
}
trap stop EXIT
# Every test runs, whatever the one before did; the run fails if one did.
failed=0
for t in ${SLURM_TESTS:-smoke pipeline faults}; do
    [[ -e $here/$t.sh ]] || { echo "run.sh: no test $t (tests/slurm/$t.sh)" >&2; failed=1; continue; }
    phase "$t" bash "$here/$t.sh" "$state" || failed=1
done
exit "$failed"
