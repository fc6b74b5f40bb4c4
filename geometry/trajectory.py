"""Trajectories of verified plans: JSON export, and an independent collision re-check.

JSON layout (`to_json`):

    {"format": "afp-pddl-trajectory/1", "joint_names": [...7 names...], "ok": true,
     "steps": [{"index": 0, "kind": "pick", "box": "b1", "grasp": "top_x",
                "pose": {"x":..,"y":..,"z":..,"yaw":..},
                "segments": [{"name": "transit", "holding": null, "box_T_hand": null,
                              "q": [[7 floats], ...]}, ...]}, ...]}

`box_T_hand` (4x4, row-major nested lists) is the hand frame in the held box's frame.

`recheck` replays a trajectory in a *fresh* World with its own, deliberately different collision
test: pairwise `getClosestPoints` queries (the planner uses one broad-phase
`performCollisionDetection` pass and Bullet's filters), its own list of excluded self-collision
pairs, its own discretisation (no state further than `resolution` = (metres, radians) from the
last checked one: every joint at most 1 degree, every link origin, the hand frame and every
corner of the held box at most 1 cm), and the held box placed from forward kinematics and the
segment's grasp. It also checks that a box is picked where it stands, released at the plan's
target pose, and that consecutive segments join.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from geometry.actions import Segment
from geometry.grasp_types import ActionKind, GraspType
from geometry.grasps import Grasp, invert, pose_matrix
from geometry.robot import JOINT_NAMES, TCP_LINK, p, quat_angle
from geometry.scene import Pose, Scene
from geometry.world import COLLISION_TOL, World, box_corners

FORMAT = "afp-pddl-trajectory/1"
_NO_SHAPE = {7, 11}     # panda_link8 and panda_grasptarget carry no collision shape
_ADJACENT = {(-1, 0), (0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 8), (8, 9), (8, 10)}
_HAND_PARTS = {8, 9, 10}
POSE_MATCH = 0.002

if TYPE_CHECKING:
    from geometry.verify import VerifyResult


def _segment_json(seg: Segment) -> dict:
    """JSON-able dict of one segment: its path and, while holding, the grasp."""
    grasp = seg.grasp if seg.holding else None
    if seg.holding:
        assert grasp is not None
    return {
        "name": seg.name, "holding": seg.holding,
        "box_T_hand": grasp.box_T_hand.tolist() if grasp is not None else None,
        "grasp_type": grasp.type.value if grasp is not None else None,
        "q": [list(map(float, q)) for q in seg.path],
    }


def to_json(result: VerifyResult) -> dict:
    """JSON-able dict of a VerifyResult's trajectory (feasible steps only)."""
    out_steps = []
    for i, sr in enumerate(result.step_results):
        if not sr.result.feasible:
            break
        st = sr.step
        out_steps.append({
            "index": i, "kind": ActionKind(st.kind).value, "box": st.box,
            "grasp": GraspType(st.grasp).value,
            "pose": {"x": st.pose.x, "y": st.pose.y, "z": st.pose.z, "yaw": st.pose.yaw},
            "segments": [_segment_json(seg) for seg in sr.result.segments],
        })
    return {"format": FORMAT, "joint_names": list(JOINT_NAMES), "ok": bool(result.ok),
            "failed_step": result.failed_step, "reason": result.reason, "steps": out_steps}


def save_json(path: str | Path, result: VerifyResult) -> None:
    Path(path).write_text(json.dumps(to_json(result), indent=1), encoding="utf-8")


def segments_from_json(data: dict) -> list[list[Segment]]:
    out = []
    for st in data["steps"]:
        segs = []
        for s in st["segments"]:
            g = None
            if s["holding"]:
                g = Grasp(GraspType(s["grasp_type"]), np.array(s["box_T_hand"], float))
            segs.append(Segment(s["name"], [np.array(q, float) for q in s["q"]], s["holding"], g))
        out.append(segs)
    return out


