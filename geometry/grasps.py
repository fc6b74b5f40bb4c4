"""Grasps: where the hand is relative to a box, for each of the six grasp types.

A `Grasp` is the hand frame (see `geometry.robot`: panda_grasptarget, z = approach, y = finger
closing direction) expressed in the box frame, `box_T_hand` (4x4). The same grasp serves a pick
(hand = box pose * box_T_hand) and the later place (hand = target pose * box_T_hand).

Types, seen from the robot (x forward, y left, z up):

- `top_x` / `top_y`: from above (hand z = -world z), fingers closing along the box's horizontal
  axis closest to world x / world y.
- `front`: hand moving +x, onto the box face whose outward normal is closest to -x;
  `rear`: moving -x onto the face closest to +x; `left`: from +y (moving -y); `right`: from -y.
  The gripper is horizontal: the fingers close along the box's other horizontal axis.

A side is graspable when the box's extent along the closing axis is at most
`robot.MAX_GRASP_WIDTH` (0.07 m, the open fingers' inner gap of ~0.078 m minus ~4 mm per side).

Free parameters sampled by `grasp_candidates`: for top grasps the finger depth below the top face
and an offset along the face; for side grasps the height of the grasp point on the side and the
finger depth into the box. Each also has a discrete flip (hand rotated 180 degrees about its
approach axis), which matters only to the arm's joint limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from geometry.grasp_types import GraspType
from geometry.robot import (
    FINGER_HALF_THICKNESS,
    FINGERTIP_BEYOND_TCP,
    MAX_GRASP_WIDTH,
    p,
)
from geometry.scene import Box, Pose

PREGRASP_DISTANCE = 0.09
"""How far back along the approach axis the pre-grasp pose is (m)."""
DEPTH_RANGE = (0.008, 0.028)
"""Finger depth into the box past the face the hand comes through: palm clearance >= 7 mm."""
SIDE_CLEARANCE = 0.004
"""Vertical clearance between a finger and the support under the box (side grasps)."""
WRIST_CLEARANCE = 0.062
"""Preferred height of a side grasp above the support: link7 (r ~ 0.05 m around the approach
axis) and the palm then clear a support that extends behind the box, such as the table."""

_APPROACH_WORLD = {
    GraspType.TOP_X: np.array([0.0, 0.0, -1.0]),
    GraspType.TOP_Y: np.array([0.0, 0.0, -1.0]),
    GraspType.FRONT: np.array([1.0, 0.0, 0.0]),
    GraspType.REAR: np.array([-1.0, 0.0, 0.0]),
    GraspType.LEFT: np.array([0.0, -1.0, 0.0]),
    GraspType.RIGHT: np.array([0.0, 1.0, 0.0]),
}


# ---- transforms -------------------------------------------------------------------------------

def pose_matrix(pos, quat) -> np.ndarray:
    """4x4 homogeneous transform from a position and an (x, y, z, w) quaternion."""
    T = np.eye(4)
    T[:3, :3] = np.array(p.getMatrixFromQuaternion(list(quat))).reshape(3, 3)
    T[:3, 3] = pos
    return T


def matrix_quat(R: np.ndarray) -> np.ndarray:
    """(x, y, z, w) quaternion of a rotation matrix (Shepperd's method)."""
    m = R
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q: list[float] = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s,
                          (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    quat = np.array(q)
    return quat / np.linalg.norm(quat)


def matrix_pose(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return T[:3, 3].copy(), matrix_quat(T[:3, :3])


def box_matrix(pose: Pose) -> np.ndarray:
    """World transform of a box frame at `pose` (centre, yaw about z)."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = pose.position
    return T


def invert(T: np.ndarray) -> np.ndarray:
    Ti = np.eye(4)
    Ti[:3, :3] = T[:3, :3].T
    Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return Ti


# ---- grasps -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Grasp:
    """Hand frame in the box frame, and the grasp type it realises."""

    type: GraspType
    box_T_hand: np.ndarray = field(compare=False)
    params: tuple[float, ...] = ()   # (flip, p1, p2): for reading and de-duplication

    def hand_matrix(self, box_pose: Pose) -> np.ndarray:
        return box_matrix(box_pose) @ self.box_T_hand

    def hand_pose(self, box_pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        """World hand pose (pos, quat) when the box stands at `box_pose`."""
        return matrix_pose(self.hand_matrix(box_pose))

    def approach(self, box_pose: Pose) -> np.ndarray:
        """Unit world direction in which the hand moves onto the box (the hand's z axis)."""
        return self.hand_matrix(box_pose)[:3, 2].copy()

    def pregrasp_pose(self, box_pose: Pose,
                      distance: float = PREGRASP_DISTANCE) -> tuple[np.ndarray, np.ndarray]:
        T = self.hand_matrix(box_pose)
        return T[:3, 3] - distance * T[:3, 2], matrix_quat(T[:3, :3])

    def to_dict(self) -> dict:
        return {"type": self.type.value, "box_T_hand": self.box_T_hand.tolist()}


@dataclass(frozen=True)
class _Faces:
    """Box-frame geometry of one grasp type: approach axis (box frame), closing axis, extents."""

    approach: np.ndarray   # unit, box frame: direction the hand moves
    closing: np.ndarray    # unit, box frame: finger closing axis
    width: float           # box extent along closing
    depth_extent: float    # box extent along approach
    lateral: np.ndarray    # the third axis (box frame)
    lateral_extent: float


def _faces(box: Box, pose: Pose, grasp_type: GraspType) -> _Faces:
    sx, sy, sz = box.size
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    world_axes = {"x": np.array([c, s, 0.0]), "y": np.array([-s, c, 0.0])}
    box_axes = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0])}
    ext = {"x": sx, "y": sy}
    z = np.array([0.0, 0.0, 1.0])
    if grasp_type in (GraspType.TOP_X, GraspType.TOP_Y):
        want = np.array([1.0, 0.0, 0.0]) if grasp_type == GraspType.TOP_X else np.array(
            [0.0, 1.0, 0.0])
        a = max(("x", "y"), key=lambda k: abs(float(world_axes[k] @ want)))
        o = "y" if a == "x" else "x"
        return _Faces(-z, box_axes[a], ext[a], sz, box_axes[o], ext[o])
    d = _APPROACH_WORLD[grasp_type]
    a = max(("x", "y"), key=lambda k: abs(float(world_axes[k] @ d)))
    sign = 1.0 if float(world_axes[a] @ d) > 0 else -1.0
    o = "y" if a == "x" else "x"
    return _Faces(sign * box_axes[a], box_axes[o], ext[o], ext[a], z, sz)


def graspable(box: Box, pose: Pose, grasp_type: GraspType) -> bool:
    """Whether the box side that `grasp_type` uses fits between the open fingers."""
    f = _faces(box, pose, grasp_type)
    if f.width > MAX_GRASP_WIDTH:
        return False
    if grasp_type in (GraspType.TOP_X, GraspType.TOP_Y):
        return box.size[2] >= DEPTH_RANGE[0] + FINGERTIP_BEYOND_TCP
    return box.size[2] >= 2 * FINGER_HALF_THICKNESS


def _param_ranges(box: Box, f: _Faces, grasp_type: GraspType):
    """(depth range, lateral/height range) in box-frame metres for this type."""
    if grasp_type in (GraspType.TOP_X, GraspType.TOP_Y):
        # fingertips must stay above the support: depth + tip <= height - clearance
        dmax = min(DEPTH_RANGE[1], box.size[2] - FINGERTIP_BEYOND_TCP - 0.002)
        dmin = min(DEPTH_RANGE[0], dmax)
        half = max(0.0, f.lateral_extent / 2 - FINGER_HALF_THICKNESS - 0.004)
        return (dmin, dmax), (-min(half, 0.02), min(half, 0.02))
    dmax = min(DEPTH_RANGE[1], f.depth_extent)
    dmin = min(DEPTH_RANGE[0], dmax)
    half_h = box.size[2] / 2
    # height of the grasp point above the box centre; prefer keeping the palm off the support
    lo_pref = -half_h + WRIST_CLEARANCE
    lo_min = -half_h + FINGER_HALF_THICKNESS + SIDE_CLEARANCE
    hi = half_h - 0.01
    lo = lo_pref if lo_pref <= hi else min(max(lo_min, hi), hi)
    return (dmin, dmax), (lo, max(lo, hi))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for 3-vectors, the same floats as `np.cross`, which costs tens of microseconds
    per call in its axis handling (most of a nominal grasp's time)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _make(box: Box, f: _Faces, grasp_type: GraspType, flip: int, depth: float,
          offset: float) -> Grasp:
    zh = f.approach
    yh = f.closing * (1.0 if flip == 0 else -1.0)
    xh = _cross(yh, zh)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = xh, yh, zh
    if grasp_type in (GraspType.TOP_X, GraspType.TOP_Y):
        pos = np.array([0.0, 0.0, box.size[2] / 2 - depth]) + offset * f.lateral
    else:
        # entry face is at -approach * depth_extent/2; go `depth` past it; offset is height
        pos = f.approach * (-f.depth_extent / 2 + depth) + np.array([0.0, 0.0, offset])
    T[:3, 3] = pos
    return Grasp(grasp_type, T, (float(flip), float(depth), float(offset)))


def _preferred_flip(f: _Faces, pose: Pose, grasp_type: GraspType) -> int:
    """The flip whose hand orientation is nearer the Panda's natural wrist (home) pose."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    y_world = Rz @ f.closing
    if grasp_type in (GraspType.TOP_X, GraspType.TOP_Y):
        # at HOME_Q the hand y axis points along world -y (and x along +x)
        if abs(y_world[1]) > 1e-6:
            return 0 if y_world[1] < 0 else 1
        return 0 if y_world[0] <= 0 else 1
    # side grasps: hand x = y cross z; prefer hand x pointing down (wrist natural for the Panda)
    x_world = _cross(y_world, Rz @ f.approach)
    return 0 if x_world[2] <= 0 else 1


def nominal_grasp(box: Box, pose: Pose, grasp_type: GraspType) -> Grasp:
    """The deterministic middle candidate: mid depth, centred (top) or preferred height (side)."""
    f = _faces(box, pose, grasp_type)
    (dmin, dmax), (lo, hi) = _param_ranges(box, f, grasp_type)
    depth = 0.5 * (dmin + dmax)
    # the centre height: 0 for top grasps, else where the palm clears the support
    off = 0.0 if grasp_type in (GraspType.TOP_X, GraspType.TOP_Y) else min(max(0.0, lo), hi)
    return _make(box, f, grasp_type, _preferred_flip(f, pose, grasp_type), depth, off)


def grasp_candidates(box: Box, pose: Pose, grasp_type: GraspType, rng: np.random.Generator,
                     n: int = 8) -> list[Grasp]:
    """Up to `n` grasps of `grasp_type` for `box` at `pose`, nominal ones first.

    Order: the nominal grasp, the same with the other flip, then random (flip, depth, offset)
    draws from `rng`. Empty when the side is not graspable.
    """
    if n <= 0 or not graspable(box, pose, grasp_type):
        return []
    f = _faces(box, pose, grasp_type)
    (dmin, dmax), (lo, hi) = _param_ranges(box, f, grasp_type)
    nom = nominal_grasp(box, pose, grasp_type)
    flip0 = int(nom.params[0])
    out = [nom]
    if n > 1:
        out.append(_make(box, f, grasp_type, 1 - flip0, nom.params[1], nom.params[2]))
    while len(out) < n:
        flip = flip0 if rng.random() < 0.6 else 1 - flip0
        out.append(_make(box, f, grasp_type, flip, float(rng.uniform(dmin, dmax)),
                         float(rng.uniform(lo, hi))))
    return out


def grid_candidates(box: Box, pose: Pose, grasp_type: GraspType, steps: int = 3
                    ) -> list[Grasp]:
    """Grasps of `grasp_type` spread over its whole candidate space: the nominal grasp, its
    other flip, then for each flip a `steps` x `steps` grid of depths and offsets, the
    extremes included (without repeats). A check that finds none of them feasible has tried
    the corners and the middle of what the random draws of `grasp_candidates` sample."""
    if not graspable(box, pose, grasp_type):
        return []
    f = _faces(box, pose, grasp_type)
    (dmin, dmax), (lo, hi) = _param_ranges(box, f, grasp_type)
    nom = nominal_grasp(box, pose, grasp_type)
    flip0 = int(nom.params[0])
    out = [nom, _make(box, f, grasp_type, 1 - flip0, nom.params[1], nom.params[2])]
    seen = {g.params for g in out}
    for flip in (flip0, 1 - flip0):
        for depth in np.linspace(dmin, dmax, steps):
            for off in np.linspace(lo, hi, steps):
                g = _make(box, f, grasp_type, flip, float(depth), float(off))
                if g.params not in seen:
                    seen.add(g.params)
                    out.append(g)
    return out
