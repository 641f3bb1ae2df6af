"""V&V campaigns: what to run, how often, and which bounds its results must keep.

A campaign (``vv/campaigns/*.yaml``, or any path) names a scenario, the reference legs a
sequence would command (seed 002, Fig. 8: DRIVE 0.7 m then INCHWORM 0.5 m), the policies
to compare (by the policy factory's names), the noise levels injected into the cost
feedback, the number of runs and a master seed, and the bounds. It is read through
:mod:`rstar_exec.yamlio` and every problem is reported with its line.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.errors import InputError
from rstar_exec.filedoor import FileDoorError, read_regular
from rstar_exec.policy.factory import PolicySpec
from rstar_exec.schema_errors import did_you_mean, located
from rstar_exec.shipped import resolve, shipped_names
from rstar_exec.sim.noise import NoiseLevel
from rstar_exec.sim.scenario import MODES, ModeName, Scenario, load_scenario, shipped_scenarios
from rstar_exec.yamlio import DEFAULT_LIMITS, Document, load_file

CAMPAIGN_DIR = Path(__file__).with_name("campaigns")
PlantName = Literal["surrogate", "pybullet"]  # = rstar_exec.sim.plants.PLANTS (a test pins it)
Label = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9][\w.+-]*$")]


CostLevel = Annotated[float, Field(gt=0.0, le=1e6, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Leg(_Strict):
    """One TRAVERSE of the reference sequence: ``distance_m`` in ``mode``."""

    mode: ModeName
    distance_m: Annotated[float, Field(gt=0.0, le=1000.0, allow_inf_nan=False)]


class PolicyEntry(_Strict):
    """A policy to compare, under a label unique in the campaign."""

    label: Label
    policy: PolicySpec


class Loop(_Strict):
    """Figures of the traverse loop (docs/algorithms.md, "The loop around it")."""

    xi_min_m: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)] = 0.005
    max_steps_per_leg: Annotated[int, Field(ge=1, le=100_000)] = 2000
    chunk_runs: Annotated[int, Field(ge=1, le=100_000)] = 500
    trace_runs: Annotated[int, Field(ge=0, le=1000)] = 40
    grid_points: Annotated[int, Field(ge=2, le=2001)] = 121


class Bound(_Strict):
    """A check over every run of the selected (policy, noise level) cells.

    Kinds:
        envelope: every point (d, E) of every run's energy-vs-distance trace keeps
            ``(1 - margin_rel) c_lo d - margin_j <= E <= (1 + margin_rel) c_hi d + margin_j``,
            ``c_lo, c_hi`` the lowest and highest lower bound of the reference modes.
        final-energy: every run's total energy <= ``max_j``.
        completes: every run reaches the goal (no stall, no fault).
        return: every run that left the reference returned to it within ``max_m``.
        leaves: every run left the reference at least once (a slip must trigger a switch).

    ``energy``: the envelope is checked on the energy of the mobility primitives alone
    (the cost levels of Fig. 8) or on the total, transitions included.
    ``expect: fail`` states the bound must be violated (a baseline shown unbounded);
    it is then reported ``demonstrated``, or ``not-demonstrated`` (a failure) if it held.
    """

    name: Label
    kind: Literal["envelope", "final-energy", "completes", "return", "leaves"]
    policies: tuple[Label, ...] = Field(min_length=1, max_length=64, strict=False)
    noise_levels: tuple[Label, ...] | None = Field(default=None, max_length=64, strict=False)
    expect: Literal["hold", "fail"] = "hold"
    energy: Literal["mobility", "total"] = "mobility"
    margin_rel: Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False)] = 0.0
    margin_j: Annotated[float, Field(ge=0.0, le=1e7, allow_inf_nan=False)] = 0.0
    max_j: Annotated[float, Field(gt=0.0, le=1e9, allow_inf_nan=False)] | None = None
    max_m: Annotated[float, Field(gt=0.0, le=1e4, allow_inf_nan=False)] | None = None


class Campaign(_Strict):
    """A validated campaign. Build with :func:`load_campaign`."""

    campaign: Label
    description: str = Field(default="", max_length=4000)
    scenario: Annotated[str, Field(min_length=1, max_length=1000)] = "flat"
    plant: PlantName = "surrogate"
    reference: tuple[Leg, ...] = Field(min_length=1, max_length=100, strict=False)
    start_mode: ModeName | None = None
    lower_bounds: dict[ModeName, CostLevel] | None = None  # C-bar_0; None: the graph's
    policies: tuple[PolicyEntry, ...] = Field(min_length=1, max_length=64, strict=False)
    noise_levels: tuple[NoiseLevel, ...] = Field(min_length=1, max_length=64, strict=False)
    runs: Annotated[int, Field(ge=1, le=10_000_000)]
    master_seed: Annotated[int, Field(ge=0, le=2**63 - 1)]
    loop: Loop = Loop()
    bounds: tuple[Bound, ...] = Field(default=(), max_length=256, strict=False)

    @property
    def total_distance_m(self) -> float:
        """The reference's total distance."""
        return sum(leg.distance_m for leg in self.reference)


