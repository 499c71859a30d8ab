"""Typed views of the toolkit's provenance: the run record ``chain.run``,
the stage records ``chain.stages`` and a fit result (docs/data-contract.md,
docs/fit.md).

Each class keeps the fields a caller reaches for most as attributes and the
whole JSON object as ``raw``, so nothing the file holds is lost (a field
added to the contract later is in ``raw`` before it has an attribute here).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional


@dataclass(frozen=True)
class Energies:
    """Kinetic, potential and total energy, mg·mm²/µs²."""

    kinetic: float
    potential: float
    total: float

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Energies":
        return cls(
            kinetic=d["kinetic_mg_mm2_per_us2"],
            potential=d["potential_mg_mm2_per_us2"],
            total=d["total_mg_mm2_per_us2"],
        )


@dataclass(frozen=True)
class TimeStep:
    """The time step: as requested (``"auto (t_c / 2000)"``, a number) and
    as run, with the shortest two-body collision time it was taken from."""

    requested: str
    dt_us: float
    shortest_collision_time_us: Optional[float]
    steps_per_collision: Optional[float]

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "TimeStep":
        return cls(
            requested=str(d.get("requested")),
            dt_us=d["dt_us"],
            shortest_collision_time_us=d.get("shortest_collision_time_us"),
            steps_per_collision=d.get("steps_per_collision"),
        )


@dataclass(frozen=True)
class Grains:
    """One run of equal grains in the chain: the first grain (1-based), how
    many, their radius, mass and material name."""

    first: int
    count: int
    radius_mm: float
    mass_mg: float
    material: Optional[str]

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Grains":
        material = d.get("material")
        if isinstance(material, dict):
            material = material.get("name")
        return cls(
            first=d["grain"],
            count=d.get("count", 1),
            radius_mm=d["radius_mm"],
            mass_mg=d["mass_mg"],
            material=material,
        )


@dataclass(frozen=True)
class Member:
    """One ensemble member's energies and wall impulses."""

    member: int
    initial_energy: float
    final_energy: float
    max_rel_energy_error: float
    raw: Dict[str, Any] = field(repr=False, compare=False)

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Member":
        return cls(
            member=d["member"],
            initial_energy=d["initial_energy_mg_mm2_per_us2"],
            final_energy=d["final_energy_mg_mm2_per_us2"],
            max_rel_energy_error=d["max_rel_energy_error"],
            raw=d,
        )


@dataclass(frozen=True)
class Ensemble:
    """An ensemble: K members (member 0 the system as given, the others
    perturbed by ε × the kick energy from ``seed``) and each member's
    record, in the order of the file's rows."""

    members: int
    seed: int
    perturbation: float
    per_member: List[Member]

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Ensemble":
        return cls(
            members=d["members"],
            seed=d["seed"],
            perturbation=d["perturbation"],
            per_member=[Member.from_dict(m) for m in d.get("per_member", [])],
        )


@dataclass(frozen=True)
class Summary:
    """What the run did: steps, samples, the largest relative energy
    error, the final energies, the wall impulses."""

    steps: int
    samples: int
    max_rel_energy_error: float
    final_energy: Energies
    raw: Dict[str, Any] = field(repr=False, compare=False)

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Summary":
        return cls(
            steps=d["steps"],
            samples=d["samples"],
            max_rel_energy_error=d["max_rel_energy_error"],
            final_energy=Energies.from_dict(d["final_energy"]),
            raw=d,
        )


