#!/usr/bin/env python3
"""Writes the run presets of the paper's systems (pipelines/presets/*.json).

The JSON files are the source of truth (chain-sim embeds them at build time);
this script only documents how they were made and can remake them:
    python3 pipelines/presets/generate.py

Run lengths: the N = 38 steel chain reaches quasi-equilibrium some 20-50 ms
after the kick; soft walls delay it. Every steel-grain run is 1 s (1e6 us)
sampled every 10 us, so its last 10 % (the paper's "deep in QEQ") is
0.9-1 s. A homogeneous chain of another material is an exact time-rescaling
of the steel one by (rho*D / rho*D_steel)^(2/5) at the same kick, so its run
length and sample interval are the steel ones times that factor: every
homogeneous run has the same number of samples and steps, and its figures
are the steel figures on a stretched clock.
"""
import csv
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
V0 = 9.899e-5
T_END = 1.0e6
SAMPLE = 10.0
D_W = [0.0041, 0.0071, 0.05, 0.5, 5, 10, 19, 30, 50, 75]
N_SWEEP = [10, 20, 38, 80, 160, 320]


def materials():
    path = os.path.join(HERE, "..", "..", "data", "materials.csv")
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    for r in rows:
        y, s, rho = float(r["youngs_gpa"]), float(r["poisson"]), float(r["density_mg_per_mm3"])
        r["rho_d"] = rho * 0.75 * 2 * (1 - s * s) / y
    return rows


def write(name, config):
    with open(os.path.join(HERE, name + ".json"), "w") as f:
        json.dump(config, f, indent=2)
        f.write("\n")


def steel(n, left, right, name, description):
    return {
        "name": name,
        "description": description,
        "grains": [{"count": n, "radius_mm": 6.0, "material": "stainless-steel"}],
        "walls": {"left": left, "right": right},
        "kicks": [{"grain": 1, "v_mm_per_us": V0}],
        "dt_us": "auto",
        "t_end_us": T_END,
        "sample_every_us": SAMPLE,
    }


def main():
    for d in D_W:
        write(f"steel-n38-dw-{d:g}", steel(
            38, {"d_w": d}, {"d_w": d},
            f"steel N=38, D_w = {d:g}",
            "Sec. III: N = 38 stainless-steel grains (R = 6 mm, D_g = 0.0071) between two walls "
            f"of prefactor D_w = {d:g} mm us^2 mg^-1, left end kicked with v0 = 9.899e-5 mm/us "
            "(Figs. 1, 3-8)."))
    mats = materials()
    steel_rho_d = next(m["rho_d"] for m in mats if m["slug"] == "stainless-steel")
    for m in mats:
        factor = (m["rho_d"] / steel_rho_d) ** 0.4
        cfg = {
            "name": f"homogeneous {m['name']} N=38",
            "description": "Sec. III: homogeneous chain, N = 38 grains (R = 6 mm) and both walls of "
            f"{m['name']} (rho*D = {m['rho_d']:.4g}), left end kicked with v0. Run length and "
            f"sampling are the steel ones times (rhoD/rhoD_steel)^(2/5) = {factor:.6g} (Figs. 2-8).",
            "grains": [{"count": 38, "radius_mm": 6.0, "material": m["slug"]}],
            "walls": {"left": {"material": m["slug"]}, "right": {"material": m["slug"]}},
            "kicks": [{"grain": 1, "v_mm_per_us": V0}],
            "dt_us": "auto",
            "t_end_us": float(f"{T_END * factor:.10g}"),
            "sample_every_us": float(f"{SAMPLE * factor:.10g}"),
        }
        write(f"homogeneous-n38-{m['slug']}", cfg)
    for n in N_SWEEP:
        write(f"sweep-dw19-n{n:03d}", steel(
            n, {"d_w": 19.0}, {"d_w": 19.0},
            f"steel N={n}, rubber walls D_w = 19",
            f"Fig. 5(b): N = {n} steel grains between rubber walls (D_w = 19), left end kicked."))
        write(f"sweep-steel-n{n:03d}", steel(
            n, {"material": "stainless-steel"}, {"material": "stainless-steel"},
            f"homogeneous steel N={n}",
            f"Fig. 5(d): N = {n} steel grains between steel walls, left end kicked."))
    for n_soft in (3, 4):
        n = 36 + n_soft
        write(f"toy-n{n}-{n_soft}-rubber", {
            "name": f"toy model N={n}, {n_soft} soft grains",
            "description": f"Sec. IV: 18 steel grains (R = 6 mm), {n_soft} hard-rubber grains of half "
            "the radius, 18 steel grains; rubber walls; both ends kicked towards the centre with "
            "v0 (Figs. 9, 10). Sampled every 5 us for the DCT of Fig. 10 (first 100 000 us).",
            "grains": [
                {"count": 18, "radius_mm": 6.0, "material": "stainless-steel"},
                {"count": n_soft, "radius_mm": 3.0, "material": "rubber-hard"},
                {"count": 18, "radius_mm": 6.0, "material": "stainless-steel"},
            ],
            "walls": {"left": {"material": "rubber-hard"}, "right": {"material": "rubber-hard"}},
            "kicks": [{"grain": 1, "v_mm_per_us": V0}, {"grain": n, "v_mm_per_us": -V0}],
            "dt_us": "auto",
            "t_end_us": 100000.0,
            "sample_every_us": 5.0,
        })


if __name__ == "__main__":
    main()