class LoadedCampaign(BaseModel):
    """A campaign with its scenario loaded, its source path and content hash."""

    model_config = ConfigDict(frozen=True, arbitrary_types_allowed=True)

    campaign: Campaign
    scenario: Scenario
    path: str
    sha256: str


_NOUNS = {"components": "noise", "reference": "leg", "bounds": "bound"}


def _unique(
    doc: Document, names: list[str], attr: str, section: str, rule: str
) -> list[Diagnostic]:
    seen: set[str] = set()
    out = []
    for i, name in enumerate(names):
        if name in seen:
            out.append(doc.diagnostic((section, i, attr), rule, f"duplicate {attr} '{name}'"))
        seen.add(name)
    return out


MAX_CHUNK_STEPS = 20_000_000  # runs x steps held in memory by one task (traces, draws)
MAX_TRAVERSES = 20_000_000  # runs x cells of one campaign (~1000 s here)
MAX_SAMPLE_TRACES = 5_000  # sample traces kept in the report, over all cells


def _semantic_checks(c: Campaign, doc: Document) -> list[Diagnostic]:
    diags = _unique(doc, [p.label for p in c.policies], "label", "policies", "campaign-duplicate")
    diags += _unique(
        doc, [n.name for n in c.noise_levels], "name", "noise_levels", "campaign-duplicate"
    )
    diags += _unique(doc, [b.name for b in c.bounds], "name", "bounds", "campaign-duplicate")
    labels = {p.label for p in c.policies}
    levels = {n.name for n in c.noise_levels}
    for i, b in enumerate(c.bounds):
        for j, lab in enumerate(b.policies):
            if lab not in labels:
                diags.append(
                    doc.diagnostic(
                        ("bounds", i, "policies", j),
                        "campaign-unknown-name",
                        f"no policy labelled '{lab}' (labels: {', '.join(sorted(labels))})",
                    )
                )
        for j, lev in enumerate(b.noise_levels or ()):
            if lev not in levels:
                diags.append(
                    doc.diagnostic(
                        ("bounds", i, "noise_levels", j),
                        "campaign-unknown-name",
                        f"no noise level '{lev}' (levels: {', '.join(sorted(levels))})",
                    )
                )
        needs = {"final-energy": ("max_j", b.max_j), "return": ("max_m", b.max_m)}
        if b.kind in needs and needs[b.kind][1] is None:
            diags.append(
                doc.diagnostic(
                    ("bounds", i, "kind"),
                    "campaign-bound-field",
                    f"a {b.kind} bound needs {needs[b.kind][0]}",
                )
            )
    if c.lower_bounds is not None and set(c.lower_bounds) != set(MODES):
        missing = ", ".join(m for m in MODES if m not in c.lower_bounds)
        diags.append(
            doc.diagnostic(
                ("lower_bounds",),
                "campaign-lower-bounds",
                f"lower_bounds must give every mode; missing {missing}",
                key=True,
            )
        )
    worst_steps = c.loop.chunk_runs * c.loop.max_steps_per_leg * len(c.reference)
    if worst_steps > MAX_CHUNK_STEPS:
        diags.append(
            doc.diagnostic(
                ("loop",),
                "campaign-too-large",
                f"chunk_runs x max_steps_per_leg x legs = {worst_steps:,} "
                f"run-steps per task exceeds {MAX_CHUNK_STEPS:,}; lower "
                f"chunk_runs or max_steps_per_leg",
            )
        )
    cells = len(c.policies) * len(c.noise_levels)
    if c.runs * cells > MAX_TRAVERSES:
        diags.append(
            doc.diagnostic(
                ("runs",),
                "campaign-too-large",
                f"runs x cells = {c.runs * cells:,} traverses exceeds {MAX_TRAVERSES:,}",
            )
        )
    if min(c.loop.trace_runs, c.runs) * cells > MAX_SAMPLE_TRACES:
        diags.append(
            doc.diagnostic(
                ("loop",),
                "campaign-too-large",
                f"trace_runs x cells = {c.loop.trace_runs * cells:,} sample "
                f"traces exceeds {MAX_SAMPLE_TRACES:,}",
            )
        )
    for i, p in enumerate(c.policies):
        if p.policy.name in ("rstar", "epsilon-rstar"):
            given = p.policy.params()
            absent = [k for k in ("alpha", "delta", "lam", "rho") if k not in given]
            if absent:
                diags.append(
                    doc.diagnostic(
                        ("policies", i, "policy"),
                        "campaign-policy-params",
                        f"policy {p.policy.name} needs {', '.join(absent)}",
                    )
                )
        if (
            p.policy.name in ("epsilon-rstar", "mab", "mab-nonstationary")
            and p.policy.epsilon is None
        ):
            diags.append(
                doc.diagnostic(
                    ("policies", i, "policy"),
                    "campaign-policy-params",
                    f"policy {p.policy.name} needs epsilon",
                )
            )
        if p.policy.name == "mab-nonstationary" and p.policy.alpha is None:
            diags.append(
                doc.diagnostic(
                    ("policies", i, "policy"),
                    "campaign-policy-params",
                    "policy mab-nonstationary needs alpha",
                )
            )
    return diags


