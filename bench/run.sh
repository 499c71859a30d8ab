#!/usr/bin/env bash
# `make bench`: ns per grain-step of `chain-sim run` as a whole process
# (integration, sampling, Parquet output), of its kernel alone, and of the
# C velocity-Verlet yardstick (bench/baseline.c, -O3 -march=native), all in
# one run so that the ratios compare like with like on a noisy machine.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/bench
mkdir -p "$out"
cargo build --release -q -p chain-sim
gcc -O3 -march=native -o "$out/baseline" bench/baseline.c -lm

v0=9.899e-5
steel='{"count": COUNT, "radius_mm": 6.0, "material": "stainless-steel"}'
walls='"walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}}'
# N = 38, left end kicked; 200 ms sampled every 10 µs.
cat > "$out/n38.json" <<JSON
{"grains": [${steel/COUNT/38}], $walls, "kicks": [{"grain": 1, "v_mm_per_us": $v0}],
 "t_end_us": 200000.0, "sample_every_us": 10.0}
JSON
# N = 1000, every grain kicked, alternating ±v0 so every contact works; 5 ms.
kicks=$(for i in $(seq 1 1000); do
  if (( i % 2 )); then s=$v0; else s=-$v0; fi
  printf '{"grain": %d, "v_mm_per_us": %s}' "$i" "$s"
  if (( i < 1000 )); then printf ','; fi
done)
cat > "$out/n1000.json" <<JSON
{"grains": [${steel/COUNT/1000}], $walls, "kicks": [$kicks],
 "t_end_us": 5000.0, "sample_every_us": 10.0}
JSON

ns_of() { sed -E 's/.* ([0-9.]+) ns per grain-step.*/\1/'; }
member_ns_of() { sed -E 's/.* ([0-9.]+) ns per member-grain-step.*/\1/'; }
dt_of() { sed -E 's/.* steps of dt = ([0-9.e+-]+) µs.*/\1/'; }
steps_of() { sed -E 's/.* grains, ([0-9]+) steps.*/\1/'; }

printf '%-28s %12s %12s %12s %8s\n' system "chain-sim" "--exact" "C baseline" "C/sim"
for sys in n38:38:0 n1000:1000:1; do
  IFS=: read -r name n all <<<"$sys"
  line=$(./target/release/chain-sim run "$out/$name.json" -o "$out/$name.parquet" 2>&1 | tail -1)
  exact=$(./target/release/chain-sim run "$out/$name.json" --exact -o "$out/$name.parquet" 2>&1 | tail -1 | ns_of)
  sim=$(echo "$line" | ns_of)
  dt=$(echo "$line" | dt_of)
  steps=$(echo "$line" | steps_of)
  c=$("$out/baseline" "$n" "$all" "$dt" "$steps" | sed -E 's/^([0-9.]+) ns.*/\1/')
  printf '%-28s %12s %12s %12s %8.2f\n' "N=$n $([ "$all" = 1 ] && echo 'all kicked ±v0' || echo 'one end kicked')" "$sim ns" "$exact ns" "$c ns" "$(echo "$c / $sim" | bc -l)"
done
echo
# Ensembles: K members in SIMD lanes, the whole process (integration,
# sampling, Parquet output), against the C loop running the same K members
# one after another. N = 38 for the first 50 ms (one end kicked), N = 1000
# for its 5 ms (every grain kicked). The process uses every CPU it may
# (the groups of 8 members on parallel threads, the writer beside them);
# `1 thread` is the same run with --threads 1 (the writer still beside it).
# Machines that share their cores are noisy (seconds of stolen time), so
# each system runs BENCH_ROUNDS rounds of (chain-sim, C) side by side and
# the ratio quoted is the median of the rounds' ratios.
K=${BENCH_MEMBERS:-32}
R=${BENCH_ROUNDS:-3}
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
echo "ensembles of K = $K members (ns per member-grain-step; $(nproc) CPUs, $R rounds):"
printf '%-24s %10s %10s %10s %10s %8s %8s\n' system "chain-sim" "1 thread" "--exact" "C, K runs" "C/sim" "C/1 thr"
for sys in n38:38:0:50000 n1000:1000:1:5000; do
  IFS=: read -r name n all t_end <<<"$sys"
  run() { ./target/release/chain-sim run "$out/$name.json" --members "$K" --t-end-us "$t_end" -o "$out/$name-ens.parquet" "$@" 2>&1 | tail -1; }
  exact="$(run --exact | member_ns_of) ns"
  ratios=() ratios1=()
  for r in $(seq 1 "$R"); do
    line=$(run)
    sim=$(echo "$line" | member_ns_of)
    one=$(run --threads 1 | member_ns_of)
    dt=$(echo "$line" | dt_of)
    steps=$(echo "$line" | sed -E 's/.* members, ([0-9]+) steps.*/\1/')
    c=$("$out/baseline" "$n" "$all" "$dt" "$steps" "$K" | sed -E 's/^([0-9.]+) ns.*/\1/')
    ratio=$(echo "$c / $sim" | bc -l) ratio1=$(echo "$c / $one" | bc -l)
    ratios+=("$ratio") ratios1+=("$ratio1")
    printf '%-24s %10s %10s %10s %10s %8.2f %8.2f\n' "N=$n × $K, round $r" "$sim ns" "$one ns" "$exact" "$c ns" "$ratio" "$ratio1"
    exact=""
  done
  printf '%-24s %10s %10s %10s %10s %8.2f %8.2f\n' "N=$n × $K, median" "" "" "" "" \
    "$(printf '%s\n' "${ratios[@]}" | median)" "$(printf '%s\n' "${ratios1[@]}" | median)"
done
echo
echo "kernel alone (no output):"
cargo bench -q -p chain-sim --bench kernel 2>/dev/null | sed 's/^/  /'
rm -f "$out"/*.parquet
