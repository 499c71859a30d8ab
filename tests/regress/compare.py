#!/usr/bin/env python3
"""Compare the numbers of two pipeline output folders (e.g. out-quick/ of two
builds, or of a local and a Slurm run).

    compare.py A B [--rel-tol R] [--abs-tol T]

Compared, for every file present in both folders under the same relative
path:

* chain-fit results (`*.json` with "schema": "chain-fit/1"): every
  parameter's value and standard error, the covariance, the derived
  quantities, the statistics, the fitted range and the solver's outcome;
* analysis tables (`*.parquet` with `chain.analyze.result` metadata): every
  number of that result object, and the row count;
* trajectories and other tables (`*.parquet` with `chain.run`): the row
  count and chain.run's summary (steps, samples, energies, impulses);
* the report's `values.json` (every measured value and its check).

Two numbers agree when |a - b| <= abs_tol + rel_tol * max(|a|, |b|)
(defaults 1e-9 relative, 1e-300 absolute; `--rel-tol 0` demands identity).
Booleans and strings must be equal. The script prints every difference, the
largest relative distance seen, the files present in only one folder, and
exits 1 if anything differs. Reading Parquet metadata needs polars.
"""
import argparse
import json
import math
import os
import sys


def numbers(doc, path=""):
    """Yield (path, leaf) for every number, bool and short string leaf."""
    if isinstance(doc, dict):
        for k in sorted(doc):
            yield from numbers(doc[k], f"{path}/{k}")
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from numbers(v, f"{path}/{i}")
    else:
        yield path, doc


FIT_KEYS = ["parameters", "covariance", "derived", "statistics", "range", "solver/converged",
            "solver/status", "model", "fit_space", "x_column", "y_column"]
RUN_SUMMARY = ["summary", "grain_count", "time_step", "steps_per_sample", "sample_every_us",
               "t_end_us", "initial_energy", "kernel"]


def pick(doc, keys):
    out = {}
    for k in keys:
        cur = doc
        for part in k.split("/"):
            if isinstance(cur, dict) and part in cur:
                cur = cur[part]
            else:
                cur = None
                break
        if cur is not None:
            out[k] = cur
    return out


def describe(path):
    """The comparable content of one output file, or None if it has none."""
    if path.endswith(".json"):
        try:
            with open(path) as f:
                doc = json.load(f)
        except (OSError, ValueError):
            return None
        if not isinstance(doc, dict):
            return None
        if doc.get("schema") == "chain-fit/1":
            return {"fit": pick(doc, FIT_KEYS)}
        if os.path.basename(path) == "values.json" and "values" in doc:
            return {"page": doc["values"]}
        return None
    if path.endswith(".parquet"):
        import polars as pl
        meta = pl.read_parquet_metadata(path)
        out = {}
        if "chain.analyze.result" in meta:
            out["result"] = json.loads(meta["chain.analyze.result"])
        if "chain.run" in meta:
            out["run"] = pick(json.loads(meta["chain.run"]), RUN_SUMMARY)
        if not out:
            return None
        out["rows"] = pl.scan_parquet(path).select(pl.len()).collect().item()
        return out
    return None


def walk(root):
    found = {}
    for d, _, files in os.walk(root):
        for name in files:
            if name.startswith("."):
                continue
            full = os.path.join(d, name)
            found[os.path.relpath(full, root)] = full
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rel-tol", type=float, default=1e-9)
    ap.add_argument("--abs-tol", type=float, default=1e-300)
    args = ap.parse_args()
    fa, fb = walk(args.a), walk(args.b)
    differences = 0
    compared_files = 0
    compared_numbers = 0
    worst = (0.0, "")
    for rel in sorted(set(fa) & set(fb)):
        da, db = describe(fa[rel]), describe(fb[rel])
        if da is None and db is None:
            continue
        compared_files += 1
        la, lb = dict(numbers(da)), dict(numbers(db))
        for key in sorted(set(la) | set(lb)):
            va, vb = la.get(key, "<absent>"), lb.get(key, "<absent>")
            if isinstance(va, (int, float)) and isinstance(vb, (int, float)) \
                    and not isinstance(va, bool) and not isinstance(vb, bool):
                compared_numbers += 1
                if va == vb or (math.isnan(va) and math.isnan(vb)):
                    continue
                scale = max(abs(va), abs(vb))
                dist = abs(va - vb)
                relative = dist / scale if scale > 0 else math.inf
                if relative > worst[0]:
                    worst = (relative, f"{rel}:{key}")
                if dist <= args.abs_tol + args.rel_tol * scale:
                    continue
                print(f"differs: {rel}: {key}: {va!r} vs {vb!r} (relative {relative:.3e})")
                differences += 1
            elif va != vb:
                print(f"differs: {rel}: {key}: {va!r} vs {vb!r}")
                differences += 1
    only_a = sorted(k for k in set(fa) - set(fb) if describe(fa[k]) is not None)
    only_b = sorted(k for k in set(fb) - set(fa) if describe(fb[k]) is not None)
    for k in only_a:
        print(f"only in {args.a}: {k}")
    for k in only_b:
        print(f"only in {args.b}: {k}")
    print(f"compare: {compared_files} files, {compared_numbers} numbers, {differences} differ "
          f"beyond {args.rel_tol:g} relative; largest relative distance {worst[0]:.3e}"
          f"{' at ' + worst[1] if worst[1] else ''}")
    sys.exit(1 if differences else 0)


if __name__ == "__main__":
    main()
