#!/usr/bin/env bash
# pipelines/lib/fanout.sh KEEP ENSEMBLE 'ANALYSIS LINE' ['ANALYSIS LINE'...]
#
# Runs every analysis of one ensemble trajectory as one stage, in turn,
# then removes the trajectory when KEEP is 0. Each line is a bash command
# (run under -eu -o pipefail) that reads ENSEMBLE and writes its own table.
#
# Why: the full study's 29 ensembles of 32 members over 1 s are 1.2·10⁸
# rows, ≈ 2 GB, each; kept, they need ≈ 56 GB of disk. With KEEP=0 an
# ensemble lives only while its analyses read it, so the disk holds about
# as many as make runs at once (-j). The figures.mk rule that calls this
# makes all of an ensemble's analyses together (a grouped target), and
# every target is .SECONDARY (the Makefile), so a removed ensemble is not
# run again while its analyses are up to date.
#
# A failing analysis fails the stage with its status, and the trajectory
# stays (a later make reuses it instead of simulating again); the tables of
# the analyses that did finish are complete files (each tool writes to a
# temporary name and renames) and make rebuilds the group as a whole.
set -euo pipefail
(( $# >= 3 )) || { echo "fanout.sh: error: expected KEEP ENSEMBLE and at least one analysis line, got $# arguments" >&2; exit 2; }
keep=$1
ensemble=$2
shift 2
case "$keep" in
    0|1) ;;
    *) echo "fanout.sh: error: KEEP must be 0 or 1, got '$keep'" >&2; exit 2 ;;
esac
[ -f "$ensemble" ] || { echo "fanout.sh: error: $ensemble: no such trajectory" >&2; exit 2; }
for line in "$@"; do
    bash -eu -o pipefail -c "$line"
done
if [ "$keep" = 0 ]; then
    rm -f -- "$ensemble"
fi
