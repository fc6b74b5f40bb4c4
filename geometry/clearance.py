"""How much room the hand has around a box, per grasp type: exact numbers beside the images.

Why: most false positives of a classifier that sees only the images and the box pose are
`grasp_collision` or `approach_collision`, typically a finger or the palm a few millimetres to a
few centimetres into a neighbouring box or shelf (bench/RESULTS.md has the counts). The views
are 3.1 cm a pixel, so the network has to guess such gaps; the scene model knows them exactly,
in about half a millisecond. These features are computed from the same inputs as the images (a
scene, a box, a pose), with no inverse kinematics and no motion planning: what the arm can reach
is still the classifier's to learn.

`hand_clearance(scene, box_name, pose)` gives, for each grasp type in `GRASP_ORDER`, at its
`nominal_grasp` (the deterministic middle candidate the checks try first), four signed
distances in metres from a model of the open Panda hand to the nearest solid other than the box
itself (the table, the support surfaces, every other placed box):

    fingers, palm, wrist      the hand at the grasp; negative = penetration
    approach                  the fingers and palm swept back along the approach axis to the
                              pre-grasp pose (the corridor the hand comes in through)

clipped to [`LOW`, `HIGH`]; a grasp type whose side does not fit between the fingers
(`graspable` is false) gets `LOW` in all four. The hand is modelled by cuboids in the hand frame
(two fingers, the palm, the wrist and flange; `geometry.robot`'s measured dimensions), and the
approach by the fingers and palm stretched back along the approach axis (a cuboid translated
along one of its axes sweeps a cuboid). Every nominal grasp has one hand axis vertical, so all
of these are upright cuboids with a yaw, like the solids of a scene, and each distance is the
separating-axis gap between two such cuboids (`separation`): exact for the penetration depth
and for gaps across a face, a lower bound across corners. Nothing is sampled, so a 1.5 cm shelf
is never missed. The model is symmetric under the hand's x -> -x and y -> -y, so mirroring a
scene (world y -> -y) swaps the `left` and `right` rows and changes nothing else
(`MIRROR_ORDER`), which lets mirror augmentation and mirror averaging permute the features.
"""

from __future__ import annotations

import numpy as np

from geometry.grasp_types import GRASP_ORDER, GraspType
from geometry.grasps import PREGRASP_DISTANCE, graspable, nominal_grasp
from geometry.robot import (
    FINGER_HALF_THICKNESS,
    FINGERTIP_BEYOND_TCP,
    PALM_BEHIND_TCP,
    PALM_HALF_THICKNESS,
)
from geometry.scene import Box, Pose, Scene, Surface

LOW, HIGH = -0.05, 0.10
"""Clip range (m): below LOW the hand is deep in something, above HIGH it is free."""
PARTS: tuple[str, ...] = ("fingers", "palm", "wrist", "approach")
N_PER_GRASP = len(PARTS)
N_CLEARANCE = len(GRASP_ORDER) * N_PER_GRASP
FEATURE_NAMES: tuple[str, ...] = tuple(f"{g.value} {p}" for g in GRASP_ORDER for p in PARTS)

_FINGER_INNER = 0.039      # inner face of an open finger, |y| (geometry.robot)
_FINGER_WIDTH = 0.020      # along y
_PALM_HALF_WIDTH = 0.095   # 0.19 m along y
_PALM_DEPTH = 0.070        # from PALM_BEHIND_TCP back to the flange
_WRIST_HALF = 0.045        # link7 / flange, ~0.05 m radius around the approach axis
_WRIST_LENGTH = 0.10


