"""The terrain body of a PyBullet world: one heightfield, rebuilt when the geometry changes.

A world always holds exactly one terrain body beside the plane and the robot, so that a
state saved before any terrain existed restores afterwards (``restoreState`` refuses a
world with another number of bodies: measured, "expected 3 multibodies, got 2"). Without
terrain that body is a small placeholder box far below the plane; with terrain it is a
``GEOM_HEIGHTFIELD`` with ``GEOM_CONCAVE_INTERNAL_EDGE`` (wheels do not snag on triangle
edges), placed so world z equals the map's heights (PyBullet centres the shape in z on
(min + max) / 2). A new geometry removes the body and builds a new one:
``replaceHeightfieldIndex`` recomputes neither the z offset nor the bounding box
(bullet3 #4200, #4236). The robot is never rebuilt. While terrain is present the plane
sits 1 m below the lowest height, so leaving the map is a fall, not a walk on air.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from rstar_exec.sim.heightmap import HeightMap

PLACEHOLDER_Z = -100.0
PLANE_DROP_M = 1.0
TERRAIN_FRICTION = 1.0  # contact mu = mu_wheel x mu_ground: the physical mu sits on the robot
# collision group of static bodies in Bullet (btBroadphaseProxy::StaticFilter): rays with
# this mask see the ground and the terrain, never the robot's own links
STATIC_GROUP = 2


class TerrainSlot:
    """The one terrain body of a world (a placeholder until a height map is set)."""

    def __init__(self, p: Any, cid: int, ground: int) -> None:
        """Create the placeholder body (before the world's state is first saved)."""
        self._p, self._cid, self._ground = p, cid, ground
        self.digest: str | None = None
        self.hmap: HeightMap | None = None
        self._pose: tuple[float, float, float] = (0.0, 0.0, PLACEHOLDER_Z)
        self.body = self._placeholder()

    def _placeholder(self) -> int:
        p, c = self._p, self._cid
        box = p.createCollisionShape(p.GEOM_BOX, halfExtents=(0.1, 0.1, 0.1), physicsClientId=c)
        return p.createMultiBody(0, box, basePosition=self._pose, physicsClientId=c)

    def _heightfield(self, hmap: HeightMap) -> int:
        p, c = self._p, self._cid
        h = hmap.heights
        ny, nx = h.shape
        shape = p.createCollisionShape(
            p.GEOM_HEIGHTFIELD,
            meshScale=(hmap.resolution, hmap.resolution, 1.0),
            heightfieldData=np.ascontiguousarray(h, dtype=float).ravel().tolist(),
            numHeightfieldRows=nx,  # samples along x (pybullet-notes)
            numHeightfieldColumns=ny,
            flags=p.GEOM_CONCAVE_INTERNAL_EDGE,
            physicsClientId=c,
        )
        body = p.createMultiBody(0, shape, basePosition=self._pose, physicsClientId=c)
        p.changeDynamics(
            body,
            -1,
            lateralFriction=TERRAIN_FRICTION,
            restitution=0.0,
            rollingFriction=0.0,
            spinningFriction=0.0,
            physicsClientId=c,
        )
        return body

    def set(self, hmap: HeightMap | None) -> None:
        """Show ``hmap`` (None: no terrain, the plane at z = 0); re-poses after a restore."""
        p, c = self._p, self._cid
        digest = None if hmap is None else hmap.digest()
        if digest != self.digest:
            p.removeBody(self.body, physicsClientId=c)
            if hmap is None:
                self._pose = (0.0, 0.0, PLACEHOLDER_Z)
                self.body = self._placeholder()
            else:
                lo, hi = float(hmap.heights.min()), float(hmap.heights.max())
                self._pose = (
                    (hmap.x_min + hmap.x_max) / 2,
                    (hmap.y_min + hmap.y_max) / 2,
                    (lo + hi) / 2,
                )
                self.body = self._heightfield(hmap)
            self.digest, self.hmap = digest, hmap
        # restoreState puts every body back where it was saved: pose both again
        p.resetBasePositionAndOrientation(self.body, self._pose, (0, 0, 0, 1), physicsClientId=c)
        plane_z = 0.0 if hmap is None else float(hmap.heights.min()) - PLANE_DROP_M
        p.resetBasePositionAndOrientation(
            self._ground, (0, 0, plane_z), (0, 0, 0, 1), physicsClientId=c
        )

    def ground_bodies(self) -> tuple[int, ...]:
        """Return the bodies the robot can stand on."""
        return (self._ground,) if self.hmap is None else (self.body, self._ground)

    def height_under(self, x: float, y: float) -> float:
        """Return the ground height at (x, y): the map's, 0 on the plane, the plane off the map."""
        if self.hmap is None:
            return 0.0
        z = float(self.hmap.height_at(x, y))
        return z if np.isfinite(z) else float(self.hmap.heights.min()) - PLANE_DROP_M
