#!/usr/bin/env bash
# pipelines/lib/sim.sh PRESET T_US SAMPLE_US [chain-sim run options...]
#
# Runs `chain-sim run preset:PRESET`, with the run length T_US and the sample
# interval SAMPLE_US given on the *steel clock* and stretched by the preset's
# clock factor (rho D / rho D_steel)^(2/5) (pipelines/lib/clock.sh): the same
# number of steps and samples for every material. '-' keeps the preset's value.
# Everything after SAMPLE_US goes to chain-sim (e.g. -o FILE or -o -).
# KERNEL=exact (the Makefile exports it) runs the bit-reproducible kernel.
set -euo pipefail
preset=${1:?usage: sim.sh PRESET T_US SAMPLE_US [options]}
t=${2:?T_US}
s=${3:?SAMPLE_US}
shift 3
bin=${BIN:-target/release}
args=()
if [ "$t" != - ] || [ "$s" != - ]; then
    f=$("$(dirname "$0")/clock.sh" "$preset")
    [ "$t" = - ] || args+=(--t-end-us "$(awk -v t="$t" -v f="$f" 'BEGIN { printf "%.10g", t * f }')")
    [ "$s" = - ] || args+=(--sample-every-us "$(awk -v t="$s" -v f="$f" 'BEGIN { printf "%.10g", t * f }')")
fi
[ "${KERNEL:-fastest}" = exact ] && args+=(--exact)
exec "$bin/chain-sim" run "preset:$preset" "${args[@]}" "$@"
