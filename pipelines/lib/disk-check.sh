#!/usr/bin/env bash
# disk-check.sh N SAMPLES MEMBERS: refuses, in one line and before any
# work, a figure build whose ensemble stages would run out of temporary
# disk.
#
# Each ensemble stage that keeps no trajectory (KEEP_ENSEMBLES=0) holds it
# once, in an unlinked temporary file (pipelines/lib/through-file.sh), and
# `make -j2` runs two such stages at once: two copies of N × SAMPLES ×
# MEMBERS rows, each ≈ 17 bytes (a steel N = 38 trajectory of 32 members
# and 100 001 samples is 2.04 GB; chain-sim's DISK_BYTES_PER_ENSEMBLE_ROW).
# The copies go to TMPDIR (else /tmp). The N sweeps write energy series,
# a row per member and sample, a few MB.
set -euo pipefail
if [ $# -ne 3 ]; then
  echo "usage: $0 N SAMPLES MEMBERS" >&2
  exit 2
fi
n=$1 samples=$2 members=$3
dir=${TMPDIR:-/tmp}
need_kb=$(awk -v n="$n" -v s="$samples" -v m="$members" \
  'BEGIN { printf "%.0f", 2 * n * s * m * 17 / 1024 }')
free_kb=$(df -Pk "$dir" | awk 'NR == 2 { print $4 }')
if [ "$free_kb" -lt "$need_kb" ]; then
  awk -v need="$need_kb" -v free="$free_kb" -v dir="$dir" -v n="$n" -v m="$members" \
    'BEGIN { printf "make all: two N = %d ensembles (%d members) at once need up to %.1f GB free in %s (TMPDIR), %.1f GB are: free some, set TMPDIR elsewhere, lower MEMBERS or DISK_CHECK=0\n", n, m, need * 1024 / 1e9, dir, free * 1024 / 1e9 }' >&2
  exit 1
fi
