#!/usr/bin/env bash
# `make bench-fit`: chain-fit erfc against scipy.optimize.curve_fit on the
# same synthetic series of 2·10^4 and 10^5 points (bench/fit_scipy.py says
# what is timed and checked). numpy, scipy and pyarrow come from PyPI into
# a venv of their own, VENV (default target/venv-bench-fit), made once.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-target/venv-bench-fit}
out=target/bench/fit
mkdir -p "$out"
cargo build --release -q -p chain-fit --bins --example fit_timed
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import numpy, scipy, pyarrow' 2>/dev/null; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet numpy scipy pyarrow
fi
"$VENV/bin/python" bench/fit_scipy.py target/release/chain-fit target/release/examples/fit_timed \
    "$out" --reps "${BENCH_FIT_REPS:-3}"
rm -f "$out"/*.parquet "$out"/*.json
