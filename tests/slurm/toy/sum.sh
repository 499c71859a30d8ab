#!/usr/bin/env bash
# The toy analysis: sum.sh OUT PART... writes the sum of the parts to OUT.
set -euo pipefail
out=$1; shift
cat "$@" | awk '{ s += $1 } END { print s }' >"$out.tmp"
mv "$out.tmp" "$out"
