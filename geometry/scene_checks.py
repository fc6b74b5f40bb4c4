"""Checks that a valid scene can be used: boxes a grasp can hold, poses the arm can reach,
boxes that fit where they are meant to stand.

A scene file can be well formed and still doom every plan: a box wider than the gripper's
opening on every side the grasp types close on, a pose beyond the arm's reach, a box too tall
for the gap under a shelf. The planner would search until its time limit and say "no plan";
these checks say why at once. Each finding is a `SceneWarning` naming the box or pose and its
key path in the scene file (`boxes.NAME`, `poses.NAME`); the CLI prints them as warnings with
file:line:col, or as errors with `--strict`.

- holdable: some grasp type's closing side is at most `MAX_GRASP_WIDTH` (and the box is tall
  enough for the fingers), with the box at yaw 0 or a quarter turn;
- standing: the box, put at the pose, cuts into no surface (shelf, plate) of the scene;
- reach: for a box that can stand at the pose, some grasp type it allows has an IK solution
  for its nominal grasp (hand only, no collision): one PyBullet client with the arm alone, a
  few ms per IK.

`never_feasible` asks the same of one pick (a box, a pose, a grasp type): can it succeed in any
state? Neither the gripper's opening nor inverse kinematics depends on where the other boxes
stand, so a pick that fails them fails everywhere; the TAMP search uses it to drop such steps
before it plans (`afp_pddl.tamp.screen`). `never_placeable` asks it of a place: the box is
put down with the grasp its pick chose, fixed to the box, so the question is whether any grasp
of the type that a pick at one of the box's poses can take has an IK solution at the target.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from geometry.actions import FailureReason, too_wide
from geometry.bullet import c_output_silenced, p
from geometry.grasp_types import GRASP_ORDER, GraspType
from geometry.grasps import grasp_candidates, graspable, nominal_grasp
from geometry.robot import MAX_GRASP_WIDTH, MAX_REACH, SHOULDER, Panda
from geometry.scene import Box, NamedPose, Pose, Scene
from geometry.scene_file import validate_placements

IK_RESTARTS = 4  # per grasp type: enough for the poses the planner reaches (see `reachable`)

SCREEN_CANDIDATES = 4
"""Grasp candidates that `never_feasible` tries (the nominal grasp, its flip, then random ones,
as the verifier orders them), each with `SCREEN_RESTARTS` IK restarts: one candidate more than
a pick's check tries before it gives up on a step whose first candidates have no IK solution
(`geometry.actions.check_pick`, `max_no_ik`), and three more than a place's check (one IK call
with the held grasp), with as many restarts per call."""
SCREEN_RESTARTS = 8


@dataclass(frozen=True)
class SceneWarning:
    """A box or pose that no plan can use as it stands, and why."""

    kind: str      # "unholdable", "cannot_stand" or "out_of_reach"
    key: str       # its key path in the scene file: boxes.NAME or poses.NAME
    message: str
    box: str | None = None  # the box concerned, for "unholdable" and "cannot_stand"

    def __str__(self) -> str:
        return self.message


def _size(box: Box) -> str:
    return " x ".join(f"{v:g}" for v in box.size) + " m"


def holdable(box: Box, grasp_types: Sequence[GraspType] = GRASP_ORDER) -> bool:
    """Whether some grasp type of `grasp_types` can hold `box` (at yaw 0 or a quarter turn)."""
    return any(graspable(box, Pose(0.0, 0.0, 0.0, yaw), g)
               for yaw in (0.0, math.pi / 2) for g in grasp_types)


def unholdable_boxes(scene: Scene, grasp_types: Sequence[GraspType] = GRASP_ORDER
                     ) -> list[SceneWarning]:
    out = []
    for b in scene.boxes:
        if holdable(b, grasp_types):
            continue
        if min(b.size[0], b.size[1]) > MAX_GRASP_WIDTH:
            why = (f"both of its horizontal sides are wider than the gripper's opening "
                   f"({MAX_GRASP_WIDTH:g} m), and every grasp type closes on one of them")
        else:
            why = "it is too low for the fingers of the grasp types allowed"
        out.append(SceneWarning("unholdable", f"boxes.{b.name}",
                                f"no grasp type can hold box {b.name!r} ({_size(b)}): {why}",
                                b.name))
    return out


def cannot_stand(scene: Scene) -> list[SceneWarning]:
    """Per pose: the boxes that would cut into a surface if they stood there."""
    out = []
    for np_ in scene.poses:
        base = scene.surface(np_.surface)
        for b in scene.boxes:
            problems = [p for p in validate_placements(
                scene.with_placements({b.name: scene.resolve(np_, b)}))
                if p.kind == "surface_overlap"]
            if not problems:
                continue
            s = scene.surface(problems[0].other or "")
            gap = s.bottom - base.top
            why = (f"the gap under surface {s.name!r} is {gap:.3g} m and the box is "
                   f"{b.size[2]:g} m tall" if 0 < gap < b.size[2] and s.bottom > base.top
                   else problems[0].message)
            out.append(SceneWarning("cannot_stand", f"poses.{np_.name}",
                                    f"box {b.name!r} cannot stand at pose {np_.name!r}: {why}",
                                    b.name))
    return out


def out_of_reach(scene: Scene, grasp_types: Sequence[GraspType] = GRASP_ORDER,
                 misfits: list[SceneWarning] | None = None) -> list[SceneWarning]:
    """Poses where no box that can stand there has an IK solution for any grasp type
    (`misfits`: what `cannot_stand` found, when it was already computed)."""
    bad_fit = {(w.key, w.box) for w in (cannot_stand(scene) if misfits is None else misfits)}
    out = []
    with c_output_silenced():
        client = p.connect(p.DIRECT)
    try:
        robot = Panda(client)  # the arm alone: IK needs no scene
        for np_ in scene.poses:
            boxes = [b for b in scene.boxes if holdable(b, grasp_types)
                     and (f"poses.{np_.name}", b.name) not in bad_fit]
            if not boxes or any(reachable(robot, scene, np_, b, grasp_types) for b in boxes):
                continue
            pose = scene.resolve(np_, boxes[0])
            d = float(np.linalg.norm(np.array(pose.position) - SHOULDER))
            far = (f", {d:.3g} m from the shoulder (reach {MAX_REACH:g} m)" if d > MAX_REACH
                   else "")
            out.append(SceneWarning(
                "out_of_reach", f"poses.{np_.name}",
                f"pose {np_.name!r} at ({np_.x:g}, {np_.y:g}) on {np_.surface!r} is out of the "
                f"arm's reach{far}: no grasp type has an inverse-kinematics solution there for "
                f"{', '.join(b.name for b in boxes)}"))
    finally:
        p.disconnect(client)
    return out


def reachable(robot: Panda, scene: Scene, np_: NamedPose, box: Box,
              grasp_types: Sequence[GraspType] = GRASP_ORDER) -> bool:
    """Whether the hand reaches the nominal grasp of some grasp type of `box` at `np_`."""
    pose = scene.resolve(np_, box)
    rng = np.random.default_rng(0)
    for g in grasp_types:
        if not graspable(box, pose, g):
            continue
        pos, quat = nominal_grasp(box, pose, g).hand_pose(pose)
        if robot.ik(pos, quat, rng, restarts=IK_RESTARTS) is not None:
            return True
    return False


def never_feasible(robot: Panda, box: Box, pose: Pose, grasp_type: GraspType
                   ) -> tuple[FailureReason, str] | None:
    """Why no pick of `box` standing at `pose` with `grasp_type`, and no place of it there with
    a grasp of that type, can succeed in any state; None if one may. `robot`: an arm alone in
    its own client (IK ignores everything else).

    `not_graspable`: the side the grasp type closes on is wider than the opening (exact).
    `no_ik`: none of `SCREEN_CANDIDATES` grasp candidates has an IK solution at its hand pose
    (the first candidates of the verifier's own order, with at least its effort: see
    `SCREEN_CANDIDATES`). The random candidates are drawn here, not by the verifier, so at the
    very edge of reach (some offsets of a grasp reach, others not) the verifier might find one
    that these miss; for a pose out of reach the two agree. The draws are seeded, so the
    answer is reproducible."""
    grasp_type = GraspType(grasp_type)
    if not graspable(box, pose, grasp_type):
        return FailureReason.NOT_GRASPABLE, too_wide(box, pose, grasp_type)
    rng = np.random.default_rng(0)
    for g in grasp_candidates(box, pose, grasp_type, rng, SCREEN_CANDIDATES):
        pos, quat = g.hand_pose(pose)
        if robot.ik(pos, quat, rng, restarts=SCREEN_RESTARTS) is not None:
            return None
    d = float(np.linalg.norm(np.asarray(pose.position) - SHOULDER))
    return (FailureReason.NO_IK,
            f"no IK solution for the {grasp_type.value} grasp, {d:.3g} m from the shoulder")


def never_placeable(robot: Panda, box: Box, target: Pose, grasp_type: GraspType,
                    pick_poses: Sequence[Pose]) -> tuple[FailureReason, str] | None:
    """Why no place of `box` at `target` while held with a grasp of `grasp_type` can succeed
    in any state; None if one may. A place holds the box with the grasp of its pick, so the
    grasps asked are those of `never_feasible`'s candidates at each of `pick_poses` (where
    the box may stand to be picked), carried to `target`: `no_ik` if none that a pick can take
    (an IK solution where it was picked) has one at the target. The answer is None when no
    pick can take any of them (then no place follows such a pick, and the picks are the ones
    to drop)."""
    grasp_type = GraspType(grasp_type)
    rng = np.random.default_rng(0)
    held = False
    for q in dict.fromkeys(pick_poses):
        for g in grasp_candidates(box, q, grasp_type, rng, SCREEN_CANDIDATES):
            pos, quat = g.hand_pose(q)  # a grasp that a pick there can take
            if robot.ik(pos, quat, rng, restarts=SCREEN_RESTARTS) is None:
                continue
            held = True
            pos, quat = g.hand_pose(target)
            if robot.ik(pos, quat, rng, restarts=SCREEN_RESTARTS) is not None:
                return None
    if not held:
        return None
    d = float(np.linalg.norm(np.asarray(target.position) - SHOULDER))
    return (FailureReason.NO_IK,
            f"no IK solution to place it with a {grasp_type.value} grasp, {d:.3g} m from the "
            "shoulder")


def scene_warnings(scene: Scene, grasp_types: Sequence[GraspType] = GRASP_ORDER, *,
                   reach: bool = True) -> list[SceneWarning]:
    """Every finding of the three checks, boxes first, then poses in file order."""
    misfits = cannot_stand(scene)
    found = unholdable_boxes(scene, grasp_types) + misfits
    if reach and scene.poses:
        found += out_of_reach(scene, grasp_types, misfits)
    order = {f"poses.{p.name}": i for i, p in enumerate(scene.poses)}
    return sorted(found, key=lambda w: (w.key.startswith("poses."), order.get(w.key, 0)))
