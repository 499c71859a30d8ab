"""``ct.analyze``: chain-analyze's analyses in process.

Every function takes a trajectory (a path, the Table ``ct.run`` or
``ct.read`` returned, or its ``.df``; a frame derived from one with
``record=table.run``) and chain-analyze's options for that analysis as
keyword arguments (``chain-analyze NAME --help`` lists them; ``-`` becomes
``_``: ``tau_us=50`` for ``--tau-us 50``, ``per_member=True`` for
``--per-member``). It returns the analysis table (:class:`Table`: ``.df``,
``.result`` the scalar results, ``.run``, ``.stages``), the one the CLI
writes for the same input and options; ``output=PATH`` keeps it in a file
as well.

>>> import chain_toolkit as ct
>>> traj = ct.run("preset:steel-n38-dw-19", members=4, t_end_us=2000)
>>> vmax = ct.analyze.vmax(traj)
>>> vmax.df.columns
['t_us', 'member', 'vmax_mm_per_us', 'grain']
>>> kappa = ct.analyze.fluctuation(traj, tau_us=100)
>>> sorted(kappa.result)                          # doctest: +SKIP
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Dict, Optional

from . import _native
from ._stage import options as _options
from ._table import PathLike, Summary, Table, read_into_memory, scratch, source_path
from .records import RunRecord

__all__ = [
    "energy",
    "ke_density",
    "vmax",
    "fluctuation",
    "velocities",
    "contacts",
    "forces",
    "impulse",
    "spectrum",
    "walls",
    "ergodicity",
    "waves",
    "lyapunov",
    "transmission",
    "ensemble",
    "summary",
    "many",
    "run",
]


def run(
    name: str,
    source: Any,
    *,
    output: Optional[PathLike] = None,
    record: Optional[RunRecord] = None,
    **options: Any,
) -> Table:
    """Runs the analysis ``name`` (``vmax``, ``ke-density``, …) on
    ``source`` with chain-analyze's ``options``; see the module's doc."""
    name = name.replace("_", "-")
    with scratch() as folder:
        path = source_path(source, folder, "input.parquet", record)
        # The output given is the CLI's -o (refused when it is the input,
        # written atomically); without one, a file in the scratch folder.
        out = os.fspath(output) if output is not None else os.fspath(folder / "table.parquet")
        _native.analyze([name, path, "-o", out, *_options(options)])
        table = read_into_memory(Path(out))
        if output is not None:
            table.path = out
    return table


def _analysis(name: str, doc: str):
    def analysis(source: Any, *, output: Optional[PathLike] = None,
                 record: Optional[RunRecord] = None, **options: Any) -> Table:
        return run(name, source, output=output, record=record, **options)

    analysis.__name__ = analysis.__qualname__ = name.replace("-", "_")
    analysis.__doc__ = (
        f"``chain-analyze {name}``: {doc}\n\n"
        f"Options: as ``chain-analyze {name} --help`` lists them, ``-`` as ``_``."
    )
    return analysis


energy = _analysis("energy", "kinetic, potential and total energy per sample (and the balance of a damped or driven run).")
ke_density = _analysis("ke-density", "kinetic energy per grain and sample (``normalize=``, ``stride=``).")
vmax = _analysis("vmax", "the largest speed per sample and the grain holding it (Fig. 3; the input of ``ct.fit.erfc``).")
fluctuation = _analysis("fluctuation", "σ_K over windows of ``tau_us`` and κ(t) (Fig. 5).")
velocities = _analysis("velocities", "the velocity histogram over a time range (Fig. 6; ``bins=``, ``per_member=True``).")
contacts = _analysis("contacts", "contact counts over a time range.")
forces = _analysis("forces", "overlaps and forces of contacts (``contacts=[0, 19, 38]``).")
impulse = _analysis("impulse", "the wall impulse over a time range.")
spectrum = _analysis("spectrum", "the DCT of v² of one grain (``grain=``, ``cut_hz=``).")
walls = _analysis("walls", "the wall-contact episodes.")
ergodicity = _analysis("ergodicity", "the energy metric of Thirumalai and Mountain.")
waves = _analysis("waves", "the leading solitary wave per sample and member; its speed V_s beside Nesterenko's (``threshold=``, ``window_us=``, ``margin=``).")
lyapunov = _analysis("lyapunov", "the largest Lyapunov exponent from an ensemble of K ≥ 2 members (``from_us=``, ``max_distance=``).")
transmission = _analysis("transmission", "a pulse's energy on either side of an interface and near it; the reflected and transmitted fractions (``interface=``, ``near=``, ``floor=``, ``at_us=``).")
ensemble = _analysis("ensemble", "a per-member table reduced to mean, std and sem over the members at every key.")


def summary(
    source: Any,
    *,
    output: Optional[PathLike] = None,
    record: Optional[RunRecord] = None,
    **options: Any,
) -> Dict[str, Any]:
    """``chain-analyze summary``: the headline numbers of energy,
    fluctuation (``tau_us=``), contacts and impulse over a range (the last
    10 % by default) in one pass, as the JSON object the CLI prints (a dict;
    docs/analyses.md describes every field).

    >>> ct.analyze.summary(traj)["kappa_final"]      # doctest: +SKIP
    """
    with scratch() as folder:
        path = source_path(source, folder, "input.parquet", record)
        out = os.fspath(output) if output is not None else os.fspath(folder / "summary.json")
        _native.analyze(["summary", path, "-o", out, *_options(options)])
        with open(out, encoding="utf-8") as f:
            return Summary(json.load(f))


def many(source: Any, *, record: Optional[RunRecord] = None, **options: Any) -> Dict[str, Table]:
    """``chain-analyze many``: several analyses over one read of the
    trajectory. ``vmax=True, fluctuation=True, fluctuation_tau_us=50``
    asks for two tables (an analysis' options prefixed with its name, as
    on the command line); returns them by analysis name.

    >>> tables = ct.analyze.many(traj, vmax=True, energy=True)  # doctest: +SKIP
    >>> tables["vmax"].df.height
    """
    names = {
        n for n, v in options.items()
        if v is True and n in __all__ and n not in ("many", "run", "summary")
    }
    with scratch() as folder:
        path = source_path(source, folder, "input.parquet", record)
        outs = {n: folder / f"{n}.parquet" for n in names}
        rest = {k: v for k, v in options.items() if k not in names}
        argv = ["many", path]
        for n, out in sorted(outs.items()):
            argv += ["--" + n.replace("_", "-"), os.fspath(out)]
        _native.analyze(argv + _options(rest))
        return {n: read_into_memory(out) for n, out in outs.items()}
