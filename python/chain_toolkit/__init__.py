"""The chain toolkit from Python: simulations, analyses and fits of 1-D
Hertzian granular chains, in process, with their results as polars
DataFrames and their provenance as typed records.

>>> import chain_toolkit as ct
>>> df, rec = ct.run("preset:steel-n38-dw-19", members=4, t_end_us=2000)
>>> vmax = ct.analyze.vmax(df)                # the CLI's vmax table
>>> fit = ct.fit.erfc(vmax)                   # Eq. (4) through it
>>> fit["sigma_us"].value, fit["sigma_us"].stderr   # doctest: +SKIP

``ct.run`` is ``chain-sim run``, ``ct.analyze.NAME`` ``chain-analyze NAME``,
``ct.fit.MODEL`` ``chain-fit MODEL``: the same Rust code (linked in, nothing
shelled out), the same options as keyword arguments, the same numbers, and
errors as :class:`ChainError` with the line the CLI prints. ``ct.read``
reads any of the toolkit's files with its provenance parsed.
"""
from . import _signals, analyze, fit
from ._native import ChainError
from ._native import version as _version
from ._run import run
from ._table import Summary, Table, read
from .records import FitResult, RunRecord, Stage

__version__ = _version()

_signals.start_watcher_keeping_python_handlers()

__all__ = [
    "run", "read", "analyze", "fit", "Table", "Summary", "RunRecord", "FitResult", "Stage", "ChainError",
]
