#!/usr/bin/env bash
# pipelines/lib/clock.sh PRESET: the preset's clock factor (rho D / rho D_steel)^(2/5).
# The N=38 steel, homogeneous and sweep presets sample every 10 us on the
# steel clock, so sample_every_us/10 is exactly that factor (1 for steel).
# The toy presets sample every 5 us for the DCT and are refused.
set -euo pipefail
preset=${1:?usage: clock.sh PRESET}
json="$(dirname "$0")/../presets/$preset.json"
[ -f "$json" ] || { echo "clock.sh: $json: no such preset" >&2; exit 1; }
case $preset in toy-*) echo "clock.sh: $preset: the toy presets have no clock factor" >&2; exit 1;; esac
s=$(sed -n 's/.*"sample_every_us": *\([0-9.eE+-]*\).*/\1/p' "$json")
[ -n "$s" ] || { echo "clock.sh: $json: field sample_every_us: missing" >&2; exit 1; }
awk -v s="$s" 'BEGIN { printf "%.10g\n", s / 10 }'
