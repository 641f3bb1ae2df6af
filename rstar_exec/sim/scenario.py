"""Scenarios: the terrain along a traverse, slip events and faults, shared by every plant.

A scenario is read once, at the edge, through :mod:`rstar_exec.yamlio` and becomes a
frozen :class:`Scenario`. Both the surrogate and the PyBullet plant read the same file:

- ``surfaces``: named surface types. ``friction`` is for the physics engine; for each
  mode, ``cost_factor`` and ``speed_factor`` are multipliers of the feasibility graph's
  nominal figures (its mobility lower bound C-bar in J/m and the speed of its unit
  primitive), so firm ground at factor 1.0 *is* the graph's lower bound: one home per
  figure. :meth:`Scenario.mode_cost_j_per_m` resolves them against a graph.
- ``segments``: from distance x (metres along the commanded heading), a surface and a
  slope in degrees; the first starts at 0, the last runs on for ever.
- ``slips``: ``pull`` events (a backward rope force in newtons acting for ``duration_s``
  seconds from when the robot first reaches ``at_m``; the PyBullet plant applies the
  force, the surrogate applies its stated per-mode ``progress`` factor, the fraction of
  nominal progress made while pulled, negative = dragged back, and ``energy_factor``, the
  energy per step while pulled as a multiple of nominal: back-driven wheel motors burn
  copper; both measured on PyBullet by ``benchmarks/calibrate_pybullet.py``) and ``patch`` events (a
  loss of progress over ``length_m`` of ground).
- ``faults``: faults a plant reports when the robot reaches ``at_m`` (``locked-wheel``,
  ``nan-odometry``, ``nan-power``, ``joint-tracking``), for ``count`` mobility primitives
  (None: for the rest of the traverse), in the listed modes.
- ``noise``: the plant's own measurement noise (odometry, power), seeded by the plant.
- ``terrain``: optional shaped ground, scanner and IMU (:mod:`terrain_geometry`); the
  surrogate ignores it.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.errors import InputError
from rstar_exec.sim.terrain_geometry import TerrainSpec, terrain_diagnostics
from rstar_exec.yamlio import Document, load_file

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph

MODES: tuple[str, ...] = ("DRIVE", "INCHWORM", "SCULL", "WALK")
"""The mobility modes, in the policy's action order (interfaces.md)."""

SCENARIO_DIR = Path(__file__).with_name("scenarios")
DEFAULT_SCENARIO = "flat"

ModeName = Literal["DRIVE", "INCHWORM", "SCULL", "WALK"]
Name = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_-]*$")]
Metres = Annotated[float, Field(ge=0.0, le=10_000.0, allow_inf_nan=False)]
Factor = Annotated[float, Field(gt=0.0, le=100.0, allow_inf_nan=False)]
# A stalled wheel's J/m can pass a limb mode's: ~100x driving's firm C-bar (PyBullet).
CostFactor = Annotated[float, Field(gt=0.0, le=1000.0, allow_inf_nan=False)]
# A pulled walking robot is dragged back ~6 times its firm-ground stride (PyBullet).
Progress = Annotated[float, Field(ge=-20.0, le=20.0, allow_inf_nan=False)]
SmallRel = Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class ModeFigures(_Strict):
    """A surface's figures for one mode, as multipliers of the graph's nominal ones."""

    cost_factor: CostFactor = Field(description="J/m as a multiple of the graph's C-bar")
    speed_factor: Factor = Field(description="speed as a multiple of the unit primitive's")


class Surface(_Strict):
    """A surface type: friction for physics, per-mode cost and speed for the surrogate."""

    description: str = Field(default="", max_length=500)
    friction: Annotated[float, Field(gt=0.0, le=2.0, allow_inf_nan=False)]
    modes: dict[ModeName, ModeFigures]


class Segment(_Strict):
    """From ``from_m`` on (until the next segment), this surface at this slope."""

    from_m: Metres
    surface: Name
    slope_deg: Annotated[float, Field(ge=-30.0, le=30.0, allow_inf_nan=False)] = 0.0


ModeProgress = dict[ModeName, Progress]


class PullSlip(_Strict):
    """A backward pull (rope) of ``force_n`` for ``duration_s`` from when x reaches ``at_m``."""

    kind: Literal["pull"]
    at_m: Metres
    force_n: Annotated[float, Field(gt=0.0, le=5000.0, allow_inf_nan=False)]
    duration_s: Annotated[float, Field(gt=0.0, le=3600.0, allow_inf_nan=False)]
    progress: ModeProgress = Field(
        description="surrogate: fraction of nominal progress "
        "made while pulled (negative: dragged back)"
    )
    energy_factor: dict[ModeName, Factor] | None = Field(
        default=None,
        description="surrogate: energy per step while pulled as a multiple of "
        "the nominal (None: 1 for every mode, power unchanged)",
    )

    def energy_factor_of(self, mode: str) -> float:
        """Return the pulled energy multiple of ``mode`` (1.0 when none is stated)."""
        return 1.0 if self.energy_factor is None else self.energy_factor[mode]  # type: ignore[index]