@dataclass(frozen=True)
class RecheckIssue:
    """The first problem found: where (step, segment, state index) and what."""

    step: int
    segment: str
    index: int
    kind: str            # collision | pick_mismatch | release_mismatch | discontinuity | plan
    detail: str
    a: str | None = None
    b: str | None = None
    distance: float | None = None


class _PairwiseChecker:
    """Collision by explicit pairwise closest-point queries, independent of World.collision."""

    def __init__(self, world: World, tolerance: float):
        self.w = world
        self.tol = tolerance
        self.links = [-1, *[i for i in range(11) if i not in _NO_SHAPE]]

    def _first(self, pts, skip=None):
        for cp in pts:
            if cp[8] < -self.tol and (skip is None or not skip(cp)):
                return cp
        return None

    def collision(self) -> tuple[str, str, float] | None:
        w, c, rb = self.w, self.w.client, self.w.robot.body
        names = w.body_names()
        held_body = w.held.body if w.held is not None else None
        obstacles = [b for b in names if b not in (rb, held_body)]
        for ob in obstacles:
            pts = p.getClosestPoints(rb, ob, 0.0, physicsClientId=c)
            skip = (lambda cp: cp[3] == -1) if ob == w.table_body else None
            cp = self._first(pts, skip)
            if cp is not None:
                return (w._part(rb, cp[3]), names[ob], float(cp[8]))
        pts = p.getClosestPoints(rb, rb, 0.0, physicsClientId=c)
        for cp in pts:
            a, b = cp[3], cp[4]
            if a == b or a in _NO_SHAPE or b in _NO_SHAPE:
                continue
            if (min(a, b), max(a, b)) in _ADJACENT:
                continue
            if cp[8] < -self.tol:
                return (w._part(rb, a), w._part(rb, b), float(cp[8]))
        if held_body is not None:
            hn = names[held_body]
            for ob in obstacles:
                cp = self._first(p.getClosestPoints(held_body, ob, 0.0, physicsClientId=c))
                if cp is not None:
                    return (hn, names[ob], float(cp[8]))
            cp = self._first(p.getClosestPoints(held_body, rb, 0.0, physicsClientId=c),
                             lambda cp: cp[4] in _HAND_PARTS)
            if cp is not None:
                return (hn, w._part(rb, cp[4]), float(cp[8]))
        return None


def _points(world: World, q) -> np.ndarray:
    """Link origins, the hand frame and the held box's corners at q (world frame)."""
    world.set_q(q)
    c, rb = world.client, world.robot.body
    states = p.getLinkStates(rb, list(range(TCP_LINK + 1)), computeForwardKinematics=True,
                             physicsClientId=c)
    pts = [s[4] for s in states]
    if world.held is not None:  # the box as the hand holds it (no upright assumption)
        pos, quat = world.robot.tcp_pose()
        T = pose_matrix(pos, quat) @ world.held.hand_T_box
        local = box_corners(world.held.box, Pose(0.0, 0.0, 0.0))
        pts.extend(local @ T[:3, :3].T + T[:3, 3])
    return np.array(pts)


def _dense(world: World, qa, qb, res_m: float, res_rad: float) -> list[np.ndarray]:
    """States from qa (excluded) to qb (included) satisfying both resolutions."""
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    n = max(1, math.ceil(float(np.max(np.abs(qb - qa))) / res_rad))
    for _ in range(6):
        states = [qa + (qb - qa) * (k / n) for k in range(n + 1)]
        pts = [_points(world, s) for s in states]
        disp = max(float(np.max(np.linalg.norm(pts[k + 1] - pts[k], axis=1)))
                   for k in range(n))
        if disp <= res_m:
            return states[1:]
        n = math.ceil(n * disp / res_m) + 1
    return states[1:]


def _box_pose_from_hand(world: World, q, grasp: Grasp) -> Pose:
    world.set_q(q)
    pos, quat = world.robot.tcp_pose()
    T = pose_matrix(pos, quat) @ invert(grasp.box_T_hand)
    return Pose(float(T[0, 3]), float(T[1, 3]), float(T[2, 3]), math.atan2(T[1, 0], T[0, 0]))


