#!/usr/bin/env bash
# pipelines/lib/clock.sh PRESET: the preset's clock factor (rho D / rho D_steel)^(2/5),
# as chain-sim computes it from Table I (`chain-sim clock`; chain.run.clock.factor).
# Ten significant digits: the figure pipelines' run lengths are rounded the way
# they always were (issue 10 replaces this rounding by exact clock scaling).
# The toy presets have no clock factor (mixed grains) and are refused.
set -euo pipefail
preset=${1:?usage: clock.sh PRESET}
bin=${BIN:-target/release}
exec "$bin/chain-sim" clock --digits 10 "preset:$preset"