class PatchSlip(_Strict):
    """A loss of progress over ``[at_m, at_m + length_m)`` of ground."""

    kind: Literal["patch"]
    at_m: Metres
    length_m: Annotated[float, Field(gt=0.0, le=10_000.0, allow_inf_nan=False)]
    progress: ModeProgress


Slip = Annotated[PullSlip | PatchSlip, Field(discriminator="kind")]

FaultKind = Literal["locked-wheel", "nan-odometry", "nan-power", "joint-tracking"]


class Fault(_Strict):
    """A fault the plant reports once the robot reaches ``at_m``."""

    kind: FaultKind
    at_m: Metres
    count: Annotated[int, Field(ge=1, le=1_000_000)] | None = 1
    modes: tuple[ModeName, ...] = Field(default=MODES, min_length=1, max_length=4, strict=False)


class PlantNoise(_Strict):
    """The plant's own measurement noise (1-sigma), drawn from the plant's seeded generator."""

    odometry_rel: SmallRel = 0.0
    odometry_abs_m: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.0
    energy_rel: SmallRel = 0.0


class Robot(_Strict):
    """Figures of the robot the surrogate needs (robosimian.md)."""

    weight_n: Annotated[float, Field(gt=0.0, le=1e5, allow_inf_nan=False)] = 1215.0
    climb_efficiency: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)] = 0.5


class Scenario(_Strict):
    """A frozen, validated scenario. Build with :func:`load_scenario`."""

    scenario: Name
    description: str = Field(default="", max_length=2000)
    length_m: Annotated[float, Field(gt=0.0, le=10_000.0, allow_inf_nan=False)]
    robot: Robot = Robot()
    surfaces: dict[Name, Surface] = Field(min_length=1, max_length=64)
    segments: tuple[Segment, ...] = Field(min_length=1, max_length=10_000, strict=False)
    slips: tuple[Slip, ...] = Field(default=(), max_length=1000, strict=False)
    faults: tuple[Fault, ...] = Field(default=(), max_length=1000, strict=False)
    noise: PlantNoise = PlantNoise()
    terrain: TerrainSpec | None = None  # shaped ground (terrain_geometry.py); None: a plane

    def segment_index(self, x: float) -> int:
        """Return the index of the segment under distance ``x`` (before 0: the first)."""
        starts = [s.from_m for s in self.segments]
        return max(bisect.bisect_right(starts, x) - 1, 0)

    def segment_at(self, x: float) -> Segment:
        """Return the segment under distance ``x``."""
        return self.segments[self.segment_index(x)]

    def surface_at(self, x: float) -> Surface:
        """Return the surface under distance ``x``."""
        return self.surfaces[self.segment_at(x).surface]

    def slips_at(self, x: float) -> tuple[Slip, ...]:
        """Return the slip events whose trigger lies at or before ``x`` (patches: containing it)."""
        out: list[Slip] = []
        for s in self.slips:
            if isinstance(s, PatchSlip):
                if s.at_m <= x < s.at_m + s.length_m:
                    out.append(s)
            elif s.at_m <= x:
                out.append(s)
        return tuple(out)

    def climb_cost_j_per_m(self, slope_deg: float) -> float:
        """Return the extra J/m of climbing a slope (none downhill: no regeneration)."""
        rise = math.sin(math.radians(slope_deg))
        return max(rise, 0.0) * self.robot.weight_n / self.robot.climb_efficiency

    def mode_cost_j_per_m(self, graph: FeasibilityGraph, mode: str, x: float) -> float:
        """Return the nominal J/m of ``mode`` at ``x``: surface factor x graph C-bar + climb."""
        seg = self.segment_at(x)
        figures = self.surfaces[seg.surface].modes[mode]  # type: ignore[index]
        return figures.cost_factor * nominal_lower_bound(graph, mode) + self.climb_cost_j_per_m(
            seg.slope_deg
        )


def nominal_lower_bound(graph: FeasibilityGraph, mode: str) -> float:
    """Return the graph's firm-ground J/m for ``mode`` (its stated C-bar, else energy/distance)."""
    prim = graph.mobility_primitive(mode)
    if prim.lower_bound_j_per_m is not None:
        return float(prim.lower_bound_j_per_m)
    return float(prim.energy_j / prim.distance_m)


