"""Selector campaigns: the executive flown with each mode selector, under sense noise.

A selector campaign (``vv/selector_campaigns/*.yaml``, or any path) names the scenarios
(shipped or paths, each optionally cut to a shorter course), the selectors to compare
(``RSTAR``, ``LEARNED``, ``GUARDED`` fly one ``TRAVERSE`` over the course after a
``SELECTOR_SET``; ``MANUAL`` flies the expert's manual sequence of the scenario, one
``SET_DISTANCE_GOAL`` per segment), the model product ``LEARNED`` and ``GUARDED`` fly
(a file, or fitted from a dataset in the campaign's setup), the sense-noise cells
(``terrain.dem_noise``, ``occlusion``, ``imu_noise_rad``), the seeds and the bounds'
margins. It is read through :mod:`rstar_exec.yamlio`; every problem is located.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.errors import InputError
from rstar_exec.filedoor import FileDoorError, read_regular
from rstar_exec.schema_errors import did_you_mean, located
from rstar_exec.shipped import resolve
from rstar_exec.sim.scenario import ModeName, Scenario, load_scenario, shipped_scenarios
from rstar_exec.yamlio import DEFAULT_LIMITS, load_file

CAMPAIGN_DIR = Path(__file__).with_name("selector_campaigns")  # not vv run's campaigns/
Label = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9][\w.+-]*$")]
SelectorName = Literal["RSTAR", "LEARNED", "GUARDED", "MANUAL"]
SELECTORS: tuple[str, ...] = ("RSTAR", "LEARNED", "GUARDED", "MANUAL")
NEEDS_PRODUCT = ("LEARNED", "GUARDED")

# Measured on this machine (docs/vv.md, "Selector campaigns", 2026-12-22): one executive
# run on PyBullet costs about this much wall time on one core, plus per metre of course.
RUN_SETUP_WALL_S = 10.0
RUN_WALL_S_PER_M = 8.0
WORK_SOFT_S = 3600.0  # refused above this estimate without --yes
WORK_HARD_S = 48 * 3600.0  # refused always
MAX_RUNS = 5000


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class ScenarioEntry(_Strict):
    """A scenario to fly, its course optionally cut to ``length_m`` (the TRAVERSE's distance)."""

    scenario: Annotated[str, Field(min_length=1, max_length=1000)]
    length_m: Annotated[float, Field(gt=0.0, le=100.0, allow_inf_nan=False)] | None = None


class ProductEntry(_Strict):
    """The model product of LEARNED and GUARDED: a model file, or fitted from a dataset.

    ``path``: a model file (``rstar learn fit`` output), relative to the campaign file;
    ``fit``: a dataset directory; the campaign's setup runs ``rstar learn fit`` on it into
    the output folder (``products/model.json``) before the first run, with ``learner``
    (``pwc``, the default: seed 000's piecewise-constant Q; ``gp``: seed 001's GP Q).
    """

    path: Annotated[str, Field(min_length=1, max_length=1000)] | None = None
    fit: Annotated[str, Field(min_length=1, max_length=1000)] | None = None
    learner: Literal["pwc", "gp"] | None = None


class Occlusion(_Strict):
    """Synthetic occlusion of a noise cell (its seed comes from the run's)."""

    kind: Literal["none", "far", "random", "all"] = "none"
    fraction: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.0


class NoiseCell(_Strict):
    """One sense-noise cell: what every scenario's ``terrain:`` gets (seeds from the run's)."""

    name: Label
    dem_sigma_m: Annotated[float, Field(ge=0.0, le=0.5, allow_inf_nan=False)] = 0.0
    drop_probability: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.0
    imu_noise_rad: Annotated[float, Field(ge=0.0, le=0.2, allow_inf_nan=False)] = 0.0
    occlusion: Occlusion = Occlusion()


class Bounds(_Strict):
    """The bounds' figures (their definitions: docs/vv.md, "Selector campaigns").

    ``energy_margin_rel``: GUARDED's total energy must stay <= (1 + margin) x the largest
    RSTAR total energy of the same (scenario, noise) cell. ``dem_reach_m``: an operator call
    is justified only within this distance before the first piece the expert's rules find
    impassable (the DEM's far edge ahead of the body centre, 2.35 m). ``complete_fraction``:
    a run completes when the sol ends ``completed`` at >= this fraction of the course.
    """

    energy_margin_rel: Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False)] = 0.10
    dem_reach_m: Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False)] = 2.35
    complete_fraction: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)] = 0.95


class SelectorCampaign(_Strict):
    """A validated selector campaign. Build with :func:`load_selector_campaign`."""

    campaign: Label
    description: str = Field(default="", max_length=4000)
    scenarios: tuple[ScenarioEntry, ...] = Field(min_length=1, max_length=64, strict=False)
    selectors: tuple[SelectorName, ...] = Field(min_length=1, max_length=4, strict=False)
    start_mode: ModeName = "DRIVE"
    product: ProductEntry | None = None
    noise: tuple[NoiseCell, ...] = Field(min_length=1, max_length=32, strict=False)
    seeds: tuple[Annotated[int, Field(ge=0, le=2**31 - 1)], ...] = Field(
        min_length=1, max_length=1000, strict=False
    )
    timeout_s: Annotated[float, Field(gt=0.0, le=86_400.0, allow_inf_nan=False)] = 1800.0
    bounds: Bounds = Bounds()

    @property
    def runs(self) -> int:
        """Scenarios x selectors x noise cells x seeds."""
        return len(self.scenarios) * len(self.selectors) * len(self.noise) * len(self.seeds)


