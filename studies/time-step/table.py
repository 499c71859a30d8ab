"""The time-step study's table (studies/time-step/run.sh writes its inputs).

    table.py OUTDIR FINEST CONTROL_SEED N1 N2 ...

Two tables per system, printed as markdown.

The distances. For every step t_c/n: each number with its standard error
over the members, and its distance from the finest step's in combined
standard errors, z = |a − b| / sqrt(se_a² + se_b²). The control row (the
finest step, another ensemble seed) shows the same distances between two
ensembles that differ by chance alone. "Within z ≤ 0.5" is the issue's
literal criterion; for two independent ensembles z is |N(0, 1)|, so it
fails a step that changes nothing in 62 % of the numbers (docs/time-step.md).

What the step changes. Velocity Verlet samples a shadow Hamiltonian that
differs from the true one by O(dt²), so every time average moves with the
step as q(n) = q₀ + c·(t_c/n)², and, the trajectories being chaotic, the
ensembles at different steps are independent realisations. c is fitted
by weighted least squares over every step and the control (weights 1/se²;
its standard error scaled by the Birge ratio √(χ²/dof) where that exceeds
1). A step qualifies when the upper bound of its shift, (|c| + 2 se_c)·(t_c/n)²
(about 97.5 % one-sided), is at most 0.5 of the number's own standard error
at that step (the shift is then lost in the noise of a 32-member ensemble,
with the issue's threshold), for every number, and its largest energy
error is within the tolerance (1e-5). The test can fail: a number whose
shift grows as dt² beyond the noise at the coarse steps pins c and fails
them (the homogeneous ⟨K⟩/E at t_c/250 does).
"""

import json
import math
import sys
from pathlib import Path

import pyarrow.parquet as pq

TOLERANCE = 1e-5
Z_MAX = 0.5
# The shift bound's multiple of se_c (two standard errors).
SHIFT_SIGMAS = 2.0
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


def dt2_fit(points):
    """Weighted least squares of q = q0 + c·x, x = (1000/n)² (the (t_c/n)²
    scaled to order one), over points [(x, (value, se))]. Returns (c, se_c,
    chi2, dof), or None when it cannot be fitted (a missing value, or too
    few points). Zero standard errors: equal values fit exactly (c = 0),
    unequal ones cannot be fitted."""
    if any(q is None for _, q in points) or len(points) < 3:
        return None
    if all(q[1] == 0 for _, q in points):
        same = all(q[0] == points[0][1][0] for _, q in points)
        return (0.0, 0.0, 0.0, len(points) - 2) if same else None
    if any(q[1] == 0 for _, q in points):
        return None
    w = [1 / q[1] ** 2 for _, q in points]
    xs = [x for x, _ in points]
    ys = [q[0] for _, q in points]
    s, sx = sum(w), sum(wi * x for wi, x in zip(w, xs))
    sxx = sum(wi * x * x for wi, x in zip(w, xs))
    sy = sum(wi * y for wi, y in zip(w, ys))
    sxy = sum(wi * x * y for wi, x, y in zip(w, xs, ys))
    det = s * sxx - sx * sx
    c = (s * sxy - sx * sy) / det
    a = (sxx * sy - sx * sxy) / det
    se_c = math.sqrt(s / det)
    chi2 = sum(wi * (y - a - c * x) ** 2 for wi, x, y in zip(w, xs, ys))
    dof = len(points) - 2
    se_c *= max(1.0, math.sqrt(chi2 / dof))
    return c, se_c, chi2, dof


def shift_table(root, system, finest, control_seed, divisors):
    """What the step changes: the dt² fit of every number and, per step, the
    upper bound of its shift in units of the number's standard error there.
    Returns the steps that qualify."""
    base = root / system
    # (n, folder, is the control)
    tagged = [(n, base / f"n{n}", False) for n in divisors]
    tagged.append((finest, base / f"n{finest}-seed{control_seed}", True))
    done = [(n, p, c) for n, p, c in tagged if (p / "done").exists()]
    if len(done) < 3:
        print(f"(fewer than 3 steps of {system} done: no fit)\n")
        return set()
    per_point = [(n, *numbers(p), c) for n, p, c in done]
    names = list(per_point[0][1])
    fits = {k: dt2_fit([((1000 / n) ** 2, nums[k]) for n, nums, _, _ in per_point]) for k in names}
    print(f"What the step changes, {system}: the fitted shift c·(1000/n)² and, per step, "
          f"(|c| + {SHIFT_SIGMAS:g} se_c)·(1000/n)² / se(n)\n")
    print("| number | c (shift at t_c/1000) | χ²/dof | " +
          " | ".join(f"t_c/{n}" for n in divisors) + " |")
    print("|---|---|---|" + "---|" * len(divisors))
    # Each step's own numbers and energy error (not the control's).
    own = {n: nums for n, nums, _, control in per_point if not control}
    bounds = {n: 0.0 for n in divisors}
    for k in names:
        fit = fits[k]
        if fit is None:
            print(f"| {k} | no fit | — | " + " | ".join("fails" for _ in divisors) + " |")
            for n in divisors:
                bounds[n] = math.inf
            continue
        c, se_c, chi2, dof = fit
        cells = []
        for n in divisors:
            if n not in own or own[n][k] is None:
                cells.append("—")
                bounds[n] = math.inf
                continue
            se = own[n][k][1]
            shift = (abs(c) + SHIFT_SIGMAS * se_c) * (1000 / n) ** 2
            r = shift / se if se > 0 else (0.0 if shift == 0 else math.inf)
            bounds[n] = max(bounds[n], r)
            cells.append(f"{r:.2f}")
        print(f"| {k} | {c:.3g} ± {se_c:.2g} | {chi2 / dof if dof else 0:.2f} | " + " | ".join(cells) + " |")
    errors = {n: e for n, _, e, control in per_point if not control}
    ok = set()
    verdict = []
    for n in divisors:
        energy_ok = n in errors and (errors[n] is None or errors[n] <= TOLERANCE)
        good = bounds[n] <= Z_MAX and energy_ok
        if good:
            ok.add(n)
        verdict.append("yes" if good else "no")
    print("| qualifies (≤ 0.5, energy ≤ 1e-5) | | | " + " | ".join(verdict) + " |\n")
    return ok


def main():
    root = Path(sys.argv[1])
    finest, control_seed = int(sys.argv[2]), int(sys.argv[3])
    divisors = [int(x) for x in sys.argv[4:]]
    print(f"Criterion: every number within z ≤ {Z_MAX} combined standard errors of t_c/{finest}'s, "
          f"and max |ΔE/E| ≤ {TOLERANCE:g}.\n")
    for system in SYSTEMS:
        system_table(root, system, finest, control_seed, divisors)
    qualified = None
    for system in SYSTEMS:
        ok = shift_table(root, system, finest, control_seed, divisors)
        qualified = ok if qualified is None else qualified & ok
    # The coarsest step from which every finer one qualifies too.
    coarsest = None
    for n in sorted(divisors, reverse=True):
        if n not in qualified:
            break
        coarsest = n
    if coarsest is None:
        print("No step qualifies in every system by what it changes.")
    else:
        print(f"By what the step changes, the coarsest step that qualifies in every system "
              f"(and every finer one with it) is t_c/{coarsest}.")


if __name__ == "__main__":
    main()
