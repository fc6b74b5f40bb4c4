"""Feasibility checks of one pick or one place, with the trajectory that realises it.

A pick of `box` with a grasp type, from arm configuration `q_start`:

1. not graspable (side wider than the opening) -> `not_graspable`;
2. for each grasp candidate of the type (nominal first, `n_candidates` in all):
   IK at the grasp pose (`no_ik`); arm, hand and fingers at the grasp against everything,
   the target box included, so a grasp that penetrates it or touches another object is
   `grasp_collision`; the straight approach from the pre-grasp pose (9 cm back along the
   approach axis) to the grasp, IK every 1 cm (`no_ik` if the line leaves the reachable set,
   `approach_collision` if it touches something); the box attached, a straight 3 cm lift
   (`approach_collision`); the transit from q_start to the pre-grasp (straight joint line or
   OMPL, `no_path`), at most `max_plans` planner calls sharing `budget` seconds of OMPL time.
3. The first candidate that passes everything wins. Otherwise the reason is the furthest stage
   any candidate reached (not_graspable < no_ik < grasp_collision < approach_collision <
   no_path), with the detail of that candidate (e.g. which objects touched).

A place of the held box at a target pose mirrors it: the hand at target pose * held grasp (IK,
`no_ik`); the arm and the held box there (`grasp_collision`, e.g. with the box already standing
there); the straight 3 cm descent with the box (`approach_collision`); the box released, the hand
retreats 9 cm back along the approach axis (`approach_collision`); the transfer from q_start to
the pre-place pose with the box attached (`no_path`). Up to `n_candidates` IK solutions (arm
configurations) are tried.

`check_action` is the check of one action on its own, as the oracle predictor and the dataset
labels ask it: a pick of a standing box, or a place with the nominal grasp of the grasp type at
the target (the grasp type names the side of the box, seen from the robot, where it is put
down), from a given arm configuration.

Pick trajectory: transit + approach + lift, ending lifted with the box held.
Place trajectory: transfer + descent + retreat, ending retreated with the hand empty.
Both checks leave the world's boxes as they found them (a temporary attach is undone).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from geometry.grasp_types import ActionKind, GraspType
from geometry.grasps import (
    PREGRASP_DISTANCE,
    Grasp,
    _faces,
    box_matrix,
    grasp_candidates,
    graspable,
    invert,
    nominal_grasp,
    pose_matrix,
)
from geometry.motion import (
    CHECKS_PER_SECOND,
    DEFAULT_BUDGET,
    DEFAULT_MOTION,
    MotionSettings,
    cartesian_path,
    plan_motion,
)
from geometry.robot import MAX_GRASP_WIDTH
from geometry.scene import Box, Pose
from geometry.world import Collision, World

LIFT = 0.03
"""Height of the straight lift after a grasp and of the descent before a release (m)."""

PLACE_CLEARANCE = 0.001
"""The box is released this high above its target pose (m): IK may leave the hand up to 1 mm
off, which must not push the box into its support; it then stands exactly at the target."""



class FailureReason(StrEnum):
    """Why an action is infeasible, in the order of the stages of a check (a later stage is a
    "further" failure). The values are the strings that outputs and dataset shards store."""

    NOT_GRASPABLE = "not_graspable"
    NO_IK = "no_ik"
    GRASP_COLLISION = "grasp_collision"
    APPROACH_COLLISION = "approach_collision"
    NO_PATH = "no_path"


REASONS = tuple(FailureReason)
_RANK = {r: i for i, r in enumerate(REASONS)}
_BLOCKED = frozenset({FailureReason.GRASP_COLLISION, FailureReason.APPROACH_COLLISION})


@dataclass
class Segment:
    """One piece of an action's trajectory, with what the hand holds during it."""

    name: str                     # transit, approach, lift | transfer, descend, retreat
    path: list[np.ndarray]
    holding: str | None = None    # name of the box held during the segment
    grasp: Grasp | None = None    # its grasp


