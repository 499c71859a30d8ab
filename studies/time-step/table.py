"""The time-step study's table (studies/time-step/run.sh writes its inputs).

    table.py OUTDIR FINEST CONTROL_SEED N1 N2 ...

For every system and step t_c/n: each number with its standard error over
the members, and its distance from the finest step's in combined standard
errors, z = |a − b| / sqrt(se_a² + se_b²). A step qualifies when every z is
at most 0.5 and its largest energy error is within the tolerance (1e-5).
The control row (the finest step, another ensemble seed) shows the same
distances between two ensembles that differ by chance alone. Prints
markdown.
"""

import json
import math
import sys
from pathlib import Path

import pyarrow.parquet as pq

TOLERANCE = 1e-5
Z_MAX = 0.5
SYSTEMS = ["steel-n38-dw-19", "homogeneous-n38-stainless-steel", "toy-n39-3-rubber"]


def result(path):
    """chain.analyze.result of an analysis table."""
    meta = pq.read_schema(path).metadata
    return json.loads(meta[b"chain.analyze.result"])


def spread(res, key):
    """(mean, sem) over the members of a result field."""
    s = res["across_members"][key]
    return s["mean"], s["sem"]


def numbers(point):
    """Every compared number of one ensemble: name -> (value, se), and the
    largest energy error of its members (None where not recorded)."""
    out = {}
    spectrum = point / "spectrum.parquet"
    if spectrum.exists():
        out["peak frequency (Hz)"] = spread(result(spectrum), "peak_frequency_hz")
        return out, None
    erfc = point / "erfc.json"
    if erfc.exists():
        params = json.loads(erfc.read_text())["parameters"]
        for name, label in (("sigma_us", "σ (µs)"), ("tau_star_us", "τ* (µs)")):
            out[label] = (params[name]["value"], params[name]["stderr"])
    else:
        out["σ (µs)"] = out["τ* (µs)"] = None
    fl = result(point / "fluctuation.parquet")
    out["κ∞ = RMS σ_K"] = spread(fl, "sigma_k_rms_late")
    en = result(point / "energy.parquet")
    out["⟨K⟩/E"] = spread(en, "mean_kinetic_fraction")
    co = result(point / "contacts.parquet")
    out["grain–grain contacts"] = spread(co, "grain_grain_mean")
    out["grain–wall contacts"] = spread(co, "grain_wall_mean")
    errors = [m["max_abs_rel_energy_error"] for m in en["per_member"]]
    return out, max(errors)


def z(a, b):
    if a is None or b is None:
        return None
    se = math.hypot(a[1], b[1])
    return abs(a[0] - b[0]) / se if se > 0 else (0.0 if a[0] == b[0] else math.inf)


def fmt(x):
    if x is None:
        return "fit failed"
    v, se = x
    return f"{v:.6g} ± {se:.2g}"


def system_table(root, system, finest, control_seed, divisors):
    base = root / system
    ref, _ = numbers(base / f"n{finest}")
    rows = [(f"t_c/{n}", base / f"n{n}") for n in divisors]
    rows.append((f"t_c/{finest}, seed {control_seed}", base / f"n{finest}-seed{control_seed}"))
    names = list(ref)
    print(f"### {system}\n")
    print("| step | " + " | ".join(names) + " | max \\|ΔE/E\\| | largest z | qualifies |")
    print("|---|" + "---|" * (len(names) + 3))
    verdicts = {}
    for label, point in rows:
        if not (point / "done").exists():
            print(f"| {label} | " + " | ".join("—" for _ in names) + " | — | — | not run |")
            continue
        nums, err = numbers(point)
        zs = [z(nums[k], ref[k]) for k in names]
        finite = [x for x in zs if x is not None]
        worst = max(finite) if finite else None
        fails = any(x is None for x in zs) or (worst is not None and worst > Z_MAX)
        finest_row = point == base / f"n{finest}"
        energy_ok = err is None or err <= TOLERANCE
        ok = "(reference)" if finest_row else ("yes" if not fails and energy_ok else "no")
        verdicts[label] = ok
        cells = [fmt(nums[k]) + ("" if finest_row or zs[i] is None else f" (z {zs[i]:.2f})")
                 for i, k in enumerate(names)]
        worst_cell = "—" if finest_row or worst is None else f"{worst:.2f}"
        err_cell = "—" if err is None else f"{err:.2g}"
        print(f"| {label} | " + " | ".join(cells) + f" | {err_cell} | {worst_cell} | {ok} |")
    print()
    return verdicts


def main():
    root = Path(sys.argv[1])
    finest, control_seed = int(sys.argv[2]), int(sys.argv[3])
    divisors = [int(x) for x in sys.argv[4:]]
    print(f"Criterion: every number within z ≤ {Z_MAX} combined standard errors of t_c/{finest}'s, "
          f"and max |ΔE/E| ≤ {TOLERANCE:g}.\n")
    for system in SYSTEMS:
        system_table(root, system, finest, control_seed, divisors)


if __name__ == "__main__":
    main()