@dataclass(frozen=True)
class LoadedSelectorCampaign:
    """A campaign with its scenarios loaded (cut to their courses), its path and hash."""

    campaign: SelectorCampaign
    scenarios: tuple[Scenario, ...]  # as loaded, in the campaign's order
    sources: tuple[Path, ...]  # each scenario's YAML file
    product_path: Path | None  # ``product.path`` resolved, or the dataset of ``fit``
    path: Path
    sha256: str

    def course_m(self, i: int) -> float:
        """Return scenario ``i``'s course: its ``length_m`` cut, else the scenario's."""
        cut = self.campaign.scenarios[i].length_m
        return float(cut if cut is not None else self.scenarios[i].length_m)


@dataclass(frozen=True)
class SelectorWork:
    """What a campaign costs, estimated before it starts."""

    runs: int
    metres: float
    wall_s: float

    def line(self) -> str:
        """The one-line estimate printed before a campaign starts."""
        return (
            f"campaign: {self.runs:,} executive runs on PyBullet, {self.metres:,.1f} m of "
            f"course in all, est. {_duration(self.wall_s)} on one core"
        )


def estimate(loaded: LoadedSelectorCampaign) -> SelectorWork:
    """Multiply the campaign out: runs, metres, wall time (the measured per-run figures)."""
    c = loaded.campaign
    per = len(c.selectors) * len(c.noise) * len(c.seeds)
    metres = sum(loaded.course_m(i) * per for i in range(len(c.scenarios)))
    return SelectorWork(c.runs, metres, c.runs * RUN_SETUP_WALL_S + metres * RUN_WALL_S_PER_M)


def work_diagnostics(
    work: SelectorWork, loaded: LoadedSelectorCampaign, *, allow_large: bool
) -> list[Diagnostic]:
    """Refuse above the soft limit (unless ``allow_large``: ``--yes``) or the hard one."""
    limit = WORK_HARD_S if allow_large else WORK_SOFT_S
    if work.wall_s <= limit:
        return []
    doc = load_file(loaded.path)
    over = (
        "the hard ceiling, even with --yes"
        if allow_large
        else f"the limit; pass --yes to run it anyway (hard ceiling {_duration(WORK_HARD_S)})"
    )
    return [
        doc.diagnostic(
            ("seeds",),
            "campaign-too-large",
            f"this campaign asks for about {_duration(work.wall_s)} of runs, above "
            f"{_duration(limit)}: {over}; lower the seeds, noise cells, scenarios or length_m",
            key=True,
        )
    ]


def _duration(s: float) -> str:
    if s >= 2 * 3600:
        return f"{s / 3600:.1f} h"
    if s >= 120:
        return f"{s / 60:.0f} min"
    return f"{s:.0f} s"


_NOUNS = {"scenarios": "scenario", "noise": "noise cell", "seeds": "seed"}


def _semantic(c: SelectorCampaign, doc: object) -> list[Diagnostic]:
    from rstar_exec.yamlio import Document

    assert isinstance(doc, Document)
    out: list[Diagnostic] = []

    def dup(names: list[object], section: str, attr: str | None) -> None:
        seen: set[object] = set()
        for i, n in enumerate(names):
            if n in seen:
                loc: tuple[object, ...] = (section, i) if attr is None else (section, i, attr)
                out.append(doc.diagnostic(loc, "campaign-duplicate", f"duplicate {section} '{n}'"))
            seen.add(n)

    dup(list(c.selectors), "selectors", None)
    dup([n.name for n in c.noise], "noise", "name")
    dup(list(c.seeds), "seeds", None)
    dup([(s.scenario, s.length_m) for s in c.scenarios], "scenarios", "scenario")
    needs = [s for s in c.selectors if s in NEEDS_PRODUCT]
    if needs and c.product is None:
        out.append(
            doc.diagnostic(
                ("selectors",),
                "campaign-product",
                f"{' and '.join(needs)} fly a model product: give product: {{path: ...}} "
                f"or product: {{fit: DATASET}}",
                key=True,
            )
        )
    if c.product is not None and (c.product.path is None) == (c.product.fit is None):
        out.append(
            doc.diagnostic(
                ("product",),
                "campaign-product",
                "product takes exactly one of path (a model file) or fit (a dataset)",
                key=True,
            )
        )
    elif c.product is not None and c.product.path is not None and c.product.learner is not None:
        out.append(
            doc.diagnostic(
                ("product", "learner"),
                "campaign-product",
                "learner is for product.fit (a model file says its own learner)",
                key=True,
            )
        )
    if c.runs > MAX_RUNS:
        out.append(
            doc.diagnostic(
                ("seeds",),
                "campaign-too-large",
                f"scenarios x selectors x noise x seeds = {c.runs:,} runs exceeds {MAX_RUNS:,}",
                key=True,
            )
        )
    for i, n in enumerate(c.noise):
        if n.occlusion.kind in ("far", "random") and n.occlusion.fraction == 0.0:
            out.append(
                doc.diagnostic(
                    ("noise", i, "occlusion"),
                    "campaign-noise",
                    f"occlusion kind {n.occlusion.kind} with fraction 0 hides nothing",
                )
            )
    return out