@dataclass
class ActionResult:
    feasible: bool
    reason: FailureReason | None
    detail: str
    trajectory: list[np.ndarray] = field(default_factory=list)
    q_end: np.ndarray | None = None
    grasp: Grasp | None = None
    n_motion_calls: int = 0
    time: float = 0.0
    segments: list[Segment] = field(default_factory=list)
    collision: Collision | None = None
    n_candidates_tried: int = 0
    resume: LocalSearch | None = None
    """A check of the local parts only (`transit=False`): its candidate search, suspended at
    the candidate it returned, which the full check of the same step continues
    (`check_pick(..., resume=...)`) instead of repeating the local parts."""
    blocked: tuple[Collision, ...] = ()
    """A failed check: the collision of every arm configuration it tried and found blocked at
    the grasp or place pose or on the straight approach, lift, descent or retreat, in the
    order tried (each with all it touched, `Collision.touching`)."""


class _Failure:
    """The furthest failure seen so far among candidates, and every blocked configuration."""

    def __init__(self):
        self.reason: FailureReason | None = None
        self.detail = ""
        self.collision: Collision | None = None
        self.blocked: list[Collision] = []

    def note(self, reason: str, detail: str, collision: Collision | None = None) -> None:
        reason = FailureReason(reason)
        if collision is not None and reason in _BLOCKED:
            self.blocked.append(collision)
        if self.reason is None or _RANK[reason] > _RANK[self.reason]:
            self.reason, self.detail, self.collision = reason, detail, collision

    def saw(self, collisions: list[Collision]) -> None:
        """Blocked configurations that a later one of the same IK search stands for."""
        self.blocked.extend(collisions)


class LocalSearch:
    """The candidates of one pick or place check whose local parts pass, in the order the check
    tries them, with the furthest failure of the others (`fail`) and the candidates tried.

    A check of the local parts only stops at the first candidate and keeps the search
    suspended there; the full check of the same step, from the same arm configuration and with
    the same candidates to skip, takes it up (`resume`): it plans the motion to that candidate
    first and, if the motion fails, draws the next candidates exactly as a check from scratch
    would, so the result is the same and the local parts are not computed twice."""

    def __init__(self, q_start: np.ndarray, key: tuple, skip: tuple[Grasp, ...] = ()) -> None:
        """`key`: what else the check depends on (the candidates to skip, the held grasp and
        target), compared by `matches`."""
        self.q_start, self.key, self.skip = q_start, key, skip
        self.fail = _Failure()
        self.tried = 0
        self._gen: Iterator[_Local] = iter(())
        self._held: _Local | None = None

    def start(self, gen: Iterator[_Local]) -> LocalSearch:
        self._gen = gen
        return self

    def __iter__(self) -> LocalSearch:
        return self

    def __next__(self) -> _Local:
        if self._held is not None:
            item, self._held = self._held, None
            return item
        return next(self._gen)

    def hold(self, item: _Local) -> LocalSearch:
        """Suspend at `item`: the next iteration gives it again."""
        self._held = item
        return self

    def matches(self, q_start: np.ndarray, key: tuple) -> bool:
        """Whether a check from `q_start` with `key` is the one this search belongs to."""
        return np.array_equal(self.q_start, q_start) and self.key == key


@dataclass
class _Local:
    """A candidate whose local parts pass: its segments after the motion to it (approach and
    lift, or descent and retreat), the grasp, and how many candidates that makes tried."""

    segments: list[Segment]
    grasp: Grasp
    tried: int


@dataclass(frozen=True)
class _Motion:
    """The planned motion before a pick's or a place's local parts: its segment name, what
    the hand holds during it, how a failure names it, and the reason when no candidate is
    left."""

    name: str
    holding: str | None
    grasp: Grasp | None
    what: str
    none_left: str


def too_wide(box: Box, pose: Pose, grasp_type: GraspType) -> str:
    """Why `grasp_type` cannot hold `box` at `pose` (its side against the opening), for a
    `not_graspable` detail."""
    w = _faces(box, pose, grasp_type).width
    return (f"side {w:.3f} m wide for {GraspType(grasp_type).value}, the gripper takes at "
            f"most {MAX_GRASP_WIDTH:.3f} m")


def _grasp_key(g: Grasp) -> tuple:
    return (g.type, g.params, g.box_T_hand.tobytes())


def _join(segments: list[Segment]) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for s in segments:
        for q in s.path:
            if out and np.allclose(out[-1], q, atol=1e-12):
                continue
            out.append(np.asarray(q))
    return out


def _rng(rng, seed: int) -> np.random.Generator:
    return rng if rng is not None else np.random.default_rng(seed)


