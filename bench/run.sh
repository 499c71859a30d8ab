#!/usr/bin/env bash
# `make bench`: ns per grain-step of `chain-sim run` as a whole process
# (integration, sampling, Parquet output), of its kernel alone, and of the
# C velocity-Verlet yardstick (bench/baseline.c, -O3 -march=native), all in
# one run so that the ratios compare like with like on a noisy machine:
# the Hertz engines, ensembles, then the general engine (power laws and
# damping) against the same loop with `pow` and damping.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/bench
mkdir -p "$out"
cargo build --release -q -p chain-sim
gcc -O3 -march=native -o "$out/baseline" bench/baseline.c -lm

# The machine first: the ratios hold for this CPU only. Every kernel this
# CPU runs is measured (`chain-sim kernels` lists them, slowest first; the
# last is what `--kernel fastest` takes).
./target/release/chain-sim kernels | sed -n '1,2p'
kernels=$(./target/release/chain-sim kernels | sed -nE 's/^  ([a-z0-9]+) +runs here.*/\1/p' | tr '\n' ' ')
fastest=${kernels% }
fastest=${fastest##* }
echo "kernels here: $kernels(fastest: $fastest)"
# The portable kernel's hot loop is vector code (packed instructions).
bash bench/portable-asm.sh | tail -1
echo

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

# One column per kernel (ns per grain-step, whole process), then the C
# loop with the fastest kernel's dt and steps, then C/each kernel.
header="$(printf '%-28s' system)"
for k in $kernels; do header+="$(printf ' %12s' "$k")"; done
header+="$(printf ' %12s' "C baseline")"
for k in $kernels; do header+="$(printf ' %9s' "C/$k")"; done
echo "$header"
for sys in n38:38:0 n1000:1000:1; do
  IFS=: read -r name n all <<<"$sys"
  line=$(./target/release/chain-sim run "$out/$name.json" --kernel "$fastest" -o "$out/$name.parquet" 2>&1 | tail -1)
  dt=$(echo "$line" | dt_of)
  steps=$(echo "$line" | steps_of)
  declare -A ns=()
  for k in $kernels; do
    if [ "$k" = "$fastest" ]; then
      ns[$k]=$(echo "$line" | ns_of)
    else
      ns[$k]=$(./target/release/chain-sim run "$out/$name.json" --kernel "$k" -o "$out/$name.parquet" 2>&1 | tail -1 | ns_of)
    fi
  done
  c=$("$out/baseline" "$n" "$all" "$dt" "$steps" | sed -E 's/^([0-9.]+) ns.*/\1/')
  row="$(printf '%-28s' "N=$n $([ "$all" = 1 ] && echo 'all kicked ±v0' || echo 'one end kicked')")"
  for k in $kernels; do row+="$(printf ' %12s' "${ns[$k]} ns")"; done
  row+="$(printf ' %12s' "$c ns")"
  for k in $kernels; do row+="$(printf ' %9.2f' "$(echo "$c / ${ns[$k]}" | bc -l)")"; done
  echo "$row"
done
echo
# A long single chain splits its grains over the threads (N ≥ 10⁴:
# crates/chain-sim/src/integrator/velocity_verlet/split.rs; 4·10⁴ on
# avx512): N = 10⁴ for 5 ms, 4·10⁴ for 1.25 ms and N = 10⁵ for
# 0.5 ms, every grain kicked ±v0, sampled every
# 10 µs, the whole process on 1 thread and on every CPU (`--threads`),
# every kernel, against the C loop (one thread) with the fastest kernel's
# dt and steps; BENCH_ROUNDS rounds, the medians, `T:1` the median of the
# rounds' speed-ups.
R=${BENCH_ROUNDS:-3}
T=$(nproc)
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
# The row of medians under the label $1 of what a section's rounds put in
# `col`: ns per kernel and thread count, the C loop's, the ratios to it
# and the speed-ups.
median_row() {
  med() { printf '%s\n' ${col[$1]} | median; }
  local row k t
  row="$(printf '%-22s' "$1")"
  for k in $kernels; do
    for t in 1 "$T"; do row+="$(printf ' %9s' "$(med "$k/$t")")"; done
  done
  row+="$(printf ' %9s' "$(med c)")"
  for k in $kernels; do
    for t in 1 "$T"; do row+="$(printf ' %7.2f' "$(med "C/$k/$t")")"; done
    row+="$(printf ' %5.2f' "$(med "up/$k")")"
  done
  echo "$row"
}
echo "a long single chain (ns per grain-step, whole process; 1 and $T threads; $R rounds, medians):"
head="$(printf '%-22s' system)"
for k in $kernels; do head+="$(printf ' %9s %9s' "$k/1" "$k/$T")"; done
head+="$(printf ' %9s' "C")"
for k in $kernels; do head+="$(printf ' %7s %7s %5s' "C/$k/1" "C/$k/$T" "$T:1")"; done
echo "$head"
for sys in 10000:5000 40000:1250 100000:500; do
  IFS=: read -r n t_end <<<"$sys"
  long_kicks=$(awk -v n="$n" -v v="$v0" 'BEGIN { for (i = 1; i <= n; i++) printf "%s{\"grain\": %d, \"v_mm_per_us\": %s%s}", (i > 1 ? "," : ""), i, (i % 2 ? "" : "-"), v }')
  cat > "$out/long.json" <<JSON
{"grains": [${steel/COUNT/$n}], $walls, "kicks": [$long_kicks],
 "t_end_us": $t_end, "sample_every_us": 10.0}
JSON
  declare -A col=()
  for r in $(seq 1 "$R"); do
    declare -A ns=()
    line=""
    for k in $kernels; do
      for t in 1 "$T"; do
        got=$(./target/release/chain-sim run "$out/long.json" --kernel "$k" --threads "$t" -o "$out/long.parquet" 2>&1 | tail -1)
        ns[$k/$t]=$(echo "$got" | ns_of)
        col[$k/$t]+="${ns[$k/$t]} "
        if [ "$k" = "$fastest" ]; then line=$got; fi
      done
    done
    c=$("$out/baseline" "$n" 1 "$(echo "$line" | dt_of)" "$(echo "$line" | steps_of)" | sed -E 's/^([0-9.]+) ns.*/\1/')
    col[c]+="$c "
    for k in $kernels; do
      for t in 1 "$T"; do col[C/$k/$t]+="$(echo "$c / ${ns[$k/$t]}" | bc -l) "; done
      col[up/$k]+="$(echo "${ns[$k/1]} / ${ns[$k/$T]}" | bc -l) "
    done
  done
  median_row "N=$n all kicked ±v0"
  unset col
done
rm -f "$out/long.json"
echo
# Ensembles: K members in SIMD lanes, the whole process (integration,
# sampling, Parquet output), against the C loop running the same K members
# one after another. N = 38 for the first 50 ms (one end kicked), N = 1000
# for its 5 ms (every grain kicked). Every kernel this CPU runs, on 1 thread
# and on every CPU (`--threads 1` and `--threads $(nproc)`: the members'
# vectors shared out over the threads, the writer beside them).
# Machines that share their cores are noisy (seconds of stolen time), so
# each system runs BENCH_ROUNDS rounds of (chain-sim, C) side by side;
# the figures quoted are the medians of the rounds' ns and ratios, and
# `T:1` the median of the rounds' speed-ups of T threads over 1.
Ks=${BENCH_MEMBERS:-8 32}
echo "ensembles (ns per member-grain-step, whole process; 1 and $T threads; $R rounds; load: $(cut -d' ' -f1-3 /proc/loadavg)):"
head="$(printf '%-22s' system)"
for k in $kernels; do head+="$(printf ' %9s %9s' "$k/1" "$k/$T")"; done
head+="$(printf ' %9s' "C, K runs")"
for k in $kernels; do head+="$(printf ' %7s %7s %5s' "C/$k/1" "C/$k/$T" "$T:1")"; done
for K in $Ks; do
echo "$head"
for sys in n38:38:0:50000 n1000:1000:1:5000; do
  IFS=: read -r name n all t_end <<<"$sys"
  run() { ./target/release/chain-sim run "$out/$name.json" --members "$K" --t-end-us "$t_end" -o "$out/$name-ens.parquet" "$@" 2>&1 | tail -1; }
  declare -A col=()
  for r in $(seq 1 "$R"); do
    row="$(printf '%-22s' "N=$n × $K, round $r")"
    line="" ratios=""
    declare -A ns=()
    for k in $kernels; do
      for t in 1 "$T"; do
        line=$(run --kernel "$k" --threads "$t")
        ns[$k/$t]=$(echo "$line" | member_ns_of)
        row+="$(printf ' %9s' "${ns[$k/$t]}")"
      done
    done
    dt=$(echo "$line" | dt_of)
    steps=$(echo "$line" | sed -E 's/.* members, ([0-9]+) steps.*/\1/')
    c=$("$out/baseline" "$n" "$all" "$dt" "$steps" "$K" | sed -E 's/^([0-9.]+) ns.*/\1/')
    row+="$(printf ' %9s' "$c")"
    col[c]+="$c "
    for k in $kernels; do
      for t in 1 "$T"; do
        col[$k/$t]+="${ns[$k/$t]} "
        ratio=$(echo "$c / ${ns[$k/$t]}" | bc -l)
        col[C/$k/$t]+="$ratio "
        row+="$(printf ' %7.2f' "$ratio")"
      done
      up=$(echo "${ns[$k/1]} / ${ns[$k/$T]}" | bc -l)
      col[up/$k]+="$up "
      row+="$(printf ' %5.2f' "$up")"
    done
    echo "$row  load $(cut -d' ' -f1 /proc/loadavg)"
  done
  median_row "N=$n × $K, median"
  unset col
done
done
echo "load at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
echo
# BENCH_HERTZ_ONLY=1 skips the general engine (the Hertz kernels alone).
if [ "${BENCH_HERTZ_ONLY:-0}" != 1 ]; then
# The general engine (any power law F = k δ^p, damping, gravity, static
# loads; one member here) against the C loop doing the same physics
# (bench/baseline.c -p/-k/-g: `pow` on every contact, and for damping the
# engine's predicted-velocity scheme): N = 100 steel grains, every grain
# kicked ±v0, F = 10⁴ δ^p on every contact (walls included), 30 ms.
# p = 5/2 conservative and with viscous damping γ = 0.1 mg/µs (clamped:
# about two thirds of the energy is dissipated by the end), where the engine
# takes δ·(δ·√δ) and C `pow`; p = 3/2 (the Hertz law), which only the
# kernel bench puts on the general engine (`chain-sim run` gives it to
# the Hertz engines); and p = 2.4, which has no closed form: with
# `--kernel exact` both take `pow`, the same work exactly, and with the
# fastest kernel (avx2 where the CPU has it) the engine takes its series
# four contacts at a time, within 6·10⁻¹⁵ of `pow` at these overlaps. `chain-sim` is the whole process (integration, sampling,
# Parquet output), `kernel` the engine alone (benches/kernel.rs general),
# each against the C loop run beside it with the same dt and steps;
# BENCH_ROUNDS rounds, the medians.
kernel() { cargo bench -q -p chain-sim --bench kernel -- general "$@" 2>/dev/null | tail -1; }
steel_p='{"count": 100, "radius_mm": 6.0, "material": "stainless-steel", "exponent": P, "stiffness": 1e4}'
walls_p='"walls": {"left": {"material": "stainless-steel"}, "right": {"material": "stainless-steel"}}'
kicks=$(for i in $(seq 1 100); do
  if (( i % 2 )); then s=$v0; else s=-$v0; fi
  printf '{"grain": %d, "v_mm_per_us": %s}' "$i" "$s"
  if (( i < 100 )); then printf ','; fi
done)
c_ns() { "$out/baseline" "$@" | sed -E 's/^([0-9.]+) ns.*/\1/'; }
echo "general engine, N = 100, every grain kicked ±v0, F = 10⁴ δ^p (ns per grain-step; $R rounds, medians):"
printf '%-24s %10s %10s %10s %10s %8s %8s\n' system "chain-sim" "C" "kernel" "C" "C/sim" "C/kern"
for sys in 2.5:0 2.5:0.1 1.5:0 2.4:0 2.4:0.1 2.4:0:exact 2.4:0.1:exact; do
  IFS=: read -r p gamma kernel_name <<<"$sys"
  kernel_name=${kernel_name:-fastest}
  damping=""
  gflag=()
  if [ "$gamma" != 0 ]; then
    damping="\"damping\": {\"model\": \"viscous\", \"gamma\": $gamma},"
    gflag=(-g "$gamma")
  fi
  cat > "$out/general.json" <<JSON
{"grains": [${steel_p/P/$p}], $walls_p, $damping "kicks": [$kicks],
 "t_end_us": 30000.0, "sample_every_us": 10.0}
JSON
  sims=() cs=() kerns=() cks=() ratios=() ratios_k=()
  for r in $(seq 1 "$R"); do
    steps=492000 # 30 ms at p = 3/2's dt, which no chain-sim run gives here
    if [ "$p" != 1.5 ]; then
      line=$(./target/release/chain-sim run "$out/general.json" --kernel "$kernel_name" -o "$out/general.parquet" 2>&1 | tail -1)
      sim=$(echo "$line" | ns_of) dt=$(echo "$line" | dt_of) steps=$(echo "$line" | steps_of)
      c=$(c_ns -p "$p" -k 1e4 "${gflag[@]}" 100 1 "$dt" "$steps")
      sims+=("$sim") cs+=("$c") ratios+=("$(echo "$c / $sim" | bc -l)")
    fi
    line=$(kernel "$p" "$gamma" "$steps" "$kernel_name")
    kern=$(echo "$line" | ns_of) dt=$(echo "$line" | dt_of) steps=$(echo "$line" | sed -E 's/.* ([0-9]+) steps of.*/\1/')
    ck=$(c_ns -p "$p" -k 1e4 "${gflag[@]}" 100 1 "$dt" "$steps")
    kerns+=("$kern") cks+=("$ck") ratios_k+=("$(echo "$ck / $kern" | bc -l)")
  done
  med() { if (( $# )); then printf '%s\n' "$@" | median; else echo "—"; fi; }
  label="p = $p"
  if [ "$gamma" != 0 ]; then label+=", γ = $gamma"; fi
  if [ "$kernel_name" != fastest ]; then label+=", $kernel_name"; fi
  ratio=$(med "${ratios[@]}") ratio_k=$(med "${ratios_k[@]}")
  printf '%-24s %10s %10s %10s %10s %8s %8.2f\n' "$label" "$(med "${sims[@]}")" "$(med "${cs[@]}")" \
    "$(med "${kerns[@]}")" "$(med "${cks[@]}")" "$([ "$ratio" = — ] && echo — || printf '%.2f' "$ratio")" "$ratio_k"
done
echo
fi
echo "kernel alone (no output):"
cargo bench -q -p chain-sim --bench kernel 2>/dev/null | sed 's/^/  /'
echo "a long single chain alone, 1 thread and $T, 3 rounds alternating (ns per grain-step):"
for n in 10000 40000 100000; do
  cargo bench -q -p chain-sim --bench kernel -- split "$n" "$T" 2>/dev/null | sed 's/^/  /'
done
rm -f "$out"/*.parquet
