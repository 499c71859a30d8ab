#!/usr/bin/env bash
# pipelines/lib/fanout.sh KEEP ENSEMBLE 'RUN TO FILE' 'RUN' MANY-OPTIONS...
#
# One stage for one ensemble: its run, read once by `chain-analyze many`,
# which writes every table (MANY-OPTIONS: --vmax FILE --fluctuation FILE
# --fluctuation-tau-us T …, passed as they are; each table is byte for byte
# what the single analysis writes).
#
#   KEEP = 1: RUN TO FILE writes the trajectory ENSEMBLE, kept (QUICK's
#             default: CI compares it), then `many` reads it.
#   KEEP = 0: RUN (a chain-sim run without its output) runs with
#             `--analyze MANY-OPTIONS...`: `many`'s analyses in the
#             simulator's process, fed each frame as it is made, and no
#             trajectory at all (its encoding, file and decoding were a
#             third of the stage's CPU: docs/benchmarks.md). The tables are
#             those `many` writes of the trajectory but for their stage
#             record's input, which names the run's config instead of `-`.
# Either way an ENSEMBLE that exists and is newer than chain-sim (kept by
# an earlier build) is read instead of run again, and left where it is.
# The run lines are bash commands, run under -eu -o pipefail.
#
# Why not kept: the full study's 29 ensembles of 32 members over 1 s are
# 1.2·10⁸ rows, ≈ 2 GB, each; kept, they need ≈ 56 GB of disk. The
# figures.mk rule that calls this makes all of an ensemble's tables
# together (a grouped target).
#
# A failing run or analysis fails the stage with its status, and `many`
# leaves no table of it (each is written to a temporary name and renamed
# only when every analysis has finished), so make reruns the stage whole.
# An interrupted KEEP = 1 run leaves what chain-sim leaves (nothing, or a
# checkpoint that resumable.sh resumes); a KEEP = 0 one leaves nothing and
# starts again.
set -euo pipefail
(( $# >= 5 )) || { echo "fanout.sh: error: expected KEEP ENSEMBLE, two run lines and chain-analyze many's options, got $# arguments" >&2; exit 2; }
keep=$1
ensemble=$2
to_file=$3
run=$4
shift 4
case "$keep" in
    0|1) ;;
    *) echo "fanout.sh: error: KEEP must be 0 or 1, got '$keep'" >&2; exit 2 ;;
esac
bin=${BIN:-target/release}
if [ -f "$ensemble" ] && [ "$ensemble" -nt "$bin/chain-sim" ]; then
    echo "fanout.sh: $ensemble is newer than chain-sim: reused" >&2
    exec "$bin/chain-analyze" many "$ensemble" "$@"
elif [ "$keep" = 1 ]; then
    mkdir -p "$(dirname "$ensemble")"
    bash -eu -o pipefail -c "$to_file"
    exec "$bin/chain-analyze" many "$ensemble" "$@"
else
    # The options as they are, after the run's own: "$@" of the inner bash.
    exec bash -eu -o pipefail -c "$run --analyze \"\$@\"" fanout.sh "$@"
fi
