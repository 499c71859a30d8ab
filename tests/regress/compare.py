#!/usr/bin/env python3
"""Compare the numbers of two pipeline output folders (e.g. out-quick/ of two
builds, or of a local and a Slurm run).

    compare.py A B [--rel-tol R] [--abs-tol T] [--all-files]
    compare.py A --save SUMMARY.json     (the numbers of A, to compare with later)

A and B are folders, or summaries written by --save (CI compares the QUICK
build with tests/regress/quick-exact.json, made on the exact kernel).

Compared, for every file present in both folders under the same relative
path:

* chain-fit results (`*.json` with "schema": "chain-fit/2", or
  "chain-fit/1" mapped onto /2's fields as chain-fit reads it): every
  parameter's value, standard error (`stderr`, `stderr_kind`,
  `stderr_classical`), the covariance, the derived quantities, the
  statistics, the fitted range and the solver's outcome;
* analysis tables (`*.parquet` with `chain.analyze.result` metadata): every
  number of that result object, and the row count;
* trajectories and other tables (`*.parquet` with `chain.run`): the row
  count and chain.run's summary (steps, samples, energies, impulses);
* the report's `values.json` (every measured value and its check).

Two numbers agree when |a - b| <= abs_tol + rel_tol * max(|a|, |b|)
(defaults 1e-9 relative, 1e-300 absolute; `--rel-tol 0` demands identity).
Booleans and strings must be equal. The script prints every difference, the
largest relative distance seen, the files present in only one side (an error
with --all-files), and exits 1 if anything differs. Reading Parquet metadata
needs polars.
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
            "model", "fit_space", "x_column", "y_column"]


def upgrade_v1(doc):
    """A chain-fit/1 document in chain-fit/2's fields, as chain-fit's reader
    maps it (crates/chain-fit/src/result.rs, upgrade_v1): `stderr` was the
    classical error and becomes `stderr_classical`; `stderr` is the old
    `stderr_members` where that is a number (kind members-jackknife), else
    the classical one (kind classical, or weights for a weighted fit); the
    solver's repeated `status`, `total_iterations`, `total_evaluations` go.
    A saved summary has no `uncertainty`: there a weighted fit is known by
    its statistics' chi_squared."""
    weighted = (doc.get("uncertainty") or {}).get("method") == "weights" \
        or "chi_squared" in (doc.get("statistics") or {})
    for group in ("parameters", "derived"):
        for v in (doc.get(group) or {}).values():
            if not isinstance(v, dict) or "stderr_kind" in v:
                continue
            classical = v.pop("stderr", None)
            members = v.pop("stderr_members", None)
            if isinstance(members, (int, float)) and not isinstance(members, bool):
                v["stderr"], v["stderr_kind"] = members, "members-jackknife"
            else:
                v["stderr"], v["stderr_kind"] = classical, "weights" if weighted else "classical"
            v["stderr_classical"] = classical
    solver = doc.get("solver")
    if isinstance(solver, dict):
        for k in ("status", "total_iterations", "total_evaluations"):
            solver.pop(k, None)
    doc.pop("solver/status", None)
    return doc
RUN_SUMMARY = ["summary", "grain_count", "time_step", "steps_per_sample", "sample_every_us",
               "t_end_us", "initial_energy"]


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
            doc = upgrade_v1(doc)
        if doc.get("schema") in ("chain-fit/1", "chain-fit/2"):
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


def summary(side):
    """{relative path: comparable content} of a folder or a saved summary."""
    if os.path.isfile(side):
        with open(side) as f:
            files = json.load(f)["files"]
        # A summary saved from chain-fit/1 results compares in /2's fields.
        for d in files.values():
            if "fit" in d:
                upgrade_v1(d["fit"])
        return files
    out = {}
    for rel, full in sorted(walk(side).items()):
        d = describe(full)
        if d is not None:
            out[rel] = d
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b", nargs="?")
    ap.add_argument("--rel-tol", type=float, default=1e-9)
    ap.add_argument("--abs-tol", type=float, default=1e-300)
    ap.add_argument("--all-files", action="store_true",
                    help="a file present on one side only is a difference")
    ap.add_argument("--save", metavar="SUMMARY", help="write the numbers of A to SUMMARY and exit")
    args = ap.parse_args()
    if args.save:
        files = summary(args.a)
        with open(args.save, "w") as f:
            json.dump({"about": "numbers of a pipeline output folder, for tests/regress/compare.py",
                       "files": files}, f, indent=1, sort_keys=True)
            f.write("\n")
        print(f"compare: saved {len(files)} files of {args.a} to {args.save}")
        return
    if args.b is None:
        ap.error("give two sides to compare, or --save")
    fa, fb = summary(args.a), summary(args.b)
    differences = 0
    compared_files = 0
    compared_numbers = 0
    worst = (0.0, "")
    for rel in sorted(set(fa) & set(fb)):
        da, db = fa[rel], fb[rel]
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
    only_a = sorted(set(fa) - set(fb))
    only_b = sorted(set(fb) - set(fa))
    for k in only_a:
        print(f"only in {args.a}: {k}")
    for k in only_b:
        print(f"only in {args.b}: {k}")
    if args.all_files:
        differences += len(only_a) + len(only_b)
    print(f"compare: {compared_files} files, {compared_numbers} numbers, {differences} differ "
          f"beyond {args.rel_tol:g} relative; largest relative distance {worst[0]:.3e}"
          f"{' at ' + worst[1] if worst[1] else ''}")
    sys.exit(1 if differences else 0)


if __name__ == "__main__":
    main()
