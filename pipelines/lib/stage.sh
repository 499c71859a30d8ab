#!/usr/bin/env bash
# pipelines/lib/stage.sh 'CMD ARGS... | CMD ARGS...'
#
# Runs one command line, a pipe included, as one process tree under bash
# -eu -o pipefail (the recipes' own shell options): a failing command of
# the pipe fails the stage with its status. It exists so that a launcher
# wraps the whole line, not only its first command:
#
#   $(LAUNCH) pipelines/lib/stage.sh "chain-sim run ... -o - | chain-analyze ... - -o OUT"
#
# runs chain-sim *and* chain-analyze in one Slurm step when LAUNCH is an
# srun line (`srun ... chain-sim ... | chain-analyze ...` would run
# chain-analyze where make runs). With LAUNCH empty it is the same pipe,
# run locally. The line is given as one argument; it must be valid bash.
set -euo pipefail
(( $# == 1 )) || { echo "stage.sh: error: expected one command line, got $# arguments" >&2; exit 2; }
exec bash -eu -o pipefail -c "$1"
