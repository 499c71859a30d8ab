#!/usr/bin/env bash
# The whole Slurm smoke test in one command: install (if needed), start a
# private cluster, run smoke.sh, stop the cluster, whatever happened.
#
#   bash tests/slurm/run.sh [STATE]      # STATE defaults to target/slurm
#
# Prints the seconds each phase took. Exits with smoke.sh's status, or
# non-zero if the cluster could not be started or stopped cleanly.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
state=$(realpath -m "${1:-$here/../../target/slurm}")

phase() {  # name command...
    local name=$1 t0=$EPOCHREALTIME rc=0; shift
    "$@" || rc=$?
    awk -v n="$name" -v a="$t0" -v b="$EPOCHREALTIME" -v r="$rc" \
        'BEGIN { printf "slurm: %-7s %6.1f s%s\n", n, b - a, (r ? "  (failed, status " r ")" : "") }' >&2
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
phase smoke bash "$here/smoke.sh" "$state"
