#!/usr/bin/env bash
# pipelines/lib/resumable.sh OUT COMMAND...: finish OUT from its checkpoint
# when an earlier run of this target was interrupted (OUT.checkpoint/ exists:
# `chain-sim resume OUT`), else run COMMAND. With CHECKPOINT set (e.g. 5m, or
# a number of samples), COMMAND gets --checkpoint-every CHECKPOINT, so a long
# run killed at any moment (Ctrl-C, a node lost, a time limit) continues
# where its last checkpoint left it, and the finished OUT is byte-identical
# to an uninterrupted run's.
set -euo pipefail
out=${1:?usage: resumable.sh OUT COMMAND...}
shift
bin=${BIN:-target/release}
if [ -d "$out.checkpoint" ]; then
    exec "$bin/chain-sim" resume "$out" -q
fi
if [ -n "${CHECKPOINT:-}" ]; then
    exec "$@" --checkpoint-every "$CHECKPOINT"
fi
exec "$@"
