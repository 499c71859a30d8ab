"""``ct.run``: ``chain-sim run`` in process."""
from __future__ import annotations

import json
import os
import warnings as _warnings
from typing import Any, Dict, Optional, Tuple, Union

from . import _native
from ._native import ChainError
from ._table import PathLike, Table, footer, read_into_memory, scratch

Config = Union[str, "os.PathLike[str]", Dict[str, Any]]


def _available_memory() -> int:
    """MemAvailable of this machine, bytes (4 GiB where it cannot be read)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 4 << 30


def run(
    config: Config,
    *,
    members: Optional[int] = None,
    t_end_us: Optional[float] = None,
    sample_every_us: Optional[float] = None,
    dt_us: Union[float, str, None] = None,
    seed: Optional[int] = None,
    perturbation: Optional[float] = None,
    steel_clock: bool = False,
    only_members: Union[int, Tuple[int, int], None] = None,
    kernel: str = "fastest",
    exact: bool = False,
    strict: bool = False,
    energy_tolerance: Optional[float] = None,
    threads: Optional[int] = None,
    allow_large: bool = False,
    output: Optional[PathLike] = None,
    max_memory_bytes: Optional[int] = None,
) -> Table:
    """Runs a simulation, as ``chain-sim run`` does, and returns its
    trajectory with its run record.

    ``config`` is a run description: a JSON file's path, ``"preset:NAME"``
    (``chain-sim presets`` lists them) or a dict in the config's JSON form.
    The keyword arguments are chain-sim run's options (``members`` is
    ``--members``, ``t_end_us`` ``--t-end-us``, ``exact=True`` ``--exact``,
    ``only_members=5`` or ``(8, 15)`` ``--only-member(s)``,
    ``steel_clock=True`` ``--steel-clock``, ...), with the same meaning,
    checks and messages. (Checkpoints and ``chain-sim resume`` are the
    CLI's.)

    Without ``output`` the trajectory is read into memory (a polars
    DataFrame, ``.df``) and nothing stays on disk; a run whose trajectory
    would pass ``max_memory_bytes`` (default: half of MemAvailable) is
    refused before its first step. With ``output=PATH`` it streams to that
    file, the one ``chain-sim run ... -o PATH`` writes, and the returned
    table reads it on first use (``.lazy()`` scans it instead).

    >>> import chain_toolkit as ct
    >>> df, rec = ct.run("preset:steel-n38-dw-19", members=4, t_end_us=2000)
    >>> rec.grain_count, rec.ensemble.members, df.height
    (38, 4, 30552)
    >>> rec.time_step.dt_us, rec.summary.max_rel_energy_error  # doctest: +SKIP
    (0.029498525073746312, 1.77...e-07)
    """
    if exact:
        if kernel not in ("fastest", "exact"):
            raise ChainError("chain-sim: error: exact=True and kernel= conflict: give one")
        kernel = "exact"
    if isinstance(only_members, int):
        only_members = (only_members, only_members)
    if isinstance(dt_us, (int, float)) and not isinstance(dt_us, bool):
        dt_us = repr(float(dt_us))
    overrides = dict(
        t_end_us=_float(t_end_us),
        sample_every_us=_float(sample_every_us),
        dt_us=dt_us,
        members=members,
        seed=seed,
        perturbation=_float(perturbation),
        steel_clock=steel_clock,
        only_members=only_members,
    )
    with scratch() as folder:
        if isinstance(config, dict):
            # The library reads configs from files: this one is written to
            # the scratch folder (its path is chain.run's config_source).
            path = folder / "config.json"
            path.write_text(json.dumps(config))
            source = os.fspath(path)
        else:
            source = os.fspath(config)
        if output is None:
            _rows, size = _native.plan(source, **overrides)
            limit = max_memory_bytes if max_memory_bytes is not None else _available_memory() // 2
            if size > limit:
                raise ChainError(
                    f"chain-sim: error: {source}: the trajectory would take {size / 1e9:.3g} GB "
                    f"in memory (limit {limit / 1e9:.3g} GB): pass output=PATH to stream it to "
                    "a file and read it with .lazy()"
                )
            target = folder / "trajectory.parquet"
        else:
            target = output
        record, warnings, summary = _native.run(
            source,
            os.fspath(target),
            kernel=kernel,
            strict=strict,
            energy_tolerance=energy_tolerance,
            threads=threads,
            allow_large=allow_large,
            **overrides,
        )
        for w in warnings:
            _warnings.warn(f"chain-sim: warning: {w}", stacklevel=2)
        if output is None:
            table = read_into_memory(target)
        else:
            table = Table(footer(target), path=os.fspath(target))
    table.warnings = list(warnings)
    table.summary_line = summary
    # The record as the run returned it (tests: the file's is the same).
    table._returned_record = record
    return table


def _float(x: Optional[float]) -> Optional[float]:
    return None if x is None else float(x)
