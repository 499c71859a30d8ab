#!/usr/bin/env bash
# tests/slurm/record.sh DIR COMMAND...: writes where this stage runs (job,
# step, node, the command line) to a file of its own in DIR, then becomes
# COMMAND. For tests/slurm/pipeline.sh, as the last word of LAUNCH:
#   LAUNCH='$(SRUN) tests/slurm/record.sh DIR'
# so that every stage leaves a record of the Slurm step it ran in.
set -euo pipefail
dir=${1:?usage: record.sh DIR COMMAND...}
shift
printf '%s %s %s %s\n' "${SLURM_JOB_ID:--}" "${SLURM_STEP_ID:--}" "$(hostname -s)" "$*" \
    >"$dir/${SLURM_JOB_ID:-local}.${SLURM_STEP_ID:-none}.$$"
exec "$@"
