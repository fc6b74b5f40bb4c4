"""Cameras for pictures: framing fitted to a scene's extent, and projection of 3-D points.

A picture shows two views of the same moment: an oblique one from the front right, above the
table (the robot's base in the back left), and a top one looking straight down with the robot's
forward axis (+x) pointing up the image and its left (+y) to the left. Both are fitted to the
scene's extent, the box around every fixture but the table, every named pose, every box and the
robot's base and lower arm, with a margin: a scene in one corner of a large table fills the
picture instead of a tenth of it.

`Camera` keeps PyBullet's view and projection matrices (column-major, as
`computeViewMatrix` returns them) and projects world points to pixel coordinates with them, so
that labels drawn over an image land on what the renderer drew.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from geometry.scene import Scene

MARGIN = 0.06
"""Room (m) left around the scene's extent on every side."""

ROBOT_EXTENT = ((-0.12, -0.12, 0.0), (0.12, 0.12, 0.55))
"""The robot's base and lower arm (m): always in the picture, so a viewer sees where it is."""

OBLIQUE_DIRECTION = (1.5, -1.3, 1.1)
"""From the scene's centre towards the oblique camera: front right, above."""

OBLIQUE_FOV = 40.0
TOP_FOV = 20.0


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: PyBullet matrices (16 floats each, column-major) and an image size."""

    view: tuple[float, ...]
    proj: tuple[float, ...]
    width: int
    height: int

    def matrix(self) -> np.ndarray:
        """The 4x4 world-to-clip matrix."""
        v = np.asarray(self.view, float).reshape(4, 4).T
        p = np.asarray(self.proj, float).reshape(4, 4).T
        return p @ v

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (x right, y down; (N, 2)) of world points (N, 3), and which of
        them lie in front of the camera and inside the image."""
        pts = np.atleast_2d(np.asarray(points, float))
        hom = np.c_[pts, np.ones(len(pts))] @ self.matrix().T
        w = hom[:, 3]
        safe = np.where(np.abs(w) < 1e-12, 1e-12, w)
        ndc = hom[:, :3] / safe[:, None]
        px = np.c_[(ndc[:, 0] + 1.0) / 2.0 * self.width, (1.0 - ndc[:, 1]) / 2.0 * self.height]
        inside = (w > 0) & (px[:, 0] >= 0) & (px[:, 0] <= self.width) \
            & (px[:, 1] >= 0) & (px[:, 1] <= self.height)
        return px, inside


def _corners(center, size, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy, hz = (v / 2.0 for v in size)
    out = []
    for dx in (-hx, hx):
        for dy in (-hy, hy):
            for dz in (-hz, hz):
                out.append((center[0] + c * dx - s * dy, center[1] + s * dx + c * dy,
                            center[2] + dz))
    return np.asarray(out)


def scene_extent(scene: Scene, margin: float = MARGIN) -> tuple[np.ndarray, np.ndarray]:
    """The box (low, high corners) around the scene's fixtures (not the table), poses, boxes
    and the robot's base, grown by `margin`; the table's top is its floor."""
    pts = [np.asarray(ROBOT_EXTENT, float)]
    for s in scene.surfaces:
        pts.append(_corners(s.center, s.size, s.yaw))
    tallest = max((b.size[2] for b in scene.boxes), default=0.0)
    for np_ in scene.poses:
        top = scene.surface(np_.surface).top
        pts.append(np.array([[np_.x, np_.y, top], [np_.x, np_.y, top + tallest]]))
    for name, pose in scene.placements.items():
        pts.append(_corners(pose.position, scene.box(name).size, pose.yaw))
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0) - margin, allp.max(axis=0) + margin
    lo[2] = max(lo[2], scene.table.top)
    return lo, hi


def _basis(direction) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(towards the eye, right, up) unit vectors of a camera looking along -direction with
    world z up (or world x up when looking straight down)."""
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    world_up = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.999 else np.array([1.0, 0.0, 0.0])
    right = np.cross(world_up, d)
    right /= np.linalg.norm(right)
    up = np.cross(d, right)
    return d, right, up


def fit_camera(lo, hi, direction, fov_deg: float, width: int, height: int) -> Camera:
    """The camera looking at the box (lo, hi) from `direction`, as near as it can be with
    every corner of the box in the image."""
    import pybullet as p

    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    center = (lo + hi) / 2.0
    d, right, up = _basis(direction)
    tan_v = math.tan(math.radians(fov_deg) / 2.0)
    tan_h = tan_v * width / height
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])]) - center
    dist = max(float(np.max(np.abs(corners @ right) / tan_h + corners @ d)),
               float(np.max(np.abs(corners @ up) / tan_v + corners @ d)), 0.1)
    eye = center + dist * d
    view = p.computeViewMatrix(cameraEyePosition=eye.tolist(), cameraTargetPosition=center.tolist(),
                               cameraUpVector=up.tolist())
    radius = float(np.linalg.norm(hi - lo)) / 2.0
    near = max(0.02, dist - radius - 0.5)
    proj = p.computeProjectionMatrixFOV(fov=fov_deg, aspect=width / height, nearVal=near,
                                        farVal=dist + radius + 2.0)
    return Camera(tuple(view), tuple(proj), width, height)


def scene_cameras(scene: Scene, width: int, height: int) -> tuple[Camera, Camera]:
    """The oblique and the top camera of `scene`, each `width` x `height` pixels."""
    lo, hi = scene_extent(scene)
    oblique = fit_camera(lo, hi, OBLIQUE_DIRECTION, OBLIQUE_FOV, width, height)
    top = fit_camera(lo, hi, (0.0, 0.0, 1.0), TOP_FOV, width, height)
    return oblique, top
