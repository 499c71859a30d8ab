#!/usr/bin/env bash
# pipelines/lib/fit.sh chain-fit ARGS...: chain-fit, where exit status 3 (the
# fit ran but did not converge; its result is written with
# solver.converged = false and a notice on stderr) does not stop the build.
# Any other failure (bad input, no output) does.
set -uo pipefail
bin=${BIN:-target/release}
"$bin/chain-fit" "$@"
rc=$?
if [ "$rc" -eq 3 ]; then
    echo "fit.sh: warning: chain-fit $*: not converged; result kept (solver.converged = false)" >&2
    exit 0
fi
exit "$rc"
