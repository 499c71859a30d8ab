#!/usr/bin/env bash
# One toy stage: stage.sh I SECONDS OUT. Sleeps SECONDS, then writes I*I to
# OUT through a temporary name (as chain-sim does), and beside it OUT's .meta
# with the Slurm step it ran in and its start and end times.
set -euo pipefail
i=$1 secs=$2 out=$3
meta=${out%.txt}.meta
start=$(date +%s.%N)
sleep "$secs"
echo $((i * i)) >"$out.tmp"
mv "$out.tmp" "$out"
printf 'job=%s step=%s cpus=%s start=%s end=%s\n' "${SLURM_JOB_ID:-}" "${SLURM_STEP_ID:-}" \
    "$(taskset -pc $$ 2>/dev/null | awk '{print $NF}')" "$start" "$(date +%s.%N)" >"$meta"
