#!/usr/bin/env python3
"""Open a chain-sim trajectory with polars, read its `chain.run` record and
recompute numbers the report shows.

    python tests/python/inspect_trajectory.py out/fig1/trajectory-dw19.parquet [out/fig1/ke-dw19.parquet]

Checks (exit 1 on a mismatch):
  * the initial energy E0 = sum m_i v_i^2 / 2 over the t = 0 sample, with the
    masses from chain.run.grains[] (runs of `count` identical grains, `stride` apart), equals chain.run.initial_energy (the
    energy every figure is normalised by);
  * max |v| at t = 0 is the kick, chain.run.kicks[0].v_mm_per_us;
  * rho*D = density of grain 1 x D of contact 1: the page's "rho D of
    stainless steel" row (0.0551 in Table I) and D_g (0.0071);
  * with a ke-density table as well: its ke_norm at t = 0 sums to 1.
"""
import json
import sys

import polars as pl


def main() -> int:
    traj = sys.argv[1]
    meta = pl.read_parquet_metadata(traj)  # file-level key-value metadata, str -> str
    run = json.loads(meta["chain.run"])
    df = pl.read_parquet(traj)
    if "member" in df.columns:
        # An ensemble: member 0 is the system as described (the others
        # are perturbed), which is what chain.run.initial_energy is of.
        df = df.filter(pl.col("member") == 0)
    print(f"{traj}: {df.height} rows, columns {df.columns}")
    print(f"  run {run['name']!r}, N = {run['grain_count']}, dt = {run['time_step']['dt_us']:.6g} us, "
          f"t_end = {run['t_end_us']:g} us")

    # A record stands for `count` grains from `grain` on, `stride` apart
    # (both 1 when absent).
    masses = pl.DataFrame({"grain": [g["grain"] + i * g.get("stride", 1)
                                     for g in run["grains"] for i in range(g.get("count", 1))],
                           "mass_mg": [g["mass_mg"] for g in run["grains"] for _ in range(g.get("count", 1))]},
                          schema={"grain": pl.UInt32, "mass_mg": pl.Float64})
    t0 = df.filter(pl.col("t_us") == 0.0).join(masses, on="grain")
    e0 = t0.select((0.5 * pl.col("mass_mg") * pl.col("v_mm_per_us") ** 2).sum()).item()
    e_rec = run["initial_energy"]["total_mg_mm2_per_us2"]
    vmax0 = t0.select(pl.col("v_mm_per_us").abs().max()).item()
    kick = abs(run["kicks"][0]["v_mm_per_us"])
    rho = run["grains"][0]["material"]["density_mg_per_mm3"]
    d = run["contacts"][1]["d_mm_us2_per_mg"]
    print(f"  E0 from the t = 0 sample: {e0:.10g} mg mm^2/us^2 (chain.run.initial_energy: {e_rec:.10g})")
    print(f"  max |v| at t = 0: {vmax0:.6g} mm/us (kick {kick:.6g})")
    print(f"  D_g = {d:.4g} mm us^2/mg, rho D = {rho * d:.4g} (mm/us)^-2")

    ok = abs(e0 - e_rec) <= 1e-12 * e_rec and abs(vmax0 - kick) <= 1e-15 and abs(rho * d - 0.0551) < 0.0006
    if len(sys.argv) > 2:
        ke = pl.read_parquet(sys.argv[2])
        if "member" in ke.columns:
            ke = ke.filter(pl.col("member") == 0)
        s = ke.filter(pl.col("t_us") == 0.0).select(pl.col("ke_norm").sum()).item()
        stages = json.loads(pl.read_parquet_metadata(sys.argv[2])["chain.stages"])
        print(f"  {sys.argv[2]}: sum of ke_norm at t = 0 = {s:.12f} (stages: "
              + " -> ".join(st["tool"]["name"] + " " + st["stage"] for st in stages) + ")")
        ok = ok and abs(s - 1.0) < 1e-12
    print("inspect: OK" if ok else "inspect: MISMATCH")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