def _semantic_checks(sc: Scenario, doc: Document) -> list[Diagnostic]:
    diags: list[Diagnostic] = []
    for name, surf in sc.surfaces.items():
        missing = [m for m in MODES if m not in surf.modes]
        if missing:
            diags.append(
                doc.diagnostic(
                    ("surfaces", name, "modes"),
                    "scenario-surface-modes",
                    f"surface '{name}' lacks figures for {', '.join(missing)}",
                    key=True,
                )
            )
    if sc.segments[0].from_m != 0.0:
        diags.append(
            doc.diagnostic(
                ("segments", 0, "from_m"),
                "scenario-segments-start",
                "the first segment must start at from_m: 0",
            )
        )
    for i, seg in enumerate(sc.segments):
        if seg.surface not in sc.surfaces:
            known = ", ".join(sorted(sc.surfaces))
            diags.append(
                doc.diagnostic(
                    ("segments", i, "surface"),
                    "scenario-unknown-surface",
                    f"unknown surface '{seg.surface}' (known: {known})",
                )
            )
        if i and seg.from_m <= sc.segments[i - 1].from_m:
            diags.append(
                doc.diagnostic(
                    ("segments", i, "from_m"),
                    "scenario-segments-order",
                    f"from_m {seg.from_m} must exceed the previous "
                    f"segment's {sc.segments[i - 1].from_m}",
                )
            )
        if seg.from_m >= sc.length_m:
            diags.append(
                doc.diagnostic(
                    ("segments", i, "from_m"),
                    "scenario-beyond-length",
                    f"segment starts at {seg.from_m} m, at or beyond length_m {sc.length_m}",
                )
            )
    for kind, items in (("slips", sc.slips), ("faults", sc.faults)):
        for i, item in enumerate(items):
            if item.at_m > sc.length_m:
                diags.append(
                    doc.diagnostic(
                        (kind, i, "at_m"),
                        "scenario-beyond-length",
                        f"at_m {item.at_m} is beyond length_m {sc.length_m}",
                    )
                )
    for i, slip in enumerate(sc.slips):
        missing = [m for m in MODES if m not in slip.progress]
        if missing:
            diags.append(
                doc.diagnostic(
                    ("slips", i, "progress"),
                    "scenario-slip-modes",
                    f"slip progress lacks {', '.join(missing)}",
                )
            )
        factors = getattr(slip, "energy_factor", None)
        missing = [m for m in MODES if factors is not None and m not in factors]
        if missing:
            diags.append(
                doc.diagnostic(
                    ("slips", i, "energy_factor"),
                    "scenario-slip-modes",
                    f"slip energy_factor lacks {', '.join(missing)}",
                )
            )
    return diags


def _pydantic_diagnostics(exc: ValidationError, doc: Document, rule: str) -> list[Diagnostic]:
    out = []
    for err in exc.errors(include_url=False):
        loc = tuple(err["loc"])
        where = ".".join(str(p) for p in loc) or "(top level)"
        key = err["type"] == "extra_forbidden"
        out.append(doc.diagnostic(loc, rule, f"{where}: {err['msg']}", key=key))
    return out


def scenario_from_document(doc: Document) -> Scenario:
    """Validate a read document into a :class:`Scenario`, every problem located.

    Raises:
        InputError: with one diagnostic per problem found.
    """
    try:
        sc = Scenario.model_validate(doc.data)
    except ValidationError as exc:
        raise InputError(_pydantic_diagnostics(exc, doc, "scenario-schema")) from None
    diags = _semantic_checks(sc, doc)
    diags = diags or terrain_diagnostics(sc, doc)
    if diags:
        raise InputError(diags)
    return sc


def shipped_scenarios() -> tuple[str, ...]:
    """Return the names of the scenarios shipped with the package."""
    return tuple(sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml")))


def load_scenario(name_or_path: str | Path | None = None) -> Scenario:
    """Load a shipped scenario by name (None: ``flat``) or a scenario file by path.

    A bare name (no ``/``, no ``.yaml``) names a shipped scenario; anything else is a path.

    Raises:
        InputError: located diagnostics for an unknown name or any problem in the file.
    """
    if name_or_path is None:
        name_or_path = DEFAULT_SCENARIO
    text = str(name_or_path)
    is_name = (
        isinstance(name_or_path, str) and "/" not in text and not text.endswith((".yaml", ".yml"))
    )
    if is_name:
        if text not in shipped_scenarios():
            raise InputError(
                [
                    Diagnostic(
                        text,
                        1,
                        1,
                        "scenario-unknown",
                        f"no shipped scenario '{text}' (shipped: "
                        f"{', '.join(shipped_scenarios())}); give a path "
                        f"to a .yaml file for your own",
                    )
                ]
            )
        path: Path = SCENARIO_DIR / f"{text}.yaml"
    else:
        path = Path(name_or_path)
    return scenario_from_document(load_file(path))


def mode_index(mode: str) -> int:
    """Return the action index of a mode name (raises ``KeyError`` for an unknown mode)."""
    return _MODE_INDEX[mode]


_MODE_INDEX: Mapping[str, int] = {m: i for i, m in enumerate(MODES)}
