"""The scene model: the table, support surfaces, movable boxes and named poses.

This is plain data, shared by the world builder, the action checks, the depth views, the dataset
sampler and the PDDL bridge. Conventions (DESIGN.md): world frame with the robot base at the
origin on the table top (z = 0), x forward, y left, z up; metres and radians. Boxes stand upright
on a surface, so a box placement is a position of the box *centre* plus a yaw about z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from geometry.state import BoxState

Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class Pose:
    """Placement of a box: its centre (x, y, z) and yaw about the world z axis."""

    x: float
    y: float
    z: float
    yaw: float = 0.0

    @property
    def position(self) -> Vec3:
        return (self.x, self.y, self.z)


@dataclass(frozen=True)
class Surface:
    """A fixed slab (the table, a shelf, a tray, a plate): centre, full size and yaw."""

    name: str
    center: Vec3
    size: Vec3
    yaw: float = 0.0
    color: RGBA = (0.6, 0.5, 0.4, 1.0)

    @property
    def top(self) -> float:
        """Height of the upper face."""
        return self.center[2] + self.size[2] / 2.0

    @property
    def bottom(self) -> float:
        return self.center[2] - self.size[2] / 2.0

    def to_local(self, x: float, y: float) -> tuple[float, float]:
        """World (x, y) to the surface's own frame (origin at its centre, axes along its edges)."""
        dx, dy = x - self.center[0], y - self.center[1]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (c * dx + s * dy, -s * dx + c * dy)

    def to_world(self, u: float, v: float) -> tuple[float, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (self.center[0] + c * u - s * v, self.center[1] + s * u + c * v)


@dataclass(frozen=True)
class Box:
    """A movable box: full size (sx, sy, sz) in its own frame, and a display colour."""

    name: str
    size: Vec3
    color: RGBA = (0.8, 0.2, 0.2, 1.0)


@dataclass(frozen=True)
class NamedPose:
    """A place a box can stand: on `surface`, at world (x, y), with `yaw`.

    z is not stored: it follows from the surface top and the height of the box put there.
    """

    name: str
    surface: str
    x: float
    y: float
    yaw: float = 0.0


@dataclass(frozen=True)
class Scene:
    """The static model (table, surfaces, boxes, named poses) and where the boxes stand.

    `placements` maps a box name to where it stands now; a box that is absent from it is not in
    the world (for example the one the hand holds, which a `geometry.state.BoxState` tracks).
    """

    table: Surface
    surfaces: tuple[Surface, ...] = ()
    boxes: tuple[Box, ...] = ()
    poses: tuple[NamedPose, ...] = ()
    placements: dict[str, Pose] = field(default_factory=dict)
    source: str | None = None  # file the scene came from, for error messages

    def all_surfaces(self) -> tuple[Surface, ...]:
        return (self.table, *self.surfaces)

    def surface(self, name: str) -> Surface:
        for s in self.all_surfaces():
            if s.name == name:
                return s
        raise KeyError(f"no surface named {name!r}")

    def box(self, name: str) -> Box:
        for b in self.boxes:
            if b.name == name:
                return b
        raise KeyError(f"no box named {name!r}")

    def pose(self, name: str) -> NamedPose:
        for p in self.poses:
            if p.name == name:
                return p
        raise KeyError(f"no pose named {name!r}")

    def resolve(self, pose: str | NamedPose, box: str | Box) -> Pose:
        """The box-centre placement of `box` standing at the named `pose`."""
        np_ = self.pose(pose) if isinstance(pose, str) else pose
        b = self.box(box) if isinstance(box, str) else box
        top = self.surface(np_.surface).top
        return Pose(np_.x, np_.y, top + b.size[2] / 2.0, np_.yaw)

    def with_placements(self, placements: dict[str, Pose]) -> Scene:
        return replace(self, placements=dict(placements))

    def with_state(self, state: BoxState) -> Scene:
        """This scene showing `state`'s standing boxes (the held box is not placed)."""
        return replace(self, placements=state.placement_map())
