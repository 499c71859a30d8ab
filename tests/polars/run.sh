#!/usr/bin/env bash
# The README's polars example, as CI runs it: a virtual environment with
# polars from PyPI, then tests/polars/inspect_trajectory.py on a trajectory
# and its ke-density table (default: the QUICK=1 build's Fig. 1 files).
#
#   tests/polars/run.sh [TRAJECTORY.parquet [KE.parquet]]
#
# VENV (default target/venv-polars) is created once and reused.
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV=${VENV:-target/venv-polars}
TRAJ=${1:-out-quick/fig1/trajectory-dw19.parquet}
KE=${2:-out-quick/fig1/ke-dw19.parquet}
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import polars' 2>/dev/null; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet polars
fi
exec "$VENV/bin/python" tests/polars/inspect_trajectory.py "$TRAJ" "$KE"