def _part(lo, hi) -> np.ndarray:
    """A hand-frame cuboid as (centre xyz, half sizes xyz)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return np.concatenate([(lo + hi) / 2, (hi - lo) / 2])


def _hand_parts() -> tuple[np.ndarray, np.ndarray]:
    """(K, 6) hand-frame cuboids and (K,) the feature each belongs to."""
    f, z0 = FINGER_HALF_THICKNESS, -PALM_BEHIND_TCP
    fingers = [((-f, s * _FINGER_INNER if s > 0 else -_FINGER_INNER - _FINGER_WIDTH, z0),
                (f, _FINGER_INNER + _FINGER_WIDTH if s > 0 else -_FINGER_INNER,
                 FINGERTIP_BEYOND_TCP)) for s in (1, -1)]
    palm = ((-PALM_HALF_THICKNESS, -_PALM_HALF_WIDTH, z0 - _PALM_DEPTH),
            (PALM_HALF_THICKNESS, _PALM_HALF_WIDTH, z0))
    wrist = ((-_WRIST_HALF, -_WRIST_HALF, z0 - _PALM_DEPTH - _WRIST_LENGTH),
             (_WRIST_HALF, _WRIST_HALF, z0 - _PALM_DEPTH))
    # the approach: fingers and palm swept back along z to the pre-grasp pose (still cuboids)
    swept = [((lo[0], lo[1], lo[2] - PREGRASP_DISTANCE), hi) for lo, hi in (*fingers, palm)]
    parts = [*fingers, palm, wrist, *swept]
    which = [0, 0, 1, 2, 3, 3, 3]
    return np.array([_part(lo, hi) for lo, hi in parts]), np.array(which)


_PARTS, _WHICH = _hand_parts()
_FIRST = np.flatnonzero(np.r_[True, _WHICH[1:] != _WHICH[:-1]])
"""Where each feature's run of cuboids starts in `_PARTS` (sorted by feature)."""
assert np.array_equal(_WHICH[_FIRST], np.arange(N_PER_GRASP)) and np.all(np.diff(_WHICH) >= 0)
MIRROR_ORDER: tuple[int, ...] = tuple(
    GRASP_ORDER.index({GraspType.LEFT: GraspType.RIGHT, GraspType.RIGHT: GraspType.LEFT}
                      .get(g, g)) * N_PER_GRASP + k
    for g in GRASP_ORDER for k in range(N_PER_GRASP))
"""Column order that turns the features of a scene into those of its mirror image (y -> -y)."""


def _solids(scene: Scene, skip: str | None) -> np.ndarray:
    """(O, 7): centre, half sizes and yaw of every solid but the box `skip`: the surfaces, then
    the placed boxes in `scene.placements` order."""
    return np.concatenate([_surface_rows(scene.all_surfaces()), _box_rows(scene, skip)])


def _surface_rows(surfaces: tuple[Surface, ...]) -> np.ndarray:
    """(S, 7): centre, half sizes and yaw of each surface."""
    rows = [(*s.center, *(0.5 * np.asarray(s.size)), s.yaw) for s in surfaces]
    return np.asarray(rows, dtype=float).reshape(-1, 7)


def _box_rows(scene: Scene, skip: str | None) -> np.ndarray:
    """(B, 7): centre, half sizes and yaw of every placed box but `skip`, in
    `scene.placements` order."""
    rows = [(*pose.position, *(0.5 * np.asarray(scene.box(n).size)), pose.yaw)
            for n, pose in scene.placements.items() if n != skip]
    return np.asarray(rows, dtype=float).reshape(-1, 7)


def upright(parts: np.ndarray, T: np.ndarray) -> np.ndarray:
    """(K, 7) world cuboids (centre, half sizes, yaw) of hand-frame cuboids `parts` (K, 6) at
    the hand pose T, which must have one axis vertical (every nominal grasp has: the hand z
    points down for top grasps, the hand x up or down for side grasps)."""
    R = T[:3, :3]
    k = int(np.argmax(np.abs(R[2])))
    if abs(abs(R[2, k]) - 1.0) > 1e-6:
        raise ValueError("the hand pose has no vertical axis")
    a, b = [i for i in range(3) if i != k]
    centre = parts[:, :3] @ R.T + T[:3, 3]
    half = parts[:, 3:][:, [a, b, k]]
    yaw = np.full(len(parts), np.arctan2(R[1, a], R[0, a]))
    return np.column_stack([centre, half, yaw])


