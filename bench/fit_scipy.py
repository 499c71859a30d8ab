#!/usr/bin/env python3
"""`make bench-fit`: chain-fit erfc against scipy.optimize.curve_fit on the
same synthetic |v_max|(t) series (bench/fit-scipy.sh runs this in a venv
with numpy, scipy and pyarrow from PyPI).

    fit_scipy.py CHAIN_FIT FIT_TIMED OUT_DIR [--reps R]

The series are Eq. (4) with Gaussian noise, sampled every 10 us as
chain-analyze vmax samples a run: v_a = 2e-5, tau* = 16 ms, sigma = 8 ms,
v_b = 2.8e-5 mm/us, noise 5e-6 mm/us (R^2 ~ 0.5-0.8 like the study's
fits), at 2*10^4 points (the first 200 ms, as the pipelines fitted until
now) and 10^5 points (the whole 1 s run), each written to Parquet with the
columns of the vmax table contract (t_us, vmax_mm_per_us). Two more rows
put the step in the middle of the series (tau* = span/2, sigma = span/8),
where every point sits in the transition and costs its full erfc.

scipy: curve_fit(f, t, y, p0) with the default method ('lm', MINPACK's
lmdif, finite-difference Jacobian) and p0 from the data as a user would
take it: the plateaus from the medians of the first 1 % and the last half,
tau* where a moving average (n/200 points) first falls below the
midpoint, sigma = tau*/2. Timed inside Python around the call alone (the
data already in memory), with scipy's default tolerances (ftol = xtol =
1.49e-8), which stop short of the optimum by up to ~1e-5 relative on these
series; the optimum both are compared with is scipy's from the same p0
with ftol = xtol = gtol = 1e-15 (untimed), and the default fit's distance
from it is shown too.
chain-fit: the same call alone, the data already in memory
(crates/chain-fit/examples/fit_timed.rs times `chain_fit::fit` around
the erfc fit: starts, solver, statistics), and, for information, `chain-fit
erfc FILE -o OUT.json` as a whole process (start, reading Parquet, the
fit, writing the JSON). The sides alternate, R repetitions each (default
3); the table gives the medians and minima, the ratio of the medians
(chain-fit / scipy: below 1 is faster), and the largest relative
difference of the four parameters from the tight optimum. Exit status 1
if an optimum differs by more than 1e-6 relative or chain-fit's median
time for the call exceeds scipy's.
"""
import json
import os
import subprocess
import sys
import time

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from scipy.optimize import curve_fit
from scipy.special import erfc

PARAMS = ["v_a", "tau_star_us", "sigma_us", "v_b"]


def model(t, a, tau, s, b):
    return a * erfc((t - tau) / s) + b


def series(n, mid, seed):
    t = np.arange(n, dtype=np.float64) * 10.0
    span = t[-1]
    tau, s = (span / 2, span / 8) if mid else (16000.0, 8000.0)
    rng = np.random.default_rng(seed)
    y = model(t, 2e-5, tau, s, 2.8e-5) + rng.normal(0.0, 5e-6, n)
    return t, y


