#!/usr/bin/env bash
# Checks that the portable kernel (`--kernel portable`: the lanes engine's
# plain-Rust loops, no intrinsics, no target feature) compiles to vector
# instructions for the build's baseline ISA: disassembles its function in
# the release binary and fails unless it holds packed square roots,
# multiplies and adds (x86-64: SSE2 `sqrtpd`, `mulpd`, `addpd`; aarch64:
# NEON `fsqrt`, `fmul`, `fadd` on `.2d` vectors).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p chain-sim
bin=target/release/chain-sim
symbol='chain_sim::integrator::ensemble::exact::block_portable'
asm=$(objdump -d --no-show-raw-insn -C "$bin" --disassemble="$symbol")
count() { grep -cE "$1" <<<"$asm" || true; }
case "$(uname -m)" in
  x86_64) wanted=('sqrtpd' 'mulpd' 'addpd' 'subpd') ;;
  aarch64) wanted=('fsqrt\s+v[0-9]+\.2d' 'fmul\s+v[0-9]+\.2d' 'fadd\s+v[0-9]+\.2d' 'fsub\s+v[0-9]+\.2d') ;;
  *) echo "portable-asm: no check for $(uname -m)"; exit 0 ;;
esac
lines=$(wc -l <<<"$asm")
if (( lines < 10 )); then
  echo "portable-asm: $symbol not found in $bin" >&2
  exit 1
fi
failed=0
for w in "${wanted[@]}"; do
  n=$(count "\s$w")
  printf '%-24s %4d\n' "$w" "$n"
  if (( n == 0 )); then failed=1; fi
done
if (( failed )); then
  echo "portable-asm: $symbol ($lines lines) lacks packed instructions: not vectorised" >&2
  exit 1
fi
echo "portable-asm: $symbol is vectorised ($lines lines of $(uname -m) assembly)"