def separation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(A, B) signed separation of upright cuboids a (A, 7) and b (B, 7): the Euclidean gap
    when they are apart (exact when the nearest features face each other across a face
    normal or across the vertical and one face normal, a lower bound near corners), minus the
    least push that separates them when they overlap (separating axis theorem)."""
    dx, dy, dz = (a[:, None, i] - b[None, :, i] for i in range(3))
    gap_z = np.abs(dz) - (a[:, None, 5] + b[None, :, 5])
    ca, sa = np.cos(a[:, 6])[:, None], np.sin(a[:, 6])[:, None]     # a's x axis
    cb, sb = np.cos(b[:, 6])[None, :], np.sin(b[:, 6])[None, :]
    hax, hay, hbx, hby = a[:, None, 3], a[:, None, 4], b[None, :, 3], b[None, :, 4]
    gaps = []
    for nx, ny in ((ca, sa), (-sa, ca), (cb, sb), (-sb, cb)):  # the four edge normals
        r_a = hax * np.abs(ca * nx + sa * ny) + hay * np.abs(-sa * nx + ca * ny)
        r_b = hbx * np.abs(cb * nx + sb * ny) + hby * np.abs(-sb * nx + cb * ny)
        gaps.append(np.abs(dx * nx + dy * ny) - r_a - r_b)
    gap_xy = np.maximum(np.maximum(gaps[0], gaps[1]), np.maximum(gaps[2], gaps[3]))
    both = (gap_z > 0) & (gap_xy > 0)
    return np.where(both, np.hypot(np.maximum(gap_z, 0), np.maximum(gap_xy, 0)),
                    np.maximum(gap_z, gap_xy))


def hand_clearance(scene: Scene, box_name: str, pose: Pose) -> np.ndarray:
    """float32 (N_CLEARANCE,): the four distances of `PARTS` per grasp type (`GRASP_ORDER`,
    type-major), for the box `box_name` at `pose` in `scene` (see the module docstring).

    Pick: `pose` is the box's placement in `scene`. Place: `scene` lacks the held box and
    `pose` is the target. Either way the box itself is no obstacle. Raises KeyError if the
    scene has no such box.
    """
    box = scene.box(box_name)
    out = np.full((len(GRASP_ORDER), N_PER_GRASP), LOW)
    rows, parts = [], []
    for gi, gt in enumerate(GRASP_ORDER):
        if graspable(box, pose, gt):
            rows.append(gi)
            parts.append(upright(_PARTS, nominal_grasp(box, pose, gt).hand_matrix(pose)))
    solids = _solids(scene, box_name)
    if rows and len(solids):
        gap = separation(np.concatenate(parts), solids).min(1).reshape(len(rows), -1)
        for k in range(N_PER_GRASP):
            out[rows, k] = gap[:, k == _WHICH].min(1)
    elif rows:
        out[rows] = HIGH
    return np.clip(out, LOW, HIGH).astype(np.float32).reshape(-1)


HandCache = dict[tuple[Box, Pose, tuple[Surface, ...]],
                 tuple[tuple[int, ...], np.ndarray, np.ndarray]]
"""Per (box, pose, the scene's surfaces): the grasp types that fit, the hand cuboids of their
nominal grasps and each cuboid's gap to the nearest surface, as `hand_clearances` keeps them
between calls."""

GapCache = dict[tuple[Box, Pose, Box, Pose], np.ndarray]
"""Per (box, pose, another box, its pose): the gap of each hand cuboid of the first box's
`HandCache` entry to the second box, as `hand_clearances` keeps them between calls."""


def hand_clearances(scene: Scene, items: list[tuple[str, Pose]],
                    hands: HandCache | None = None, gaps: GapCache | None = None
                    ) -> np.ndarray:
    """float32 (N, N_CLEARANCE): `hand_clearance(scene, box, pose)` of every (box, pose) item,
    equal to it value for value: each item's hand cuboids against the surfaces and against
    every placed box but its own. Neither the hand cuboids of a (box, pose) nor their gaps to
    the surfaces depend on where the boxes stand, and their gaps to one box depend only on
    that box's size and pose, so a caller that asks about the same box at the same pose in
    many states of one scene (a planner) passes a dict `hands` that keeps the first two and a
    dict `gaps` that keeps the gaps to each box; the gaps not kept come from one separation
    of all the hands that miss one against all the placed boxes."""
    out = np.full((len(items), len(GRASP_ORDER), N_PER_GRASP), LOW)
    surfaces = scene.all_surfaces()
    placed = [(n, scene.box(n), pose) for n, pose in scene.placements.items()]
    cuboids = [_hand_cuboids(scene.box(box), pose, surfaces, hands) for box, pose in items]
    # per item, the gaps of its hand cuboids to every other box: kept, or None until computed
    found: list[list[np.ndarray | None]] = []
    todo: dict[int, list[tuple[int, int, tuple]]] = {}  # item -> (slot, box column, key)
    for i, ((box, pose), (rows, _, _)) in enumerate(zip(items, cuboids, strict=True)):
        row: list[np.ndarray | None] = []
        if rows:
            mine = scene.box(box)
            for col, (name, other, where) in enumerate(placed):
                if name == box:  # the box itself is no obstacle
                    continue
                key = (mine, pose, other, where)
                hit = None if gaps is None else gaps.get(key)
                if hit is None:
                    todo.setdefault(i, []).append((len(row), col, key))
                row.append(hit)
        found.append(row)
    if todo:
        sep = separation(np.concatenate([cuboids[i][1] for i in todo]), _box_rows(scene, None))
        start = 0
        for i, missing in todo.items():
            n = len(cuboids[i][1])
            for slot, col, key in missing:
                gap = found[i][slot] = np.ascontiguousarray(sep[start:start + n, col])
                if gaps is not None:
                    if len(gaps) >= 65536:
                        gaps.clear()
                    gaps[key] = gap
            start += n
    for i, (row, (rows, _, to_surface)) in enumerate(zip(found, cuboids, strict=True)):
        if rows:
            near = np.minimum.reduce([to_surface, *row]) if row else to_surface  # type: ignore[arg-type]
            out[i, list(rows)] = np.minimum.reduceat(near.reshape(len(rows), -1), _FIRST, axis=1)
    return np.clip(out, LOW, HIGH).astype(np.float32).reshape(len(items), -1)


def _hand_cuboids(box: Box, pose: Pose, surfaces: tuple[Surface, ...], hands: HandCache | None
                  ) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """The grasp types (indices into `GRASP_ORDER`) that can take `box` at `pose`, the world
    cuboids of the hand at their nominal grasps (len(_PARTS) rows per type) and each cuboid's
    gap to the nearest of `surfaces`."""
    key = (box, pose, surfaces)
    hit = None if hands is None else hands.get(key)
    if hit is None:
        rows, parts = [], []
        for gi, gt in enumerate(GRASP_ORDER):
            if graspable(box, pose, gt):
                rows.append(gi)
                parts.append(upright(_PARTS, nominal_grasp(box, pose, gt).hand_matrix(pose)))
        cub = np.concatenate(parts) if parts else np.zeros((0, 7))
        solid = _surface_rows(surfaces)
        to_surface = (separation(cub, solid).min(1) if len(cub) and len(solid)
                      else np.full(len(cub), np.inf))
        hit = (tuple(rows), cub, to_surface)
        if hands is not None:
            if len(hands) >= 16384:
                hands.clear()
            hands[key] = hit
    return hit
