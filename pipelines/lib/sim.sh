#!/usr/bin/env bash
# pipelines/lib/sim.sh PRESET T_US SAMPLE_US [chain-sim run options...]
#
# Runs `chain-sim run preset:PRESET`, with the run length T_US and the sample
# interval SAMPLE_US given on the *steel clock*: `chain-sim run --steel-clock`
# multiplies them by the preset's clock factor (rho D / rho D_steel)^(2/5)
# inside, without rounding, so every material gets exactly the steel run's
# number of samples and steps. '-' '-' keeps the preset's own values (the
# toy presets, of mixed grains, have no clock factor). Everything after
# SAMPLE_US goes to chain-sim (e.g. --members 32, -o FILE or -o -).
# KERNEL (the Makefile exports it): exact runs the bit-reproducible kernel,
# portable, avx2 or avx512 that kernel, fastest (the default) chain-sim's;
# THREADS=T (exported too) gives the run T kernel threads (0: every CPU).
set -euo pipefail
preset=${1:?usage: sim.sh PRESET T_US SAMPLE_US [options]}
t=${2:?T_US}
s=${3:?SAMPLE_US}
shift 3
bin=${BIN:-target/release}
args=()
if [ "$t" != - ] && [ "$s" != - ]; then
    args+=(--steel-clock --t-end-us "$t" --sample-every-us "$s")
elif [ "$t" != - ] || [ "$s" != - ]; then
    echo "sim.sh: error: give both T_US and SAMPLE_US on the steel clock, or '-' '-' for the preset's own" >&2
    exit 2
fi
case "${KERNEL:-fastest}" in
    fastest) ;;
    exact) args+=(--exact) ;;
    portable|avx2|avx512) args+=(--kernel "$KERNEL") ;;
    *) echo "sim.sh: error: KERNEL=$KERNEL: expected fastest, exact, portable, avx2 or avx512" >&2; exit 2 ;;
esac
case "${THREADS:-0}" in
    0) ;;
    *[!0-9]*) echo "sim.sh: error: THREADS=$THREADS: expected a whole number of threads (0: every CPU)" >&2; exit 2 ;;
    *) args+=(--threads "$THREADS") ;;
esac
exec "$bin/chain-sim" run "preset:$preset" "${args[@]}" "$@"
