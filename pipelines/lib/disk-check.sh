#!/usr/bin/env bash
# disk-check.sh N SAMPLES MEMBERS: refuses, in one line and before any
# work, a figure build whose N sweeps would run out of temporary disk.
#
# Each sweep stage holds its trajectory once, in an unlinked temporary
# file (pipelines/lib/through-file.sh). `make -j2` runs the largest N of
# both series (D_w = 19 and homogeneous steel) at once: two copies of N ×
# SAMPLES × MEMBERS rows, each ≈ 15.2 bytes (measured when a pipe held two
# copies a stage: one N = 320 stage of 32 members took 29 GiB at its end;
# chain-sim's cost estimate takes 17, its DISK_BYTES_PER_ENSEMBLE_ROW
# measured at N = 38, and is the larger on purpose). The copies go to
# TMPDIR (else /tmp).
set -euo pipefail
if [ $# -ne 3 ]; then
  echo "usage: $0 N SAMPLES MEMBERS" >&2
  exit 2
fi
n=$1 samples=$2 members=$3
dir=${TMPDIR:-/tmp}
need_kb=$(awk -v n="$n" -v s="$samples" -v m="$members" \
  'BEGIN { printf "%.0f", 2 * n * s * m * 15.2 / 1024 }')
free_kb=$(df -Pk "$dir" | awk 'NR == 2 { print $4 }')
if [ "$free_kb" -lt "$need_kb" ]; then
  awk -v need="$need_kb" -v free="$free_kb" -v dir="$dir" -v n="$n" -v m="$members" \
    'BEGIN { printf "make all: the N = %d sweeps (%d members) need up to %.0f GB free in %s (TMPDIR), %.0f GB are: free some, set TMPDIR elsewhere, lower MEMBERS or DISK_CHECK=0\n", n, m, need * 1024 / 1e9, dir, free * 1024 / 1e9 }' >&2
  exit 1
fi
