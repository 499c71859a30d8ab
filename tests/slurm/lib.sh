# What the Slurm tests (faults.sh, pipeline.sh, smoke.sh) share; each
# sources it:  . "$here/lib.sh"
#
#   join_cluster NAME STATE    sources STATE/env.sh, checks the cluster
#                              answers, sets cpus (the node's CPUs); exits 1
#                              with one line `NAME: …` when it cannot
#   check WHAT COMMAND...      runs COMMAND: `ok - WHAT` or `not ok - WHAT`
#   measured TEXT...           a `measured: TEXT` line
#   same A B                   whether A and B are the same string
#   seconds A B                B - A in seconds, one decimal
#   summary NAME               `NAME: N passed, N failed`; fails if one did

passed=0 failed=0

join_cluster() {  # name state
    local name=$1 state=$2
    [[ -e $state/env.sh ]] || { echo "$name: no cluster at $state: run tests/slurm/start.sh first" >&2; exit 1; }
    . "$state/env.sh"
    sinfo -h >/dev/null || { echo "$name: the cluster at $state does not answer" >&2; exit 1; }
    cpus=$(sinfo -h -N -o %c | head -n1)
}

check() {  # description command...
    local what=$1; shift
    if "$@"; then
        echo "ok - $what"; passed=$((passed + 1))
    else
        echo "not ok - $what"; failed=$((failed + 1))
    fi
}

measured() { echo "measured: $*"; }
same() { [[ "$1" == "$2" ]]; }
seconds() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

summary() {  # name
    echo "$1: $passed passed, $failed failed"
    (( failed == 0 ))
}
