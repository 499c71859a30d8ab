#!/usr/bin/env bash
# pipelines/lib/through-file.sh 'PRODUCER' CONSUMER [ARGS...]
#
# PRODUCER (a bash command that writes a table to stdout, `… -o -`) into an
# unlinked temporary file in TMPDIR, then CONSUMER ARGS... (reading `-`)
# with that file on its stdin: what `PRODUCER | CONSUMER -` computes, with
# one copy of the table on disk instead of two. Through a pipe, chain-sim
# spools its stdout and chain-analyze its stdin (a Parquet footer comes
# last); with a regular file on both ends neither spools (chain-io writes
# an empty regular stdout in place and reads a regular stdin where it is).
# Measured on one fig3 stage (docs/benchmarks.md): a third less wall time,
# four fifths less system time.
#
# The file is unlinked as soon as both descriptors are open, so it is gone
# however the stage ends (a kill included): nothing is left that looks
# complete and nothing to clean up. A failing PRODUCER fails the stage with
# its status before CONSUMER starts.
set -euo pipefail
(( $# >= 2 )) || { echo "through-file.sh: error: expected a producer command and a consumer, got $# arguments" >&2; exit 2; }
producer=$1
shift
tmp=$(mktemp "${TMPDIR:-/tmp}/chain-stage.XXXXXX")
exec 3>"$tmp" 4<"$tmp"
rm -f -- "$tmp"
bash -eu -o pipefail -c "$producer" >&3
exec 3>&-
exec "$@" <&4
