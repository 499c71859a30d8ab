#!/usr/bin/env bash
# studies/time-step/run.sh [OUTDIR]: the time-step study (docs/time-step.md).
#
# The study's numbers at dt = t_c/n for n = 250, 500, 1000, 2000, 4000 (t_c
# the shortest two-body collision time, as the automatic step):
#   * steel-n38-dw-19 (soft walls) and homogeneous-n38-stainless-steel, MEMBERS
#     members (default 32) over T_END_US (default 1 s, the figures' runs), a
#     sample every 10 µs: σ and τ* of Eq. (4) (chain-fit erfc of vmax, errors
#     from the members), κ∞ (fluctuation's sigma_k_rms_late), ⟨K⟩/E (energy's
#     mean_kinetic_fraction), the contact counts deep in quasi-equilibrium
#     (contacts), each with its standard error over the members, and the
#     largest energy error of any member;
#   * the same at the finest step with another ensemble seed (CONTROL_SEED,
#     default 1): two independent ensembles of one system at one step, so
#     the table shows how far apart the numbers fall by chance alone;
#   * toy-n39-3-rubber (Fig. 10), MEMBERS members over its 100 ms: the
#     frequency of the spectrum's largest component for grain 19, with its
#     standard error over the members (one run's spectrum is one chaotic
#     realisation: its bands differ between kernels).
# Each ensemble flows through a pipe into `chain-analyze many`; nothing but
# the tables is written. A finished point is skipped,
# so an interrupted study resumes (a point is done when its `done` exists). Then studies/time-step/table.py prints
# the comparison (markdown) to OUTDIR/table.md.
#
# Cost: the N = 38 ensemble at t_c/2000 integrates 32 × 38 grains over
# 3.4·10⁷ steps; the whole study is about 7.75 such runs per system (the
# five steps and the control), about 20 minutes on a 2-core AVX2 host.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-out/time-step}
bin=${BIN:-target/release}
members=${MEMBERS:-32}
t_end=${T_END_US:-1000000}
control_seed=${CONTROL_SEED:-1}
divisors=${DIVISORS:-250 500 1000 2000 4000}
finest=$(printf '%s\n' $divisors | sort -n | tail -1)
python=${PYTHON:-target/venv-py/bin/python}
mkdir -p "$out"

# The step t_c/n, made a whole fraction of the 10 µs sample interval as
# the automatic step is (chain-sim check prints t_c).
step_of() { # PRESET N SAMPLE_EVERY_US
    local tc
    tc=$("$bin/chain-sim" check "preset:$1" | sed -nE 's/.*"shortest_collision_time_us": ([0-9.e+-]+).*/\1/p' | head -1)
    awk -v tc="$tc" -v n="$2" -v s="$3" 'BEGIN { k = s * n / tc; m = int(k); if (m < k) m++; printf "%.17g\n", s / m }'
}

ensemble() { # PRESET N SEED TAG
    local preset=$1 n=$2 seed=$3 dir="$out/$4"
    [ -f "$dir/done" ] && { echo "time-step: $4 done, kept" >&2; return; }
    mkdir -p "$dir"
    local dt
    dt=$(step_of "$preset" "$n" 10)
    echo "time-step: $4: dt = $dt µs (t_c/$n), $members members, $t_end µs" >&2
    "$bin/chain-sim" run "preset:$preset" --members "$members" --seed "$seed" --dt-us "$dt" \
        --t-end-us "$t_end" --sample-every-us 10 -o - |
        "$bin/chain-analyze" many - --vmax "$dir/vmax.parquet" --fluctuation "$dir/fluctuation.parquet" \
            --contacts "$dir/contacts.parquet" --energy "$dir/energy.parquet"
    # A fit that fails is part of the result (table.py says so), not the end of the study.
    rm -f "$dir/erfc.json" "$dir/erfc.err"
    "$bin/chain-fit" erfc "$dir/vmax.parquet" -o "$dir/erfc.json" 2>"$dir/erfc.err" || cat "$dir/erfc.err" >&2
    touch "$dir/done"
}

spectrum() { # N SEED TAG: Fig. 10's toy as an ensemble (one run's spectrum is one chaotic realisation)
    local dir="$out/toy-n39-3-rubber/$3"
    [ -f "$dir/done" ] && return
    mkdir -p "$dir"
    local dt
    dt=$(step_of toy-n39-3-rubber "$1" 5)
    "$bin/chain-sim" run preset:toy-n39-3-rubber --members "$members" --seed "$2" --dt-us "$dt" -o - |
        "$bin/chain-analyze" spectrum - --grain 19 --to-us 100000 -o "$dir/spectrum.parquet"
    touch "$dir/done"
}

for preset in steel-n38-dw-19 homogeneous-n38-stainless-steel; do
    for n in $divisors; do
        ensemble "$preset" "$n" 0 "$preset/n$n"
    done
    ensemble "$preset" "$finest" "$control_seed" "$preset/n$finest-seed$control_seed"
done
for n in $divisors; do spectrum "$n" 0 "n$n"; done
spectrum "$finest" "$control_seed" "n$finest-seed$control_seed"

if [ ! -x "$python" ]; then
    python3 -m venv target/venv-py
    target/venv-py/bin/pip install --quiet pyarrow
    python=target/venv-py/bin/python
fi
"$python" studies/time-step/table.py "$out" "$finest" "$control_seed" $divisors | tee "$out/table.md"
