#!/usr/bin/env bash
# The Python package chain_toolkit (python/) as CI checks it:
#   * `make python`: the extension built (maturin, release, into target/)
#     and installed into the virtual environment VENV (target/venv-py);
#   * pytest (python/tests): ct.run, ct.analyze, ct.fit against the release
#     binaries, number for number, and the Python layer's own behaviour;
#   * the notebook docs/examples/python-ensemble.ipynb executed (nbclient) in
#     a scratch folder, its last output (the fitted sigma) and its figure
#     checked (tests/python/notebook.py).
#
#   tests/python/package.sh
#
# The binaries it compares with are `make build`'s (built here when stale).
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV=${VENV:-target/venv-py}
started=$(date +%s)
make --no-print-directory python VENV="$VENV"
built=$(date +%s)
make --no-print-directory build >/dev/null
if ! "$VENV/bin/python" -c 'import pytest, nbclient, nbformat, ipykernel, matplotlib' 2>/dev/null; then
    "$VENV/bin/pip" install --quiet pytest nbclient nbformat ipykernel matplotlib
fi
"$VENV/bin/python" -m pytest -q -p no:cacheprovider python/tests
"$VENV/bin/python" tests/python/notebook.py docs/examples/python-ensemble.ipynb
echo "package.sh: extension built and installed in $(( built - started )) s, all checks in $(( $(date +%s) - started )) s"
