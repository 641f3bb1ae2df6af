"""A scenario's optional ``terrain:`` section: shaped ground, the scanner and the IMU.

The section describes one height map over a rectangle around the traverse (x along the
commanded heading from ``x_min_m`` to ``x_max_m``, y from ``-half_width_m`` to
``+half_width_m``), sampled every ``resolution_m``, and the features composed onto it in
list order. Each feature may name a scenario surface (its friction applies to the cells
it covers). The composition itself is pure numpy in :mod:`rstar_exec.sim.heightmap`;
this module holds the frozen models and the located checks a file must pass.

Limits (why): at most ``MAX_CELLS`` grid samples (a PyBullet heightfield of that size
still steps at a usable speed), ``MAX_FEATURES`` features, composed heights within
``±MAX_HEIGHT_M``, and every feature clear of the start area (``x < START_CLEAR_M``,
where the robot stands when it is placed) and inside the rectangle.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr

from rstar_exec.diagnostics import Diagnostic

if TYPE_CHECKING:
    from rstar_exec.sim.heightmap import HeightMap
    from rstar_exec.sim.scenario import Scenario
    from rstar_exec.yamlio import Document

MAX_CELLS = 1_000_000
MAX_FEATURES = 200
MAX_HEIGHT_M = 2.0
MAX_ROCKS = 5_000
START_CLEAR_M = 0.8  # front wheel contact 0.46 m + radius 0.12 m + margin: the start is flat
DEFAULT_RESOLUTION_M = 0.04  # measured choice, docs/_incoming/terrain.md

Len = Annotated[float, Field(gt=0.0, le=100.0, allow_inf_nan=False)]
Pos = Annotated[float, Field(ge=-100.0, le=1000.0, allow_inf_nan=False)]
Lateral = Annotated[float, Field(ge=-50.0, le=50.0, allow_inf_nan=False)]
Height = Annotated[float, Field(ge=-MAX_HEIGHT_M, le=MAX_HEIGHT_M, allow_inf_nan=False)]
PosHeight = Annotated[float, Field(gt=0.0, le=MAX_HEIGHT_M, allow_inf_nan=False)]
SurfaceName = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_-]*$")]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class _Feature(_Strict):
    surface: SurfaceName | None = Field(default=None, description="scenario surface on top")


class Step(_Feature):
    """The ground rises (or drops, negative) by ``height_m`` at ``at_m`` and stays there."""

    kind: Literal["step"]
    at_m: Pos
    height_m: Height


class Box(_Feature):
    """A block on the ground: near edge at ``at_m``, centred on ``y_m``.

    An EUR pallet is 1.2 x 0.8 x 0.144 m (seed 000's training obstacle).
    """

    kind: Literal["box"]
    at_m: Pos
    y_m: Lateral = 0.0
    length_m: Len
    width_m: Len
    height_m: PosHeight


class Stairs(_Feature):
    """``count`` steps of ``rise_m`` (negative: down) every ``run_m`` from ``at_m``."""

    kind: Literal["stairs"]
    at_m: Pos
    count: Annotated[int, Field(ge=1, le=50)]
    rise_m: Annotated[float, Field(ge=-0.5, le=0.5, allow_inf_nan=False)]
    run_m: Annotated[float, Field(ge=0.05, le=5.0, allow_inf_nan=False)]


class Ramp(_Feature):
    """An inclined plane of ``angle_deg`` over ``length_m`` from ``at_m``; the top holds."""

    kind: Literal["ramp"]
    at_m: Pos
    length_m: Len
    angle_deg: Annotated[float, Field(ge=-35.0, le=35.0, allow_inf_nan=False)]


class SideSlope(_Feature):
    """A cross slope (left side up for positive ``angle_deg``) over ``length_m``.

    The tilt blends in and out linearly over ``transition_m`` at each end, so the ground
    has no cliff where the slope begins.
    """

    kind: Literal["side-slope"]
    at_m: Pos
    length_m: Len
    angle_deg: Annotated[float, Field(ge=-30.0, le=30.0, allow_inf_nan=False)]
    transition_m: Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False)] = 0.3


class Log(_Feature):
    """A cylinder of ``diameter_m`` lying across the path, axis at ``at_m``.

    ``length_m`` is its extent across (None: the whole width), centred on ``y_m``.
    """

    kind: Literal["log"]
    at_m: Pos
    diameter_m: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)]
    y_m: Lateral = 0.0
    length_m: Len | None = None


class Ditch(_Feature):
    """A trench across the whole width: ``width_m`` along x from ``at_m``, ``depth_m`` deep."""

    kind: Literal["ditch"]
    at_m: Pos
    width_m: Len
    depth_m: PosHeight


class Mound(_Feature):
    """A smooth (cosine) bump of ``height_m`` and ``radius_m`` centred on (``at_m``, ``y_m``)."""

    kind: Literal["mound"]
    at_m: Pos
    y_m: Lateral = 0.0
    radius_m: Len
    height_m: Height


class Rubble(_Feature):
    """Seeded half-ellipsoid rocks over ``length_m`` from ``at_m``, ``width_m`` across.

    ``density_per_m2`` rocks per square metre, diameters uniform in
    [``size_min_m``, ``size_max_m``], heights half the diameter; ``width_m`` None is the
    whole width.
    """

    kind: Literal["rubble"]
    at_m: Pos
    length_m: Len
    y_m: Lateral = 0.0
    width_m: Len | None = None
    density_per_m2: Annotated[float, Field(gt=0.0, le=100.0, allow_inf_nan=False)]
    size_min_m: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)]
    size_max_m: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)]
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0


class Dem(_Feature):
    """Heights from a file (``.npy`` or ``.csv``, rows along y, columns along x), added on.

    ``origin_x_m``/``origin_y_m`` place sample [0, 0]; samples are ``resolution_m`` apart.
    ``path`` is relative to the scenario file.
    """

    kind: Literal["dem"]
    path: Annotated[str, Field(min_length=1, max_length=512)]
    resolution_m: Annotated[float, Field(ge=0.005, le=10.0, allow_inf_nan=False)]
    origin_x_m: Pos
    origin_y_m: Lateral


Feature = Annotated[
    Step | Box | Stairs | Ramp | SideSlope | Log | Ditch | Mound | Rubble | Dem,
    Field(discriminator="kind"),
]


class ScannerSpec(_Strict):
    """A 3-D laser on the torso: rays on an azimuth x elevation grid (torso frame)."""

    mount_m: tuple[float, float, float] = Field(default=(0.47, 0.0, 0.10), strict=False)
    azimuth_half_deg: Annotated[float, Field(gt=0.0, le=90.0, allow_inf_nan=False)] = 50.0
    elevation_min_deg: Annotated[float, Field(ge=-89.0, le=0.0, allow_inf_nan=False)] = -75.0
    elevation_max_deg: Annotated[float, Field(ge=-89.0, le=0.0, allow_inf_nan=False)] = -18.0
    resolution_deg: Annotated[float, Field(ge=0.1, le=10.0, allow_inf_nan=False)] = 1.5
    range_m: Annotated[float, Field(gt=0.0, le=20.0, allow_inf_nan=False)] = 3.5
    rate_hz: Annotated[float, Field(ge=0.0, le=50.0, allow_inf_nan=False)] = 0.0
    """Scans per second inside a unit step; 0: one scan at the end of each step."""

    def ray_count(self) -> int:
        """Return the rays of one scan."""
        n_az = int(math.floor(2 * self.azimuth_half_deg / self.resolution_deg)) + 1
        n_el = (
            int(math.floor((self.elevation_max_deg - self.elevation_min_deg) / self.resolution_deg))
            + 1
        )
        return n_az * n_el


class OcclusionSpec(_Strict):
    """Synthetic occlusion on top of the real one (seed 001's experiments), seeded.

    ``far``: hide the ``fraction`` of DEM rows farthest ahead; ``random``: hide that
    fraction of cells at random; ``all``: the whole scan; ``none``: nothing.
    """

    kind: Literal["none", "far", "random", "all"] = "none"
    fraction: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.0
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0


class DemNoiseSpec(_Strict):
    """Sense noise on the DEM a unit step delivers, seeded (V&V of the selectors).

    ``sigma_m``: Gaussian height noise (1 sigma, metres) added to every visible cell;
    ``drop_probability``: the chance that a step's scan is lost, its DEM then arriving
    all-missing (every cell NaN); ``seed``: the stream of both, drawn per unit step.
    """

    sigma_m: Annotated[float, Field(ge=0.0, le=0.5, allow_inf_nan=False)] = 0.0
    drop_probability: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.0
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0


class TerrainSpec(_Strict):
    """The ``terrain:`` section of a scenario."""

    resolution_m: Annotated[float, Field(ge=0.02, le=0.05, allow_inf_nan=False)] = (
        DEFAULT_RESOLUTION_M
    )
    x_min_m: Annotated[float, Field(ge=-20.0, le=-1.0, allow_inf_nan=False)] = -1.5
    x_max_m: Annotated[float, Field(gt=START_CLEAR_M, le=1000.0, allow_inf_nan=False)]
    half_width_m: Annotated[float, Field(ge=1.0, le=50.0, allow_inf_nan=False)] = 1.5
    features: tuple[Feature, ...] = Field(default=(), max_length=MAX_FEATURES, strict=False)
    scanner: ScannerSpec = ScannerSpec()
    occlusion: OcclusionSpec = OcclusionSpec()
    imu_noise_rad: Annotated[float, Field(ge=0.0, le=0.2, allow_inf_nan=False)] = 0.0
    dem_noise: DemNoiseSpec = DemNoiseSpec()
    # the composed map, kept from validation so a dem file is read once, at the edge
    _cache: dict = PrivateAttr(default_factory=dict)

    def cache_height_map(self, hmap: HeightMap, base_dir: Path) -> None:
        """Keep the map composed at validation (and the directory dem paths are relative to)."""
        self._cache["map"] = hmap
        self._cache["base_dir"] = base_dir

    def height_map(self) -> HeightMap:
        """Return the composed height map (composed now if validation did not keep one)."""
        if "map" not in self._cache:
            from rstar_exec.sim.heightmap import compose

            self._cache["map"] = compose(self, self._cache.get("base_dir", Path.cwd()))
        return self._cache["map"]

    def shape(self) -> tuple[int, int]:
        """Return the grid's (ny, nx) sample counts."""
        nx = int(round((self.x_max_m - self.x_min_m) / self.resolution_m)) + 1
        ny = int(round(2 * self.half_width_m / self.resolution_m)) + 1
        return ny, nx


def feature_extent(f: BaseModel, spec: TerrainSpec) -> tuple[float, float, float, float] | None:
    """Return a feature's (x0, x1, y0, y1) footprint; None for a file's (known once read)."""
    hw = spec.half_width_m
    if isinstance(f, Step):
        return f.at_m, f.at_m, -hw, hw
    if isinstance(f, Box):
        return f.at_m, f.at_m + f.length_m, f.y_m - f.width_m / 2, f.y_m + f.width_m / 2
    if isinstance(f, Stairs):
        return f.at_m, f.at_m + (f.count - 1) * f.run_m, -hw, hw
    if isinstance(f, Ramp | SideSlope):
        return f.at_m, f.at_m + f.length_m, -hw, hw
    if isinstance(f, Log):
        r = f.diameter_m / 2
        half = hw if f.length_m is None else f.length_m / 2
        y = 0.0 if f.length_m is None else f.y_m
        return f.at_m - r, f.at_m + r, y - half, y + half
    if isinstance(f, Ditch):
        return f.at_m, f.at_m + f.width_m, -hw, hw
    if isinstance(f, Mound):
        return f.at_m - f.radius_m, f.at_m + f.radius_m, f.y_m - f.radius_m, f.y_m + f.radius_m
    if isinstance(f, Rubble):
        half = hw if f.width_m is None else f.width_m / 2
        y = 0.0 if f.width_m is None else f.y_m
        return f.at_m, f.at_m + f.length_m, y - half, y + half
    return None


def terrain_diagnostics(sc: Scenario, doc: Document) -> list[Diagnostic]:
    """Check a scenario's terrain section against itself and the scenario (located).

    Composes the height map (reading any ``dem`` file through the bounded reader), so a
    file that loads is one the plant can build.
    """
    spec = sc.terrain
    if spec is None:
        return []
    from rstar_exec.sim.heightmap import FeatureError, compose

    base = ("terrain",)
    diags: list[Diagnostic] = []
    ny, nx = spec.shape()
    if nx * ny > MAX_CELLS:
        diags.append(
            doc.diagnostic(
                (*base, "resolution_m"),
                "terrain-too-large",
                f"{nx} x {ny} = {nx * ny:,} grid samples exceed the cap of {MAX_CELLS:,}: "
                "coarsen resolution_m or shrink the rectangle",
            )
        )
    if spec.x_max_m < sc.length_m and sc.length_m <= 1000.0:
        diags.append(
            doc.diagnostic(
                (*base, "x_max_m"),
                "terrain-short",
                f"x_max_m {spec.x_max_m} ends before the traverse's length_m {sc.length_m}",
            )
        )
    for i, seg in enumerate(sc.segments):
        if seg.slope_deg != 0.0:
            diags.append(
                doc.diagnostic(
                    ("segments", i, "slope_deg"),
                    "terrain-slope-conflict",
                    "a scenario with terrain shapes its slopes as ramps: slope_deg must be 0",
                )
            )
    if spec.scanner.elevation_min_deg >= spec.scanner.elevation_max_deg:
        diags.append(
            doc.diagnostic(
                (*base, "scanner", "elevation_min_deg"),
                "terrain-scanner",
                "elevation_min_deg must be below elevation_max_deg",
            )
        )
    for i, f in enumerate(spec.features):
        loc = (*base, "features", i)
        if f.surface is not None and f.surface not in sc.surfaces:
            diags.append(
                doc.diagnostic(
                    (*loc, "surface"),
                    "scenario-unknown-surface",
                    f"unknown surface '{f.surface}' (known: {', '.join(sorted(sc.surfaces))})",
                )
            )
        if isinstance(f, Rubble):
            if f.size_min_m > f.size_max_m:
                diags.append(
                    doc.diagnostic(
                        (*loc, "size_min_m"),
                        "terrain-feature",
                        "size_min_m exceeds size_max_m",
                    )
                )
            ext = feature_extent(f, spec)
            assert ext is not None
            rocks = f.density_per_m2 * (ext[1] - ext[0]) * (ext[3] - ext[2])
            if rocks > MAX_ROCKS:
                diags.append(
                    doc.diagnostic(
                        (*loc, "density_per_m2"),
                        "terrain-feature",
                        f"{rocks:,.0f} rocks exceed the cap of {MAX_ROCKS:,}",
                    )
                )
        ext = feature_extent(f, spec)
        if ext is not None:
            diags.extend(_extent_diagnostics(ext, spec, doc, loc, f.kind))
    if diags:
        return diags
    base_dir = Path(doc.path).parent
    try:
        hmap = compose(spec, base_dir)
    except FeatureError as exc:
        where: tuple = (*base, "features", exc.index, *exc.field)
        return [doc.diagnostic(where, exc.rule, exc.message)]
    for i, f in enumerate(spec.features):
        if isinstance(f, Dem):
            ext = hmap.dem_extents[i]
            diags.extend(_extent_diagnostics(ext, spec, doc, (*base, "features", i), "dem"))
    worst = float(abs(hmap.heights).max()) if hmap.heights.size else 0.0
    if worst > MAX_HEIGHT_M:
        diags.append(
            doc.diagnostic(
                (*base, "features"),
                "terrain-height",
                f"composed heights reach {worst:.3f} m, beyond ±{MAX_HEIGHT_M} m",
            )
        )
    if not diags:
        spec.cache_height_map(hmap, base_dir)
    return diags


def _extent_diagnostics(
    ext: tuple[float, float, float, float],
    spec: TerrainSpec,
    doc: Document,
    loc: tuple,
    kind: str,
) -> list[Diagnostic]:
    x0, x1, y0, y1 = ext
    out = []
    if x0 < START_CLEAR_M:
        out.append(
            doc.diagnostic(
                loc,
                "terrain-outside",
                f"{kind} starts at x = {x0:.3f} m, inside the start area (x < {START_CLEAR_M} m)",
            )
        )
    if x1 > spec.x_max_m:
        out.append(
            doc.diagnostic(
                loc,
                "terrain-outside",
                f"{kind} reaches x = {x1:.3f} m, beyond x_max_m {spec.x_max_m}",
            )
        )
    tol = 1e-9
    if y0 < -spec.half_width_m - tol or y1 > spec.half_width_m + tol:
        out.append(
            doc.diagnostic(
                loc,
                "terrain-outside",
                f"{kind} spans y = [{y0:.3f}, {y1:.3f}] m, beyond ±{spec.half_width_m} m",
            )
        )
    return out