def _free_ik(world: World, pos, quat, rng, seeds: list, tries: int, fail: _Failure):
    """Up to `tries` IK solutions (the first from `seeds`, later ones from library/random
    seeds): the first collision-free one, or (None, the last collision), or (None, None) when
    there is no IK solution at all. The collisions before the last go to `fail.saw`."""
    seen: list[Collision] = []
    for k in range(tries):
        q = world.robot.ik(pos, quat, rng, restarts=8 if k == 0 else 4, seeds=seeds)
        seeds = []
        if q is None:
            if k == 0:
                return None, None
            continue
        c = world.collision(q)
        if c is None:
            fail.saw(seen)
            return q, None
        seen.append(c)
    fail.saw(seen[:-1])
    return None, (seen[-1] if seen else None)


def check_action(world: World, kind: ActionKind, box: str, grasp_type: GraspType, q_start, *,
                 target: Pose | None = None, motion: MotionSettings = DEFAULT_MOTION
                 ) -> ActionResult:
    """One pick or place checked on its own (see the module docstring).

    A pick takes `box` where it stands in the world. A place puts it down at `target`, held
    with the nominal grasp of `grasp_type` there: a box standing in the world is lifted into
    the hand for the check and put back (`check_place`); a box that is not in the world (the
    hand holds it) is attached to the hand with that grasp and stays held. `motion.seed` is
    the seed of this check.
    """
    seed, budget, planner = motion.seed, motion.budget, motion.planner
    if kind is ActionKind.PICK:
        return check_pick(world, box, grasp_type, q_start, seed=seed, budget=budget,
                          planner=planner)
    if target is None:
        raise ValueError(f"place of {box!r} without a target pose")
    bdef = world.box_def(box)
    grasp = nominal_grasp(bdef, target, grasp_type)
    if world.held is None and not world.has_box(box):
        world.attach_new(bdef, grasp)
    return check_place(world, box, grasp, target, q_start, seed=seed, budget=budget,
                       planner=planner)


def check_pick(world: World, box: str, grasp_type: GraspType, q_start, *,
               rng: np.random.Generator | None = None, seed: int = 0,
               budget: float = DEFAULT_BUDGET, n_candidates: int = 6, max_plans: int = 2,
               planner: str = "rrtconnect", skip: tuple[Grasp, ...] = (), ik_tries: int = 3,
               max_no_ik: int = 3, transit: bool = True,
               resume: LocalSearch | None = None) -> ActionResult:
    """Can the empty hand pick the standing `box` with `grasp_type`, starting at q_start?

    `transit=False`: the first candidate whose local parts pass wins, without planning the
    transit to it (the trajectory starts at the pre-grasp); it draws the same random numbers
    as the full check up to its first transit, and its `resume` lets the full check of the
    same step go on from there (used only if it is from the same q_start and `skip`)."""
    t0 = time.perf_counter()
    if world.held is not None:
        raise ValueError(f"check_pick with a full hand (holding {world.held.name!r})")
    grasp_type = GraspType(grasp_type)
    bdef, pose = world.box_def(box), world.box_pose(box)
    q_start = np.asarray(q_start, float)
    if not graspable(bdef, pose, grasp_type):
        return ActionResult(False, FailureReason.NOT_GRASPABLE,
                            f"{box}: {too_wide(bdef, pose, grasp_type)}",
                            time=time.perf_counter() - t0)
    key = ("pick", box, grasp_type, pose, tuple(_grasp_key(g) for g in skip))
    if resume is not None and resume.matches(q_start, key):
        search = resume
    else:
        search = LocalSearch(q_start, key, skip)
        search.start(_pick_candidates(search, world, box, pose, grasp_type, _rng(rng, seed),
                                      n_candidates, ik_tries, max_no_ik))
    motion = _Motion("transit", None, None, f"transit to the pre-grasp of {box}",
                     f"no grasp candidate left for {box} ({grasp_type.value})")
    return _plan_motions(world, q_start, search, motion, seed, budget, max_plans, planner,
                         transit, t0)


