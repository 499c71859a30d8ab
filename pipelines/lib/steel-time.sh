#!/usr/bin/env bash
# pipelines/lib/steel-time.sh PRESET T_US: T_US on the steel clock in the
# preset's own µs, T_US × (ρD/ρD_steel)^{2/5} (`chain-sim clock`), printed
# to 17 significant digits (exact: the round trip of an f64).
#   --tau-us $(pipelines/lib/steel-time.sh homogeneous-n38-teflon 100)
set -euo pipefail
preset=${1:?usage: steel-time.sh PRESET T_US}
t=${2:?usage: steel-time.sh PRESET T_US}
bin=${BIN:-target/release}
factor=$("$bin/chain-sim" clock "preset:$preset")
awk -v f="$factor" -v t="$t" 'BEGIN { printf "%.17g\n", t * f }'
