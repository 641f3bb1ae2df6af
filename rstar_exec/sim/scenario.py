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
  surrogate judges its obstacles by the capability table and charges its climbs
  (:mod:`rstar_exec.sim.capability`).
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
from rstar_exec.schema_errors import located
from rstar_exec.shipped import resolve, shipped_names
from rstar_exec.sim.terrain_geometry import TerrainSpec, terrain_diagnostics
from rstar_exec.yamlio import Document, load_file

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph

ModeName = Literal["DRIVE", "INCHWORM", "SCULL", "WALK"]
MODES: tuple[ModeName, ...] = ("DRIVE", "INCHWORM", "SCULL", "WALK")
"""The mobility modes, in the policy's action order (docs/algorithms.md)."""

SCENARIO_DIR = Path(__file__).with_name("scenarios")
DEFAULT_SCENARIO = "flat"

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

# What the robot survives, measured on the PyBullet robot (short runs of every gait and
# transition; docs: "Scenario limits"). The types above keep the wider physical range so
# that a program can still build a harsher world on purpose (the implausible-motion
# tests do); a scenario *file* beyond these is refused at the door.
SLOPE_LIMIT_DEG = 10.0  # on -15 deg a drive step rolls 2.4 units and a transition
# slides 0.6 m; on -20 deg transitions slide 8 m (the braked pair cannot hold the
# weight); on +15 deg driving rolls back (the wheels' voltage loop droops)
PULL_LIMIT_N = 350.0  # held by driving, inch-worming and sculling under a continuous
# pull; at 500 N a scull step is dragged back 1.3 m and a transition 3.4 m (friction 0.8)
PATCH_PLANTS = ("surrogate",)  # plants that model a patch slip (PyBullet has no patch)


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
    """Figures of the robot the surrogate needs (docs/robot.md)."""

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
    for i, seg in enumerate(sc.segments):
        if abs(seg.slope_deg) > SLOPE_LIMIT_DEG:
            diags.append(
                doc.diagnostic(
                    ("segments", i, "slope_deg"),
                    "scenario-beyond-capability",
                    f"slope_deg {seg.slope_deg:g} is beyond what the robot holds: at most "
                    f"{SLOPE_LIMIT_DEG:g} deg either way (measured on PyBullet: steeper, "
                    f"transitions slide and the drive rolls away downhill or back uphill)",
                )
            )
    for i, slip in enumerate(sc.slips):
        if isinstance(slip, PullSlip) and slip.force_n > PULL_LIMIT_N:
            diags.append(
                doc.diagnostic(
                    ("slips", i, "force_n"),
                    "scenario-beyond-capability",
                    f"force_n {slip.force_n:g} N is beyond the pulls the robot holds: at most "
                    f"{PULL_LIMIT_N:g} N (measured on PyBullet: at 500 N a transition is "
                    f"dragged 3.4 m with its braked wheel pair sliding)",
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


_NOUNS = {"slips": "slip", "faults": "fault"}


def _plant_diagnostics(sc: Scenario, doc: Document, plant: str) -> list[Diagnostic]:
    """Return what ``plant`` cannot model in ``sc`` (a patch slip: only the surrogate)."""
    if plant in PATCH_PLANTS:
        return []
    return [
        doc.diagnostic(
            ("slips", i, "kind"),
            "scenario-plant-unsupported",
            f"the {plant} plant does not model a patch slip (only "
            f"{', '.join(PATCH_PLANTS)} does); use a pull, or a surface of lower "
            f"friction over that stretch (segments)",
        )
        for i, slip in enumerate(sc.slips)
        if isinstance(slip, PatchSlip)
    ]


def scenario_from_document(doc: Document, plant: str | None = None) -> Scenario:
    """Validate a read document into a :class:`Scenario`, every problem located.

    Args:
        doc: the read document.
        plant: the plant it is for (None: any); refuses what that plant cannot model.

    Raises:
        InputError: with one diagnostic per problem found.
    """
    try:
        sc = Scenario.model_validate(doc.data)
    except ValidationError as exc:
        raise InputError(
            located(doc, exc, "scenario-schema", model=Scenario, nouns=_NOUNS)
        ) from None
    diags = _semantic_checks(sc, doc)
    diags = diags or terrain_diagnostics(sc, doc)
    if plant is not None:
        diags += _plant_diagnostics(sc, doc, plant)
    if diags:
        raise InputError(diags)
    return sc


TRAINING_OBSTACLES = ("train-pallet", "train-pallet-stairs", "train-shoal")
"""The shipped obstacle courses the learners train on (seeds 000/001: training obstacles)."""
TEST_OBSTACLES = (
    "test-logs",
    "test-rock-field",
    "test-mound-side-slope",
    "test-ditch",
    "test-parallel-logs",
)
"""The held-out ones: results are reported here and nothing is tuned on them."""


def shipped_scenarios() -> tuple[str, ...]:
    """Return the names of the scenarios shipped with the package."""
    return shipped_names(SCENARIO_DIR)


def load_scenario(name_or_path: str | Path | None = None, plant: str | None = None) -> Scenario:
    """Load a shipped scenario by name (None: ``flat``) or a scenario file by path.

    A bare name (no ``/``, no ``.yaml``) names a shipped scenario; anything else is a path.
    With ``plant`` given, what that plant cannot model is refused too (located).

    Raises:
        InputError: located diagnostics for an unknown name or any problem in the file.
    """
    if name_or_path is None:
        name_or_path = DEFAULT_SCENARIO
    path = resolve(name_or_path, SCENARIO_DIR, "scenario", "scenario-unknown")
    return scenario_from_document(load_file(path), plant)


def mode_index(mode: str) -> int:
    """Return the action index of a mode name (raises ``KeyError`` for an unknown mode)."""
    return _MODE_INDEX[mode]


_MODE_INDEX: Mapping[str, int] = {m: i for i, m in enumerate(MODES)}