@dataclass(frozen=True)
class RunRecord:
    """The run record ``chain.run`` (docs/data-contract.md): the config as
    given and everything resolved from it.

    >>> rec = ct.read("traj.parquet").run            # doctest: +SKIP
    >>> rec.grain_count, rec.time_step.dt_us, rec.initial_energy.total
    (38, 0.0294985..., 3.4665...e-05)
    >>> rec.ensemble.members if rec.ensemble else 1
    4
    """

    name: Optional[str]
    config_source: str
    config: Dict[str, Any]
    grain_count: int
    grains: List[Grains]
    integrator: str
    kernel: str
    engine: Optional[str]
    time_step: TimeStep
    t_end_us: float
    sample_every_us: float
    steps_per_sample: int
    initial_energy: Energies
    summary: Summary
    ensemble: Optional[Ensemble]
    raw: Dict[str, Any] = field(repr=False, compare=False)

    @property
    def dt_us(self) -> float:
        """The time step run, µs."""
        return self.time_step.dt_us

    @property
    def members(self) -> List[int]:
        """The members the file holds (``[0]`` for a single run)."""
        if self.ensemble is None:
            return [0]
        return [m.member for m in self.ensemble.per_member]

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "RunRecord":
        engine = d.get("engine")
        return cls(
            name=d.get("name"),
            config_source=d["config_source"],
            config=d["config"],
            grain_count=d["grain_count"],
            grains=[Grains.from_dict(g) for g in d["grains"]],
            integrator=d["integrator"],
            kernel=d["kernel"],
            engine=engine.get("name") if isinstance(engine, dict) else None,
            time_step=TimeStep.from_dict(d["time_step"]),
            t_end_us=d["t_end_us"],
            sample_every_us=d["sample_every_us"],
            steps_per_sample=d["steps_per_sample"],
            initial_energy=Energies.from_dict(d["initial_energy"]),
            summary=Summary.from_dict(d["summary"]),
            ensemble=Ensemble.from_dict(d["ensemble"]) if d.get("ensemble") else None,
            raw=d,
        )

    @classmethod
    def from_json(cls, text: str) -> "RunRecord":
        return cls.from_dict(json.loads(text))

    def to_json(self) -> str:
        """The record as the file holds it (``chain.run``)."""
        return json.dumps(self.raw)


@dataclass(frozen=True)
class Stage:
    """One entry of ``chain.stages``: the tool, the stage, its input and
    parameters."""

    tool: str
    version: str
    stage: str
    input: Any
    parameters: Dict[str, Any]

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Stage":
        tool = d.get("tool") or {}
        return cls(
            tool=tool.get("name", ""),
            version=tool.get("version", ""),
            stage=d.get("stage", ""),
            input=d.get("input"),
            parameters=d.get("parameters") or {},
        )


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter (or a derived one): value, standard error and its
    kind (``classical``, ``weights``, ``members-jackknife``), unit."""

    value: float
    stderr: Optional[float]
    stderr_kind: Optional[str]
    unit: str

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Parameter":
        return cls(
            value=d["value"],
            stderr=d.get("stderr"),
            stderr_kind=d.get("stderr_kind"),
            unit=d.get("unit", ""),
        )


@dataclass(frozen=True)
class FitResult:
    """A fit result (schema ``chain-fit/2``, docs/fit.md).

    >>> fit = ct.fit.erfc(vmax)                       # doctest: +SKIP
    >>> fit.converged, fit["sigma_us"].value, fit.r_squared
    (True, 116.86..., 0.687...)
    """

    model: str
    converged: bool
    parameters: Dict[str, Parameter]
    derived: Dict[str, Parameter]
    r_squared: Optional[float]
    n_points: int
    run: Optional[RunRecord]
    warnings: List[str]
    raw: Dict[str, Any] = field(repr=False, compare=False)

    def __getitem__(self, name: str) -> Parameter:
        if name in self.parameters:
            return self.parameters[name]
        return self.derived[name]

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "FitResult":
        stats = d.get("statistics") or {}
        run = (d.get("provenance") or {}).get("run")
        return cls(
            model=d["model"],
            converged=bool((d.get("solver") or {}).get("converged")),
            parameters={k: Parameter.from_dict(v) for k, v in d.get("parameters", {}).items()},
            derived={k: Parameter.from_dict(v) for k, v in (d.get("derived") or {}).items()},
            r_squared=stats.get("r_squared"),
            n_points=stats.get("n_points", 0),
            run=RunRecord.from_dict(run) if isinstance(run, dict) else None,
            warnings=list(d.get("warnings") or []),
            raw=d,
        )
