#!/usr/bin/env bash
# Runs every command of docs/examples/README.md as it is written (each
# ```sh block, line by line, from the repository root) with the release
# binaries on PATH, then checks what the examples claim: the continued run
# holds the one-go run's samples, different seeds draw different chains, and
# a pulse from light into heavy grains is partly reflected, one from heavy
# into light crosses as a train.
set -euo pipefail
cd "$(dirname "$0")/../.."
export PATH="$PWD/target/release:$PATH"
python=${PYTHON:-target/venv-py/bin/python}
mkdir -p out/examples
commands=$(awk '/^```sh$/ {on = 1; next} /^```$/ {on = 0} on' docs/examples/README.md)
count=0
while IFS= read -r line; do
  [ -n "$line" ] || continue
  echo "+ $line"
  bash -c "$line" </dev/null
  count=$((count + 1))
done <<<"$commands"
echo "docs/examples/README.md: $count commands ran"

"$python" - <<'PY'
import glob
import json
import pyarrow.parquet as pq

def samples(path):
    t = pq.read_table(path).select(["t_us", "grain", "x_mm", "v_mm_per_us"])
    return t.sort_by([("t_us", "ascending"), ("grain", "ascending")])

continued = samples("out/examples/tapered-4ms.parquet")
at_once = samples("out/examples/tapered-4ms-at-once.parquet")
assert continued.equals(at_once), "the continued run differs from the one-go run"
print(f"continued = one go: {continued.num_rows} rows, bit for bit")

tables = sorted(glob.glob("out/sweeps/disorder-seeds/vmax/disordered_seed*.parquet"))
assert len(tables) == 32, f"{len(tables)} disorder tables, expected 32"

def radii(path):
    run = json.loads(pq.read_schema(path).metadata[b"chain.run"])
    return tuple(g["radius_mm"] for g in run["grains"])

chains = {radii(path) for path in tables}
assert len(chains) == 32, f"32 seeds drew {len(chains)} different chains"
again = radii("out/examples/seed7.parquet")
assert again == radii("out/sweeps/disorder-seeds/vmax/disordered_seed7.parquet"), "seed 7 drew another chain"
spread = max(max(c) for c in chains) / 6.0 - 1.0, min(min(c) for c in chains) / 6.0 - 1.0
assert all(abs(r / 6.0 - 1.0) <= 0.05 for c in chains for r in c), "a radius outside 6 mm ± 5 %"
print(f"32 seeds: 32 different chains, radii within {spread[1]:+.3%} … {spread[0]:+.3%} of 6 mm; seed 7 again: the same chain")

def result(path):
    return json.loads(pq.read_schema(path).metadata[b"chain.analyze.result"])

lh = result("out/examples/light-heavy-tr.parquet")
hl = result("out/examples/heavy-light-tr.parquet")
assert 0.1 < lh["reflected_fraction"] < 0.9 and lh["reflected_pulses"] >= 1, lh
assert hl["transmitted_fraction"] > 0.9 and hl["transmitted_pulses"] >= 2, hl
print(f"light → heavy: R = {lh['reflected_fraction']:.3f}, T = {lh['transmitted_fraction']:.3f}; "
      f"heavy → light: T = {hl['transmitted_fraction']:.3f}, {hl['transmitted_pulses']} solitary waves")
PY
