#!/usr/bin/env bash
# Python consumers of the toolkit's files, as CI runs them: a virtual
# environment with polars, pyarrow, pandas (and DuckDB when a wheel
# installs) from PyPI, then
#   * the guide's polars checks (inspect_trajectory.py) on a trajectory
#     and its ke-density table, and
#   * readers.py: every reader finds chain.run in every given file.
#
#   tests/python/run.sh [TRAJECTORY.parquet [KE.parquet [MORE.parquet ...]]]
#
# VENV (default target/venv-py) is created once and reused; other scripts
# (tests/regress/compare.py) run with its python.
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV=${VENV:-target/venv-py}
TRAJ=${1:-out-quick/fig1/trajectory-dw19.parquet}
KE=${2:-out-quick/fig1/ke-dw19.parquet}
shift $(( $# < 2 ? $# : 2 ))
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import polars, pyarrow, pandas' 2>/dev/null; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet polars pyarrow pandas
    "$VENV/bin/pip" install --quiet duckdb || echo "run.sh: duckdb did not install; readers.py skips it" >&2
fi
"$VENV/bin/python" tests/python/inspect_trajectory.py "$TRAJ" "$KE"
"$VENV/bin/python" tests/python/readers.py "$TRAJ" "$KE" "$@"