def _plan_motions(world: World, q_start: np.ndarray, search: LocalSearch, motion: _Motion,
                  seed: int, budget: float, max_plans: int, planner: str, transit: bool,
                  t0: float) -> ActionResult:
    """The check's result from its candidate search: the first candidate that the motion
    from q_start reaches (at most `max_plans` planner calls sharing `budget`), or, with
    `transit` False, the first candidate, unplanned, with the search suspended there."""
    fail = search.fail
    n_motion = 0
    plan_time = 0.0
    for item in search:
        segs = item.segments
        q_end = segs[-1].path[-1]
        if not transit:
            return ActionResult(True, None, "", _join(segs), q_end, item.grasp, 0,
                                time.perf_counter() - t0, segs, None, item.tried,
                                resume=search.hold(item))
        if n_motion >= max_plans or plan_time >= budget:
            break
        m = plan_motion(world, q_start, segs[0].path[0], seed=seed + 7919 * n_motion,
                        budget=budget - plan_time, planner=planner)
        n_motion += 1
        plan_time += m.n_checks / CHECKS_PER_SECOND
        if m.path is None:
            what = f": {m.collision}" if m.collision is not None else ""
            fail.note("no_path", f"{motion.what}: {m.status}{what}", m.collision)
            continue
        segs = [Segment(motion.name, m.path, motion.holding, motion.grasp), *segs]
        return ActionResult(True, None, "", _join(segs), q_end, item.grasp, n_motion,
                            time.perf_counter() - t0, segs, None, item.tried)
    if fail.reason is None:
        fail.note("no_ik", motion.none_left)
    return ActionResult(False, fail.reason, fail.detail, n_motion_calls=n_motion,
                        time=time.perf_counter() - t0, collision=fail.collision,
                        n_candidates_tried=search.tried, blocked=tuple(fail.blocked))


def _pick_candidates(search: LocalSearch, world: World, box: str, pose: Pose,
                     grasp_type: GraspType, rng: np.random.Generator, n_candidates: int,
                     ik_tries: int, max_no_ik: int) -> Iterator[_Local]:
    """`check_pick`'s grasp candidates whose local parts pass (IK at the grasp, approach,
    lift); the others' reasons go to `search.fail`."""
    fail, q_start, bdef = search.fail, search.q_start, world.box_def(box)
    n_no_ik = 0
    near: list[np.ndarray] = []
    for g in grasp_candidates(bdef, pose, grasp_type, rng, n_candidates):
        if any(g.type == s.type and g.params == s.params for s in search.skip):
            continue
        search.tried += 1
        pos, quat = g.hand_pose(pose)
        q_grasp, c = _free_ik(world, pos, quat, rng, [q_start, *near], ik_tries, fail)
        if q_grasp is None and c is None:
            n_no_ik += 1
            fail.note("no_ik", f"no IK solution for the {grasp_type.value} grasp of {box}")
            if n_no_ik >= max_no_ik and search.tried == n_no_ik:
                return   # the first candidates are all out of reach: so are the others
            continue
        if q_grasp is None:
            fail.note("grasp_collision", f"at the grasp: {c}", c)
            continue
        near = [q_grasp]   # later candidates of this type are close: seed their IK here
        found = _approach_and_lift(world, box, pose, g, q_grasp, pos, quat, rng, fail)
        if found is not None:
            g, approach, lift_path = found
            yield _Local([Segment("approach", approach), Segment("lift", lift_path, box, g)],
                         g, search.tried)


def _approach_and_lift(world: World, box: str, pose: Pose, g: Grasp, q_grasp: np.ndarray,
                       pos: np.ndarray, quat, rng: np.random.Generator, fail: _Failure
                       ) -> tuple[Grasp, list[np.ndarray], list[np.ndarray]] | None:
    """For a pick at the collision-free `q_grasp`: the grasp as realised there (within 1 mm /
    1 degree of the candidate `g`), the approach from the pre-grasp and the lift with the box in
    the hand; None, with the reason noted in `fail`, when either is blocked."""
    hp, hq = world.robot.fk(q_grasp)
    g = Grasp(g.type, invert(box_matrix(pose)) @ pose_matrix(hp, hq), g.params)
    pre_pos = pos - PREGRASP_DISTANCE * g.approach(pose)
    back = cartesian_path(world, q_grasp, pos, pre_pos, quat, rng=rng)
    if back.path is None:
        if back.reason == "collision":
            fail.note("approach_collision", f"approach: {back.collision}", back.collision)
        else:
            fail.note("no_ik", f"approach of {box}: {back.reason} inverse kinematics")
        return None
    approach = back.path[::-1]
    world.set_q(q_grasp)
    world.attach(box, g)
    try:
        lift = cartesian_path(world, q_grasp, pos, pos + np.array([0.0, 0.0, LIFT]), quat,
                              rng=rng)
    finally:
        world.detach(pose)
    if lift.path is None:
        if lift.reason == "collision":
            fail.note("approach_collision", f"lift: {lift.collision}", lift.collision)
        else:
            fail.note("no_ik", f"lift of {box}: {lift.reason} inverse kinematics")
        return None
    return g, approach, lift.path


