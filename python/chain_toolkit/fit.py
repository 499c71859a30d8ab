"""``ct.fit``: chain-fit's models in process.

Each function fits one model to a table (a path, a Table from
``ct.analyze`` or ``ct.read``, or its ``.df``), with chain-fit's options as
keyword arguments (``chain-fit MODEL --help``; ``range="0:15000"``,
``envelope=500``, ``x="t_us"``, ``where=["converged=true"]``). One input
gives a :class:`~chain_toolkit.records.FitResult` (the JSON result
``chain-fit/2`` the CLI writes, typed); several inputs, ``group_by=`` or
``sweep=True`` the fit table (a :class:`Table`, one row per fit). A fit
that did not converge (the CLI's exit status 3) returns its result with
``converged`` false and a warning.

>>> import chain_toolkit as ct
>>> traj = ct.run("preset:steel-n38-dw-19", members=4, t_end_us=2000)
>>> fit = ct.fit.erfc(ct.analyze.vmax(traj))
>>> fit.converged, round(fit["sigma_us"].value)   # doctest: +SKIP
(True, 117)
"""
from __future__ import annotations

import json
import os
from pathlib import Path
import warnings as _warnings
from typing import Any, Optional, Union

from . import _native
from ._stage import options as _options
from ._table import PathLike, Table, read_into_memory, scratch, source_path
from .records import FitResult, RunRecord

__all__ = ["erfc", "powerlaw", "line", "quadratic", "maxwell", "kappa_tail", "collect", "run"]


def run(
    model: str,
    *sources: Any,
    output: Optional[PathLike] = None,
    record: Optional[RunRecord] = None,
    **options: Any,
) -> Union[FitResult, Table]:
    """Fits ``model`` (``erfc``, ``powerlaw``, …) to ``sources`` with
    chain-fit's ``options``; see the module's doc."""
    if not sources:
        raise _native.ChainError(f"chain-fit: error: {model}: give at least one input")
    model = model.replace("_", "-")
    with scratch() as folder:
        paths = [
            source_path(s, folder, f"input-{i}.parquet", record) for i, s in enumerate(sources)
        ]
        table_out = len(paths) > 1 or options.get("group_by") or options.get("sweep") or model == "collect"
        # The output given is the CLI's -o (refused when it is an input,
        # written atomically); without one, a file in the scratch folder.
        out = Path(output) if output is not None else folder / ("fit.parquet" if table_out else "fit.json")
        converged, notices = _native.fit([model, *paths, "-o", os.fspath(out), *_options(options)])
        for n in notices:
            _warnings.warn(f"chain-fit: warning: {n}", stacklevel=3)
        if not converged:
            _warnings.warn(f"chain-fit: {model}: the fit did not converge", stacklevel=3)
        if table_out:
            result: Union[FitResult, Table] = read_into_memory(out)
        else:
            with open(out, encoding="utf-8") as f:
                result = FitResult.from_dict(json.load(f))
        if output is not None and isinstance(result, Table):
            result.path = os.fspath(out)
    return result


def _model(name: str, doc: str):
    def model(*sources: Any, output: Optional[PathLike] = None,
              record: Optional[RunRecord] = None, **options: Any) -> Union[FitResult, Table]:
        return run(name, *sources, output=output, record=record, **options)

    model.__name__ = model.__qualname__ = name.replace("-", "_")
    model.__doc__ = (
        f"``chain-fit {name}``: {doc}\n\n"
        f"Options: as ``chain-fit {name} --help`` lists them, ``-`` as ``_``."
    )
    return model


erfc = _model("erfc", "Eq. (4), v_a erfc((t − τ*)/σ) + v_b, through |v_max|(t) (a vmax table).")
powerlaw = _model("powerlaw", "y = A x^b through two columns (``x=``, ``y=``).")
line = _model("line", "a straight line through two columns.")
quadratic = _model("quadratic", "a quadratic in log-log through two columns.")
maxwell = _model("maxwell", "the Maxwell-Boltzmann temperature of a velocity histogram.")
kappa_tail = _model("kappa-tail", "the late plateau of κ(t) (a fluctuation table).")
collect = _model("collect", "fit results (JSON) collected into one table.")
