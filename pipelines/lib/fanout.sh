#!/usr/bin/env bash
# pipelines/lib/fanout.sh KEEP ENSEMBLE 'RUN LINE' 'ANALYSIS LINE' ['ANALYSIS LINE'...]
#
# One stage for one ensemble: RUN LINE writes the trajectory ENSEMBLE
# (skipped when ENSEMBLE exists and is newer than chain-sim: kept from an
# earlier build, or left by a failed analysis), then every analysis line
# reads it and writes its table, in turn; then, with KEEP = 0, ENSEMBLE is
# removed. Each line is a bash command, run under -eu -o pipefail.
#
# Why: the full study's 29 ensembles of 32 members over 1 s are 1.2·10⁸
# rows, ≈ 2 GB, each; kept, they need ≈ 56 GB of disk. With KEEP=0 an
# ensemble lives only while its stage runs, so the disk holds as many as
# stages run at once. The figures.mk rule that calls this makes all of an
# ensemble's tables together (a grouped target).
#
# A failing line fails the stage with its status. A finished trajectory
# stays then (a later make reuses it instead of simulating again); an
# interrupted run leaves what chain-sim leaves (nothing, or a checkpoint
# that resumable.sh resumes); tables of analyses that finished are complete
# files (each tool writes to a temporary name and renames), and make
# rebuilds the group as a whole.
set -euo pipefail
(( $# >= 4 )) || { echo "fanout.sh: error: expected KEEP ENSEMBLE, a run line and at least one analysis line, got $# arguments" >&2; exit 2; }
keep=$1
ensemble=$2
run=$3
shift 3
case "$keep" in
    0|1) ;;
    *) echo "fanout.sh: error: KEEP must be 0 or 1, got '$keep'" >&2; exit 2 ;;
esac
bin=${BIN:-target/release}
if [ -f "$ensemble" ] && [ "$ensemble" -nt "$bin/chain-sim" ]; then
    echo "fanout.sh: $ensemble is newer than chain-sim: reused" >&2
else
    mkdir -p "$(dirname "$ensemble")"
    bash -eu -o pipefail -c "$run"
fi
for line in "$@"; do
    bash -eu -o pipefail -c "$line"
done
if [ "$keep" = 0 ]; then
    rm -f -- "$ensemble"
fi
