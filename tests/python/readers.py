#!/usr/bin/env python3
"""Every Parquet reader finds the provenance: pyarrow (the embedded Arrow
schema), pandas (df.attrs), polars (the footer) and DuckDB
(parquet_kv_metadata), each with the same values for every key
(chain.run, chain.stages, chain.analyze.result, chain.fit.inputs, ...).

    readers.py FILE.parquet [FILE.parquet ...]

DuckDB is checked when it is installed (tests/python/run.sh installs it from
PyPI when it can). Exits 1 with one line per problem.
"""
import json
import sys

import pandas as pd
import polars as pl
import pyarrow.parquet as pq

try:
    import duckdb
except ImportError:  # optional: not every platform has a wheel
    duckdb = None

problems = []


def parsed(text):
    try:
        return json.loads(text)
    except ValueError:
        return text


def check(path):
    footer = {k: v for k, v in pl.read_parquet_metadata(path).items() if k != "ARROW:schema"}
    if not ({"chain.run", "chain.stages"} & set(footer)):
        problems.append(f"{path}: polars: neither chain.run nor chain.stages in the footer")
        return
    schema_meta = {k.decode(): v.decode() for k, v in (pq.read_table(path).schema.metadata or {}).items()}
    attrs = pd.read_parquet(path).attrs
    kv = None
    if duckdb is not None:
        rows = duckdb.sql(f"select key, value from parquet_kv_metadata('{path}')").fetchall()
        kv = {bytes(k).decode(): bytes(v).decode() for k, v in rows}
    for key, value in footer.items():
        want = parsed(value)
        if key not in schema_meta or parsed(schema_meta[key]) != want:
            problems.append(f"{path}: pyarrow: read_table(f).schema.metadata[{key!r}] missing or different")
        if attrs.get(key) != want:
            problems.append(f"{path}: pandas: df.attrs[{key!r}] missing or different")
        if kv is not None and (key not in kv or parsed(kv[key]) != want):
            problems.append(f"{path}: duckdb: parquet_kv_metadata has no (or another) {key!r}")
    n = pl.scan_parquet(path).select(pl.len()).collect().item()
    print(f"  {path}: {n} rows; {', '.join(sorted(footer))} seen by polars, pyarrow, pandas"
          f"{', duckdb' if duckdb else ''}")


for p in sys.argv[1:]:
    check(p)
if duckdb is None:
    print("  (duckdb not installed: skipped)")
for p in problems:
    print(f"readers: {p}", file=sys.stderr)
sys.exit(1 if problems else 0)
