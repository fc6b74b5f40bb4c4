"""A pick or place judged by what no state and no arm posture changes: a test no state passes.

Whether a grasp is feasible depends on two kinds of facts. Some change with the arm's
posture, which depends on where the arm came from: a link of the arm against a shelf, the arm
against itself, a straight approach or retreat that leaves the reachable set from one branch
of inverse kinematics and not from another. Those are never taken as proof here; a plan that
comes from elsewhere may succeed (measured: a place that failed against the arm's own wrist
from every start tried from the home posture succeeded in a plan whose arm came from another
step). Others are fixed by the grasp itself: whether the hand pose has any IK solution, and
whether the hand and fingers at that pose go into the fixed scene (the hand pose is the grasp's,
whatever the posture) or, for a pick, into the step's own box. Other boxes only add obstacles.

`never_pickable_alone` asks these of the grasps that a pick of a box at a pose could take: the
nominal grasp, its flip and a grid over the whole candidate space, its corners included
(`geometry.grasps.grid_candidates`, 20 grasps), where the verifier draws six at random. If for
each of them the hand pose has no IK solution or the hand goes into a fixed solid (more than
`HAND_MARGIN` deep, beyond IK's error), no state makes the pick feasible.

A place holds its box with the grasp of its pick, fixed to the box; which grasps a pick can
take depends on where the box stood. `never_placeable_after` therefore asks the pair: after a
pick of the box at `pick_pose` with a grasp of the type (one the pick test above lets through),
can the hand put it down at the target: an IK solution there, the hand clear of the fixed
scene?

The `world` of both holds the fixed scene and no box; the step's box is added for the check
and taken out again.
"""

from __future__ import annotations

import numpy as np

from geometry.actions import FailureReason
from geometry.grasp_types import GraspType
from geometry.grasps import Grasp, grid_candidates
from geometry.scene import Box, Pose
from geometry.world import World

HAND_MARGIN = 0.002
"""How deep (m) the hand must go into a fixed solid to count as blocked: more than the 1 mm
that an IK solution's hand may be off its target pose, and the world's tolerance."""
IK_RESTARTS = 8

Why = tuple[FailureReason, str]


class _Judge:
    """The grasps of one check and the worst thing found against them."""

    def __init__(self) -> None:
        self.reason: FailureReason | None = None
        self.detail = ""

    def note(self, reason: FailureReason, detail: str) -> None:
        if self.reason is None or reason is FailureReason.GRASP_COLLISION:
            self.reason, self.detail = reason, detail

    def why(self) -> Why | None:
        if self.reason is None:
            return None
        return self.reason, f"for every grasp of the type, whatever else stands where: " \
                            f"{self.detail}"


def _takes(world: World, box: Box, pose: Pose, g: Grasp, rng, judge: _Judge) -> bool:
    """Whether a pick of `box` at `pose` (standing in `world`) may take grasp `g`: its hand
    pose has an IK solution at which the hand goes into nothing."""
    pos, quat = g.hand_pose(pose)
    q = world.robot.ik(pos, quat, rng, restarts=IK_RESTARTS)
    if q is None:
        judge.note(FailureReason.NO_IK, f"no IK solution for the {g.type.value} grasp of "
                                        f"{box.name}")
        return False
    hit = world.hand_contact(q, HAND_MARGIN)
    if hit is not None:
        judge.note(FailureReason.GRASP_COLLISION, f"at the grasp: {hit.a} with {hit.b}")
        return False
    return True


def _alone(world: World, box: Box, pose: Pose) -> None:
    if world.held is not None or world.placements():
        raise ValueError("an alone check needs a world without boxes")
    world.add_box(box, pose)


def never_pickable_alone(world: World, box: Box, pose: Pose, grasp_type: GraspType
                         ) -> Why | None:
    """Why no pick of `box` standing at `pose` with `grasp_type` can succeed in any state
    (see the module docstring), or None if one may."""
    judge, rng = _Judge(), np.random.default_rng(0)
    _alone(world, box, pose)
    try:
        for g in grid_candidates(box, pose, GraspType(grasp_type)):
            if _takes(world, box, pose, g, rng, judge):
                return None
    finally:
        world.remove_box(box.name)
    return judge.why()


def never_placeable_after(world: World, box: Box, pick_pose: Pose, target: Pose,
                          grasp_type: GraspType) -> Why | None:
    """Why no place of `box` at `target`, after a pick of it at `pick_pose` with a grasp of
    `grasp_type`, can succeed in any state; None if one may, or if no pick there may take any
    grasp of the type (then the pick is what fails)."""
    rng = np.random.default_rng(0)
    at_pick, judge = _Judge(), _Judge()
    held = []
    _alone(world, box, pick_pose)
    try:
        held = [g for g in grid_candidates(box, pick_pose, GraspType(grasp_type))
                if _takes(world, box, pick_pose, g, rng, at_pick)]
    finally:
        world.remove_box(box.name)
    for g in held:
        pos, quat = g.hand_pose(target)
        q = world.robot.ik(pos, quat, rng, restarts=IK_RESTARTS)
        if q is None:
            judge.note(FailureReason.NO_IK, f"no IK solution to place {box.name} "
                                            f"({g.type.value})")
            continue
        hit = world.hand_contact(q, HAND_MARGIN)
        if hit is None:
            return None
        judge.note(FailureReason.GRASP_COLLISION, f"at the place pose: {hit.a} with {hit.b}")
    return judge.why()