def _same_pose(a: Pose, b: Pose) -> bool:
    d = np.linalg.norm(np.subtract(a.position, b.position))
    qa = [0, 0, math.sin(a.yaw / 2), math.cos(a.yaw / 2)]
    qb = [0, 0, math.sin(b.yaw / 2), math.cos(b.yaw / 2)]
    return bool(d <= POSE_MATCH) and quat_angle(qa, qb) <= math.radians(1.0)


RESOLUTION = (0.01, math.radians(1.0))


def recheck(scene: Scene, steps, trajectory, resolution=RESOLUTION, *,
            held: tuple[str, Grasp] | None = None,
            tolerance: float = COLLISION_TOL) -> RecheckIssue | None:
    """First problem of `trajectory` (VerifyResult, JSON dict, or per-step segment lists)
    replayed from `scene` (placements as at the start of the plan), else None."""
    if hasattr(trajectory, "segments") and hasattr(trajectory, "step_results"):
        per_step = trajectory.segments
    elif isinstance(trajectory, dict):
        per_step = segments_from_json(trajectory)
    else:
        per_step = trajectory
    res_m, res_rad = resolution
    with World(scene) as world:
        checker = _PairwiseChecker(world, tolerance)
        if held is not None:
            world.attach_new(scene.box(held[0]), held[1])
        prev_q = None
        for i, segs in enumerate(per_step):
            step = steps[i]
            for seg in segs:
                if not seg.path:
                    return RecheckIssue(i, seg.name, 0, "plan", "empty segment")
                if prev_q is not None and np.max(np.abs(seg.path[0] - prev_q)) > 1e-6:
                    return RecheckIssue(i, seg.name, 0, "discontinuity",
                                        "segment does not start where the last one ended")
                issue = _hold_change(world, i, step, seg)
                if issue is not None:
                    return issue
                states = [np.asarray(seg.path[0], float)]
                for k in range(len(seg.path) - 1):
                    states.extend(_dense(world, seg.path[k], seg.path[k + 1], res_m, res_rad))
                for k, q in enumerate(states):
                    world.set_q(q)
                    hit = checker.collision()
                    if hit is not None:
                        return RecheckIssue(i, seg.name, k, "collision",
                                            f"{hit[0]} with {hit[1]} ({-hit[2] * 1000:.1f} mm)",
                                            hit[0], hit[1], hit[2])
                prev_q = np.asarray(seg.path[-1], float)
    return None


def _hold_change(world: World, i: int, step, seg: Segment) -> RecheckIssue | None:
    """Attach or release at the start of a segment whose `holding` differs from the world's."""
    held_now = world.held.name if world.held is not None else None
    if seg.holding == held_now:
        return None
    if held_now is not None and seg.holding is None:       # release
        assert world.held is not None
        at = _box_pose_from_hand(world, seg.path[0], world.held.grasp)
        if step.kind != ActionKind.PLACE or step.box != held_now or not _same_pose(at,
                                                                                   step.pose):
            return RecheckIssue(i, seg.name, 0, "release_mismatch",
                                f"{held_now} released at {at}, plan says {step.pose}")
        world.detach(step.pose)
        return None
    if held_now is None:                                   # attach
        name = seg.holding
        assert name is not None and seg.grasp is not None
        if not world.has_box(name):
            return RecheckIssue(i, seg.name, 0, "plan", f"{name} is not standing anywhere")
        at = _box_pose_from_hand(world, seg.path[0], seg.grasp)
        stands = world.box_pose(name)
        if step.kind != ActionKind.PICK or step.box != name or not _same_pose(at, stands):
            return RecheckIssue(i, seg.name, 0, "pick_mismatch",
                                f"hand holds {name} at {at}, but it stands at {stands}")
        world.set_q(seg.path[0])
        world.attach(name, seg.grasp)
        return None
    return RecheckIssue(i, seg.name, 0, "plan", f"holding {held_now}, segment says {seg.holding}")

