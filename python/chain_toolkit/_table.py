"""Tables (trajectories, analysis tables, fit tables) as polars frames with
their provenance, ``read``, and the way a frame goes back to a file for the
next stage.

How the data travels: the Rust stages write Parquet (the writer the CLI
uses, so the same bytes) and chain-io's reader decodes it in Rust, the
checksum verified as every stage of the CLI verifies it; the decoded Arrow
record batches go to polars through the Arrow C stream interface without a
copy. The Parquet file itself is the hand-over from the stage to the reader
(a run or an analysis without ``output=`` writes a temporary file, removed
once read): the simulator and the analyses write files, not Arrow in
memory. A frame handed back to a stage is written to a temporary Parquet
file with its record in the metadata (pyarrow), exactly the numbers it
holds.
"""
from __future__ import annotations

import json
import os
import tempfile
import weakref
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Union

import polars as pl

from . import _native
from ._native import ChainError
from .records import FitResult, RunRecord, Stage

PathLike = Union[str, "os.PathLike[str]"]

class Table:
    """A table of the toolkit with its provenance.

    ``df`` is the polars DataFrame (read on first use when the table is a
    file, ``lazy()`` scans the file instead); ``run`` the run record
    (``chain.run``, typed), ``stages`` the stage records, ``result`` an
    analysis' scalar results (``chain.analyze.result``), ``metadata`` every
    key-value pair as text. ``df, record = table`` unpacks the two.

    >>> t = ct.read("vmax.parquet")                   # doctest: +SKIP
    >>> t.df.columns, t.run.grain_count, t.stages[-1].stage
    (['t_us', 'member', 'vmax_mm_per_us', 'grain'], 38, 'vmax')
    """

    def __init__(
        self,
        metadata: Dict[str, str],
        df: Optional[pl.DataFrame] = None,
        path: Optional[str] = None,
    ):
        self.metadata = metadata
        self.path = path
        self._df = df
        self.run: Optional[RunRecord] = (
            RunRecord.from_json(metadata["chain.run"]) if "chain.run" in metadata else None
        )
        self.stages: List[Stage] = [
            Stage.from_dict(s) for s in json.loads(metadata.get("chain.stages", "[]"))
        ]
        self.result: Optional[Dict[str, Any]] = (
            json.loads(metadata["chain.analyze.result"])
            if "chain.analyze.result" in metadata
            else None
        )
        # Set by ct.run: the CLI's warnings and summary line.
        self.warnings: List[str] = []
        self.summary_line: Optional[str] = None
        if df is not None:
            _remember(df, self)

    @property
    def record(self) -> Optional[RunRecord]:
        """The run record (the same as ``run``)."""
        return self.run

    @property
    def df(self) -> pl.DataFrame:
        if self._df is None:
            if self.path is None:
                raise ChainError("chain-toolkit: error: this table has neither a frame nor a file")
            self._df = frame(self.path)
            _remember(self._df, self)
        return self._df

    def lazy(self) -> pl.LazyFrame:
        """The table as a LazyFrame: a scan of its file when it has one (for
        tables larger than memory), else the frame's."""
        if self.path is not None and os.path.exists(self.path):
            return pl.scan_parquet(self.path)
        return self.df.lazy()

    def __iter__(self) -> Iterator[Any]:
        yield self.df
        yield self.run

    def __repr__(self) -> str:
        what = self.stages[-1].stage if self.stages else ("trajectory" if self.run else "table")
        shape = self._df.shape if self._df is not None else "not loaded"
        return f"<chain_toolkit.Table {what} {shape}{' ' + self.path if self.path else ''}>"


# Frames that came from a Table (a run, an analysis, a read), so that
# `ct.analyze.vmax(df)` finds their record; by id, forgotten with the frame.
_FRAMES: Dict[int, "weakref.ref[pl.DataFrame]"] = {}
_TABLES: Dict[int, Table] = {}


def _remember(df: pl.DataFrame, table: Table) -> None:
    key = id(df)

    def forget(_ref: Any, key: int = key) -> None:
        _FRAMES.pop(key, None)
        _TABLES.pop(key, None)

    _FRAMES[key] = weakref.ref(df, forget)
    _TABLES[key] = table


def table_of(df: pl.DataFrame) -> Optional[Table]:
    """The Table a frame came from (None for a frame made otherwise, or
    derived from one: a filtered frame is a new frame)."""
    ref = _FRAMES.get(id(df))
    if ref is not None and ref() is df:
        return _TABLES.get(id(df))
    return None


def footer(path: PathLike) -> Dict[str, str]:
    """Every key-value pair of a Parquet file's footer but ``ARROW:schema``."""
    try:
        meta = pl.read_parquet_metadata(os.fspath(path))
    except Exception as e:  # polars' own error types vary by version
        raise ChainError(f"chain-toolkit: error: {os.fspath(path)}: not a Parquet file ({e})") from None
    return {k: v for k, v in meta.items() if k != "ARROW:schema"}