def check_place(world: World, box: str, held_grasp: Grasp, target_pose: Pose, q_start, *,
                rng: np.random.Generator | None = None, seed: int = 0,
                budget: float = DEFAULT_BUDGET, n_candidates: int = 3, max_plans: int = 2,
                planner: str = "rrtconnect", transit: bool = True,
                resume: LocalSearch | None = None) -> ActionResult:
    """Can the hand holding `box` with `held_grasp` put it down at `target_pose`?

    If the world does not hold `box` yet, it is attached temporarily (the box must be
    standing in the world) and put back where it was afterwards. `transit=False` and
    `resume`: the local parts only and going on from them, as in `check_pick` (the trajectory
    of a local check starts at the pre-place pose).
    """
    t0 = time.perf_counter()
    q_start = np.asarray(q_start, float)
    restore: Pose | None = None
    if world.held is None:
        restore = world.box_pose(box)
        world.set_q(q_start)
        world.attach(box, held_grasp)
    elif world.held.name != box:
        raise ValueError(f"check_place of {box!r} while holding {world.held.name!r}")
    try:
        key = ("place", box, _grasp_key(held_grasp), target_pose)
        if resume is not None and resume.matches(q_start, key):
            search = resume
        else:
            search = LocalSearch(q_start, key)
            search.start(_place_candidates(search, world, box, held_grasp, target_pose,
                                           _rng(rng, seed), n_candidates))
        motion = _Motion("transfer", box, held_grasp, f"transfer of {box}",
                         f"no IK solution to place {box}")
        return _plan_motions(world, q_start, search, motion, seed, budget, max_plans,
                             planner, transit, t0)
    finally:
        if restore is not None:
            world.detach(restore)


def _place_candidates(search: LocalSearch, world: World, box: str, grasp: Grasp,
                      target: Pose, rng: np.random.Generator, n_candidates: int
                      ) -> Iterator[_Local]:
    """`check_place`'s arm configurations at the place pose whose local parts pass (IK, the
    descent with the box, the retreat without it); the others' reasons go to
    `search.fail`."""
    fail = search.fail
    pos, quat = grasp.hand_pose(target)
    pos = pos + np.array([0.0, 0.0, PLACE_CLEARANCE])
    up = pos + np.array([0.0, 0.0, LIFT])
    back_pos = pos - PREGRASP_DISTANCE * grasp.approach(target)
    seeds = [search.q_start]
    ik_tries = 3
    search.tried = n_candidates   # what a failed place reports, as before
    for k in range(n_candidates):
        q_place, c = _free_ik(world, pos, quat, rng, seeds, ik_tries, fail)
        seeds = []   # later attempts start from random configurations: other arm postures
        if q_place is None and c is None:
            fail.note("no_ik", f"no IK solution to place {box} ({grasp.type.value})")
            return
        if q_place is None:
            fail.note("grasp_collision", f"at the place pose: {c}", c)
            return
        down = cartesian_path(world, q_place, pos, up, quat, rng=rng)
        if down.path is None:
            if down.reason == "collision":
                fail.note("approach_collision", f"descent: {down.collision}", down.collision)
            else:
                fail.note("no_ik", f"descent of {box}: {down.reason} inverse kinematics")
            continue
        descend = down.path[::-1]
        world.detach(target)
        try:
            ret = cartesian_path(world, q_place, pos, back_pos, quat, rng=rng)
        finally:
            world.set_q(q_place)
            world.attach(box, grasp)
        if ret.path is None:
            if ret.reason == "collision":
                fail.note("approach_collision", f"retreat: {ret.collision}", ret.collision)
            else:
                fail.note("no_ik", f"retreat from {box}: {ret.reason} inverse kinematics")
            continue
        yield _Local([Segment("descend", descend, box, grasp), Segment("retreat", ret.path)],
                     grasp, k + 1)