def user_p0(t, y):
    n = len(t)
    hi = np.median(y[: max(n // 100, 1)])
    lo = np.median(y[n // 2:])
    k = max(n // 200, 1)
    smooth = np.convolve(y, np.ones(k) / k, mode="valid")  # smooth[i]: points i..i+k-1
    below = np.nonzero(smooth < 0.5 * (hi + lo))[0]
    tau = t[below[0] + k // 2] if len(below) else t[n // 2]
    return [0.5 * (hi - lo), tau, max(tau / 2, t[1] - t[0]), lo]


def main():
    args = sys.argv[1:]
    reps = 3
    if "--reps" in args:
        i = args.index("--reps")
        reps = int(args[i + 1])
        del args[i:i + 2]
    chain_fit, fit_timed, out = args
    os.makedirs(out, exist_ok=True)
    cases = [(20000, False), (100000, False), (20000, True), (100000, True)]
    load_before = os.getloadavg()
    rows = []
    failed = False
    for n, mid in cases:
        t, y = series(n, mid, seed=n + int(mid))
        path = os.path.join(out, f"erfc-{n}{'-mid' if mid else ''}.parquet")
        pq.write_table(pa.table({"t_us": t, "vmax_mm_per_us": y}), path)
        result = path[:-len(".parquet")] + ".json"
        p0 = user_p0(t, y)
        sp_times, cf_times, proc_times = [], [], []
        for _ in range(reps):
            t0 = time.perf_counter()
            popt, _, info, _, _ = curve_fit(model, t, y, p0=p0, full_output=True)
            sp_times.append(time.perf_counter() - t0)
            ran = subprocess.run([fit_timed, path], capture_output=True, text=True)
            if ran.returncode != 0:
                print(f"fit_timed failed on {path}: {ran.stderr.strip()}", file=sys.stderr)
                sys.exit(1)
            timed = json.loads(ran.stdout)
            cf_times.append(timed["ms"] * 1e-3)
            t0 = time.perf_counter()
            ran = subprocess.run([chain_fit, "erfc", path, "-o", result],
                                 capture_output=True, text=True)
            proc_times.append(time.perf_counter() - t0)
            if ran.returncode != 0:
                print(f"chain-fit failed on {path}: {ran.stderr.strip()}", file=sys.stderr)
                sys.exit(1)
        ref = curve_fit(model, t, y, p0=p0, ftol=1e-15, xtol=1e-15, gtol=1e-15)[0]
        with open(result) as f:
            fit = json.load(f)
        ours = [fit["parameters"][k]["value"] for k in PARAMS]
        timed_ours = [timed["parameters"][k] for k in PARAMS]
        diff = max(max(abs(a - b) / abs(b) for a, b in zip(v, ref)) for v in (ours, timed_ours))
        sp_diff = max(abs(a - b) / abs(b) for a, b in zip(popt, ref))
        sp_med, cf_med, proc_med = np.median(sp_times), np.median(cf_times), np.median(proc_times)
        rows.append((n, "mid-span" if mid else "whole run", sp_med, min(sp_times), info["nfev"],
                     cf_med, min(cf_times), proc_med, " ".join(timed["starts"]),
                     cf_med / sp_med, proc_med / sp_med, diff, sp_diff, ref, ours))
        if diff > 1e-6 or cf_med > sp_med:
            failed = True
    load_after = os.getloadavg()
    print(f"chain-fit erfc against scipy {__import__('scipy').__version__} curve_fit (lm), "
          f"{reps} repetitions each, interleaved; times in ms (median / min)")
    print(f"load average before {load_before[0]:.2f}, after {load_after[0]:.2f} "
          f"({os.cpu_count()} CPUs)")
    head = (f"{'points':>7} {'step':<10} {'scipy':>15} {'nfev':>5} {'chain-fit':>15} "
            f"{'process':>8} {'starts (coarse+full)':<22} {'cf/scipy':>8} {'proc/sp':>7} "
            f"{'cf rel diff':>11} {'sp rel diff':>11}")
    print(head)
    for (n, kind, sm, smin, nfev, cm, cmin, pm, starts, ratio, pratio, diff, sp_diff,
         _, _) in rows:
        print(f"{n:>7} {kind:<10} {sm * 1e3:7.1f} /{smin * 1e3:6.1f} {nfev:>5} "
              f"{cm * 1e3:7.1f} /{cmin * 1e3:6.1f} {pm * 1e3:8.1f} {starts:<22} {ratio:8.2f} "
              f"{pratio:7.2f} {diff:11.2e} {sp_diff:11.2e}")
    print("optima (v_a, tau_star_us, sigma_us, v_b): scipy tight / chain-fit")
    for row in rows:
        ref, ours = row[13], row[14]
        print(f"  {row[0]:>7} {row[1]:<10} " + " ".join(f"{v:.9e}" for v in ref))
        print(f"  {'':>7} {'':<10} " + " ".join(f"{v:.9e}" for v in ours))
    print("chain-fit: the fit call alone (data in memory), as scipy's; process: `chain-fit erfc` "
          "as a whole (start, Parquet in, JSON out). rel diff: the largest relative difference "
          "of the four parameters from scipy's tightly converged optimum (ftol = xtol = gtol = "
          "1e-15); sp rel diff: scipy's default tolerances")
    if failed:
        print("bench-fit: FAILED: an optimum differs by more than 1e-6 relative or chain-fit is "
              "slower than scipy", file=sys.stderr)
        sys.exit(1)
    print("bench-fit: same optima (<= 1e-6 relative), chain-fit no slower than scipy")


if __name__ == "__main__":
    main()