def read(path: PathLike, *, lazy: bool = False) -> Union[Table, FitResult, "Summary"]:
    """Reads any file of the toolkit with its provenance parsed.

    A Parquet file (trajectory, analysis table, sweep or collect table)
    gives a :class:`Table`, decoded by chain-io with its checksum verified
    (a damaged or changed file is a ChainError); a fit result (JSON,
    ``chain-fit/2``) a :class:`~chain_toolkit.records.FitResult`; a
    ``chain-analyze summary`` JSON a :class:`Summary` (a dict). ``lazy=True`` leaves a
    Parquet file unread until ``.df`` (``.lazy()`` scans it).

    >>> traj = ct.read("traj.parquet")                # doctest: +SKIP
    >>> traj.run.time_step.dt_us, traj.df.height
    """
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise ChainError(f"chain-toolkit: error: {p}: no such file")
    with open(p, "rb") as f:
        head = f.read(4)
    if head == b"PAR1":
        table = Table(footer(p), path=p)
        if not lazy:
            table.df  # noqa: B018 (reads it now)
        return table
    try:
        with open(p, encoding="utf-8") as f:
            doc = json.load(f)
    except (ValueError, UnicodeDecodeError) as e:
        raise ChainError(f"chain-toolkit: error: {p}: neither Parquet nor JSON ({e})") from None
    if isinstance(doc, dict) and str(doc.get("schema", "")).startswith("chain-fit/"):
        return FitResult.from_dict(doc)
    if isinstance(doc, dict) and "chain.run" in doc and "chain.stages" in doc:
        # chain-analyze summary's JSON: the dict, its provenance typed.
        return Summary(doc)
    raise ChainError(
        f"chain-toolkit: error: {p}: JSON, but neither a fit result (schema chain-fit/N) "
        "nor a summary (chain.run, chain.stages)"
    )


class Summary(dict):
    """``chain-analyze summary``'s JSON: the dict as the CLI writes it, with
    ``run`` (the run record, typed) and ``stages``."""

    @property
    def run(self) -> RunRecord:
        return RunRecord.from_dict(self["chain.run"])

    @property
    def stages(self) -> List[Stage]:
        return [Stage.from_dict(s) for s in self["chain.stages"]]


@contextmanager
def scratch() -> Iterator[Path]:
    """A temporary folder for a stage's files, removed afterwards."""
    with tempfile.TemporaryDirectory(prefix="chain-toolkit-") as d:
        yield Path(d)


def frame(path: PathLike) -> pl.DataFrame:
    """The table at `path` as a polars DataFrame: decoded by chain-io (the
    checksum verified), its Arrow buffers taken over by polars."""
    stream = _native.read_arrow(os.fspath(path))
    return pl.DataFrame(stream)


def read_into_memory(path: Path) -> Table:
    """A table read whole into memory (its file may then go)."""
    return Table(footer(path), df=frame(path))


def source_path(
    source: Any,
    folder: Path,
    name: str,
    record: Optional[RunRecord] = None,
) -> str:
    """The file a stage reads for `source`: a path as it is; a Table's file
    when it has one; a frame (a Table's, or any with ``record=``) written to
    `folder`/`name` with its provenance."""
    if isinstance(source, (str, os.PathLike)):
        return os.fspath(source)
    table: Optional[Table] = None
    df: Optional[pl.DataFrame] = None
    if isinstance(source, Table):
        table = source
        if table.path is not None and os.path.exists(table.path):
            return table.path
        df = table.df
    elif isinstance(source, pl.DataFrame):
        df = source
        table = table_of(source)
    elif isinstance(source, pl.LazyFrame):
        df = source.collect()
    else:
        raise ChainError(
            "chain-toolkit: error: expected a path, a chain_toolkit Table or a polars "
            f"DataFrame, got {type(source).__name__}"
        )
    meta: Dict[str, str] = dict(table.metadata) if table is not None else {}
    if record is not None:
        meta["chain.run"] = record.to_json()
    if "chain.run" not in meta and "chain.stages" not in meta:
        raise ChainError(
            "chain-toolkit: error: this frame carries no run record (it was derived from a "
            "table: filtered, joined, …): pass record=table.run"
        )
    # The checksum covers the columns as written; the frame may differ.
    meta.pop("chain.checksum", None)
    path = folder / name
    write_frame(df, path, meta)
    return os.fspath(path)


def write_frame(df: pl.DataFrame, path: Path, metadata: Dict[str, str]) -> None:
    """`df` as Parquet with `metadata` (footer and Arrow schema alike)."""
    import pyarrow.parquet as pq

    arrow = df.to_arrow()
    arrow = arrow.replace_schema_metadata({k: v for k, v in metadata.items()})
    pq.write_table(arrow, path)
