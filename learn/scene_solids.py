"""Collision geometry of the scene sampler (2.5-D): boxes stand upright with a yaw only, so
every solid is a rotated rectangle in (x, y) times an interval in z, and two solids intersect iff
their footprints overlap (separating-axis test) and their z intervals overlap. Touching (a box
standing on its surface) is not an intersection. Also the robot's keep-out volumes (see
`learn.scene_sampler`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from geometry.scene import Box, Pose, Scene, Surface


@dataclass(frozen=True)
class Solid:
    """An upright, yawed cuboid: centre, full size, yaw. Used for collision tests only."""

    name: str
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0

    @property
    def z_range(self) -> tuple[float, float]:
        return (self.center[2] - self.size[2] / 2.0, self.center[2] + self.size[2] / 2.0)

    def corners_xy(self) -> np.ndarray:
        """The four footprint corners, (4, 2), counter-clockwise."""
        hx, hy = self.size[0] / 2.0, self.size[1] / 2.0
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.array(self.center[:2])


# Keep-out volumes of the robot (axis-aligned, yaw 0). See learn.scene_sampler's docstring.
BASE_KEEPOUT = Solid("robot_base", (-0.02, 0.0, 0.25), (0.40, 0.36, 0.50))
HOME_ARM_KEEPOUT = Solid("robot_home_arm", (0.12, 0.0, 0.75), (0.66, 0.34, 0.90))
ROBOT_KEEPOUT: tuple[Solid, ...] = (BASE_KEEPOUT, HOME_ARM_KEEPOUT)


# ---------------------------------------------------------------- collision geometry (2.5-D)

def _axes(corners: np.ndarray) -> np.ndarray:
    edges = np.roll(corners, -1, axis=0) - corners
    return np.stack([-edges[:, 1], edges[:, 0]], axis=1)[:2]  # rectangles: two axes suffice


def footprints_overlap(a: np.ndarray, b: np.ndarray, eps: float = 1e-9) -> bool:
    """Separating-axis test for two convex footprints (corner arrays); touching is not overlap."""
    for axis in np.concatenate([_axes(a), _axes(b)]):
        pa, pb = a @ axis, b @ axis
        scale = float(np.linalg.norm(axis)) or 1.0
        if pa.max() <= pb.min() + eps * scale or pb.max() <= pa.min() + eps * scale:
            return False
    return True


def solids_intersect(a: Solid, b: Solid, eps: float = 1e-9) -> bool:
    (alo, ahi), (blo, bhi) = a.z_range, b.z_range
    if ahi <= blo + eps or bhi <= alo + eps:
        return False
    return footprints_overlap(a.corners_xy(), b.corners_xy(), eps)


def surface_solid(s: Surface) -> Solid:
    return Solid(s.name, s.center, s.size, s.yaw)


def box_solid(box: Box, pose: Pose) -> Solid:
    return Solid(box.name, pose.position, box.size, pose.yaw)


def footprint_inside(inner: np.ndarray, surface: Surface, margin: float = 0.0) -> bool:
    """True when every corner of `inner` lies on `surface`'s top face, `margin` from its edges."""
    hx, hy = surface.size[0] / 2.0 - margin, surface.size[1] / 2.0 - margin
    for x, y in inner:
        u, v = surface.to_local(float(x), float(y))
        if abs(u) > hx or abs(v) > hy:
            return False
    return True


def scene_collisions(scene: Scene, keepout: tuple[Solid, ...] = ROBOT_KEEPOUT) -> list[str]:
    """Every intersecting pair among the placed boxes, the support surfaces (not the table, which
    everything stands on) and the robot keep-out volumes, as readable strings; [] if valid."""
    solids: list[tuple[str, Solid]] = [("surface", surface_solid(s)) for s in scene.surfaces]
    solids += [("box", box_solid(scene.box(n), p)) for n, p in scene.placements.items()]
    problems = []
    for i, (ka, a) in enumerate(solids):
        for kb, b in solids[i + 1:]:
            if solids_intersect(a, b):
                problems.append(f"{ka} {a.name} intersects {kb} {b.name}")
        for k in keepout:
            if solids_intersect(a, k):
                problems.append(f"{ka} {a.name} intersects {k.name}")
    table_top = scene.table.top
    for name, p in scene.placements.items():
        if p.z - scene.box(name).size[2] / 2.0 < table_top - 1e-9:
            problems.append(f"box {name} goes below the table top")
    return problems