def shipped_campaigns() -> tuple[str, ...]:
    """Return the names of the campaigns shipped in ``vv/campaigns``."""
    return shipped_names(CAMPAIGN_DIR)


def _campaign_path(name_or_path: str | Path) -> Path:
    return resolve(name_or_path, CAMPAIGN_DIR, "campaign", "campaign-unknown")


def load_campaign(name_or_path: str | Path) -> LoadedCampaign:
    """Load and check a campaign (a shipped name or a path) and the scenario it names.

    A scenario path that is relative is taken relative to the campaign file.

    Raises:
        InputError: every located problem of the campaign, or of its scenario.
    """
    path = _campaign_path(name_or_path)
    doc = load_file(path)
    try:
        c = Campaign.model_validate(doc.data)
    except ValidationError as exc:
        raise InputError(
            located(doc, exc, "campaign-schema", model=Campaign, nouns=_NOUNS)
        ) from None
    diags = _semantic_checks(c, doc)
    if not diags:  # the hard ceilings on total work; the soft limits are the CLI's (--yes)
        from rstar_exec.feasibility_graph import load_graph
        from vv.budget import estimate, work_diagnostics

        diags = work_diagnostics(estimate(c, load_graph()), doc, allow_large=True)
    if diags:
        raise InputError(diags)
    scen_ref: str | Path = c.scenario
    if c.scenario not in shipped_scenarios():
        scen_path = Path(c.scenario)
        if not scen_path.is_absolute():
            scen_path = path.parent / scen_path
        if not scen_path.is_file():
            raise InputError(
                [
                    doc.diagnostic(
                        ("scenario",),
                        "campaign-scenario",
                        f"scenario '{c.scenario}' is neither shipped "
                        f"({', '.join(shipped_scenarios())}) nor a file"
                        + did_you_mean(scen_path.stem, shipped_scenarios()),
                    )
                ]
            )
        scen_ref = scen_path
    scenario = load_scenario(scen_ref)
    # Hashed through the same door (a file swapped for a FIFO meanwhile cannot block).
    try:
        raw = read_regular(path, DEFAULT_LIMITS.max_bytes)
    except FileDoorError as exc:
        raise InputError([Diagnostic(str(path), 1, 1, "file-unreadable", exc.message)]) from None
    return LoadedCampaign(
        campaign=c, scenario=scenario, path=str(path), sha256=hashlib.sha256(raw).hexdigest()
    )


__all__ = [
    "MODES",
    "Bound",
    "Campaign",
    "Leg",
    "LoadedCampaign",
    "Loop",
    "PolicyEntry",
    "load_campaign",
    "shipped_campaigns",
]