def load_selector_campaign(name_or_path: str | Path) -> LoadedSelectorCampaign:
    """Load and check a selector campaign (a shipped name or a path) and its scenarios.

    Raises:
        InputError: every located problem of the campaign, or of a scenario it names.
    """
    path = resolve(name_or_path, CAMPAIGN_DIR, "campaign", "campaign-unknown")
    doc = load_file(path)
    try:
        c = SelectorCampaign.model_validate(doc.data)
    except ValidationError as exc:
        raise InputError(
            located(doc, exc, "campaign-schema", model=SelectorCampaign, nouns=_NOUNS)
        ) from None
    diags = _semantic(c, doc)
    scenarios: list[Scenario] = []
    sources: list[Path] = []
    for i, entry in enumerate(c.scenarios):
        if entry.scenario in shipped_scenarios():
            src = resolve(entry.scenario, _scenario_dir(), "scenario", "scenario-unknown")
        else:
            src = Path(entry.scenario)
            src = src if src.is_absolute() else path.parent / src
            if not src.is_file():
                diags.append(
                    doc.diagnostic(
                        ("scenarios", i, "scenario"),
                        "campaign-scenario",
                        f"scenario '{entry.scenario}' is neither shipped nor a file"
                        + did_you_mean(Path(entry.scenario).stem, shipped_scenarios()),
                    )
                )
                continue
        sc = load_scenario(src, "pybullet")
        if sc.terrain is None and any(s in NEEDS_PRODUCT for s in c.selectors):
            diags.append(
                doc.diagnostic(
                    ("scenarios", i, "scenario"),
                    "campaign-scenario",
                    f"scenario '{entry.scenario}' has no terrain: nothing is sensed, so "
                    f"LEARNED and GUARDED fault at their second step",
                )
            )
        if entry.length_m is not None and entry.length_m > sc.length_m + 1e-9:
            diags.append(
                doc.diagnostic(
                    ("scenarios", i, "length_m"),
                    "campaign-scenario",
                    f"length_m {entry.length_m} is longer than the scenario's "
                    f"{sc.length_m} m course",
                )
            )
        scenarios.append(sc)
        sources.append(src)
    product_path: Path | None = None
    if c.product is not None and not diags:
        given = c.product.path or c.product.fit
        assert given is not None
        product_path = Path(given) if Path(given).is_absolute() else path.parent / given
        want_dir = c.product.fit is not None
        if not (product_path.is_dir() if want_dir else product_path.is_file()):
            key = "fit" if want_dir else "path"
            diags.append(
                doc.diagnostic(
                    ("product", key),
                    "campaign-product",
                    f"{key} '{given}' is not a {'dataset directory' if want_dir else 'file'} "
                    f"(relative paths are taken from the campaign's folder)",
                )
            )
    if diags:
        raise InputError(diags)
    try:
        raw = read_regular(path, DEFAULT_LIMITS.max_bytes)
    except FileDoorError as exc:
        raise InputError([Diagnostic(str(path), 1, 1, "file-unreadable", exc.message)]) from None
    return LoadedSelectorCampaign(
        c, tuple(scenarios), tuple(sources), product_path, path, hashlib.sha256(raw).hexdigest()
    )


def _scenario_dir() -> Path:
    from rstar_exec.sim import scenario as scenario_module

    return Path(scenario_module.__file__).with_name("scenarios")


def noise_seed(run_seed: int, stream: int) -> int:
    """Return the seed of one noise stream (0: occlusion, 1: DEM noise) of a run's seed."""
    return int.from_bytes(hashlib.sha256(f"{run_seed}:{stream}".encode()).digest()[:4], "big") % (
        2**32
    )


def variant_data(raw: dict, course_m: float, cell: NoiseCell, seed: int) -> dict:
    """Return a scenario's YAML data cut to ``course_m`` with ``cell``'s sense noise."""
    data = dict(raw)
    data["length_m"] = float(course_m)
    terrain = dict(data.get("terrain") or {})
    terrain["imu_noise_rad"] = cell.imu_noise_rad
    terrain["occlusion"] = {
        "kind": cell.occlusion.kind,
        "fraction": cell.occlusion.fraction,
        "seed": noise_seed(seed, 0),
    }
    terrain["dem_noise"] = {
        "sigma_m": cell.dem_sigma_m,
        "drop_probability": cell.drop_probability,
        "seed": noise_seed(seed, 1),
    }
    data["terrain"] = terrain
    return data
