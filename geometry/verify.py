"""Geometric verification of a task plan: replay picks and places in a PyBullet world.

`verify(scene, steps)` starts from the home configuration (or a given `PlanState`), checks each
step with `check_pick` / `check_place` from where the previous step left the arm, and moves the
boxes as the plan moves them (a picked box is held with the grasp the pick chose; a placed box
stands at the step's target pose). It stops at the first infeasible step.

Re-sampling (bounded): when a place fails and the step before it is the pick of the same box
checked in this call, the pick is retried with other grasp candidates of the same type
(`MotionSettings.max_regrasps` times, default 2), each followed by the place again. Nothing
else is re-sampled; the step indices and the reason reported are those of the place if all
retries fail.

Local parts only (`MotionSettings.transits` False): each step checks IK at the grasp or place
pose and the straight approach, lift, descent and retreat, and takes the transit or transfer
before them as given. Such a pass draws the same random numbers as the full replay up to each
step's first transit, so it reaches the states that the full replay reaches while the full
replay's transits succeed at their first grasp candidate: a cheap pre-check of a plan
(`afp_pddl.tamp.verifier`).

Every `StepResult` carries the state after it (arm configuration, what the hand holds, where
the boxes stand), so a caller that caches a verified prefix can continue with
`verify(scene, rest, start=result.step_results[k].state)` and make the result of the whole plan
with `VerifyResult.after(prefix, start)`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from geometry.actions import (
    ActionResult,
    FailureReason,
    LocalSearch,
    Segment,
    check_pick,
    check_place,
)
from geometry.grasp_types import ActionKind, GraspType
from geometry.grasps import Grasp
from geometry.motion import DEFAULT_MOTION, MotionSettings
from geometry.robot import HOME_Q
from geometry.scene import Pose, Scene
from geometry.state import BoxState, Held
from geometry.world import Collision, World

POSE_TOL = 0.01
"""How far (m) a pick step's pose may be from where the box really stands."""


@dataclass(frozen=True)
class Step:
    """One action of a plan. For a pick `pose` is the box's current pose, for a place the
    target pose."""

    kind: ActionKind
    box: str
    grasp: GraspType
    pose: Pose


@dataclass(frozen=True)
class PlanState:
    """Where everything is between two steps: the arm configuration and the boxes."""

    q: np.ndarray
    boxes: BoxState

    @property
    def held(self) -> Held | None:
        return self.boxes.held

    @property
    def placements(self) -> dict[str, Pose]:
        return self.boxes.placement_map()


@dataclass
class StepResult:
    step: Step
    result: ActionResult
    state: PlanState | None  # after the step (None if it failed)

    @property
    def q_end(self) -> np.ndarray | None:
        return self.state.q if self.state else None

    @property
    def held(self) -> Held | None:
        return self.state.held if self.state else None

    @property
    def placements(self) -> dict[str, Pose] | None:
        return self.state.placements if self.state else None


@dataclass
class VerifyResult:
    """The outcome of a plan: every step's result up to the first infeasible one, and why that
    one failed (its index, the reason, the detail and what collided, if a collision did).

    The counters count the work of the call that made the result (a prefix continued from a
    cache is not checked again)."""

    ok: bool
    failed_step: int | None = None
    reason: FailureReason | None = None
    detail: str = ""
    collision: Collision | None = None
    blocked: tuple[Collision, ...] = ()  # the failed step's blocked configurations
    step_results: list[StepResult] = field(default_factory=list)
    n_motion_calls: int = 0      # actions checked (the paper's "motion-planning calls")
    n_infeasible: int = 0        # of those, the infeasible ones
    n_planner_calls: int = 0     # plan_motion calls inside them (straight line, via, OMPL)
    time: float = 0.0
    start: PlanState | None = None
    timed_out: bool = False
    """The motion settings' deadline passed: `failed_step` is the step being checked then
    (not proved infeasible: unchecked, or its budget cut short)."""
    resumes: dict[tuple[int, int], LocalSearch] = field(default_factory=dict)
    """A replay of the local parts only: each check's suspended candidate search, by (step
    index, retry), for a full replay of the same plan to go on from (`verify(...,
    resume=...)`); empty otherwise."""

    @property
    def steps(self) -> list[Step]:
        """The steps with a result (all of them when ok, up to the failing one otherwise)."""
        return [sr.step for sr in self.step_results]

    @property
    def trajectory(self) -> list[list[np.ndarray]]:
        """Per feasible step, its joint path."""
        return [sr.result.trajectory for sr in self.step_results if sr.result.feasible]

    @property
    def segments(self) -> list[list[Segment]]:
        """Per step, its segments (with what the hand holds in each)."""
        return [sr.result.segments for sr in self.step_results if sr.result.feasible]

    def after(self, prefix: list[StepResult], start: PlanState) -> VerifyResult:
        """The result of the whole plan when this one continued it after the verified steps
        `prefix` (which began at `start`): the step results of both, the failing step counted
        from the plan's first step, this call's counters."""
        return replace(self, step_results=[*prefix, *self.step_results], start=start,
                       failed_step=None if self.failed_step is None
                       else len(prefix) + self.failed_step)


def _start_state(scene: Scene, q_start, held: Held | None) -> PlanState:
    return PlanState(np.asarray(q_start, float), BoxState.of_scene(scene, held))


def _load(world: World, scene: Scene, state: PlanState) -> None:
    world.reset(scene.with_state(state.boxes))
    world.set_q(state.q)
    if state.held is not None:
        name, g = state.held
        if world.has_box(name):   # a held box does not stand anywhere
            world.remove_box(name)
        world.attach_new(scene.box(name), g)


def verify(scene: Scene, steps: list[Step], *, q_start=HOME_Q,
           held: Held | None = None, motion: MotionSettings = DEFAULT_MOTION,
           start: PlanState | None = None, world: World | None = None,
           first_index: int = 0,
           resume: dict[tuple[int, int], LocalSearch] | None = None) -> VerifyResult:
    """Replay `steps` in order; see the module docstring.

    `world` may be an existing World to reuse (it is reset to the scene; building one costs
    ~0.1-0.2 s); otherwise a World is created and closed here. `motion` gives the OMPL time
    per action, the planner, the regrasp bound and the seed: each check's seed is derived from
    it, the step's index and the regrasp (`step_seed`), so results are deterministic; continuing
    a plan from the state after its step k with `start=..., first_index=k + 1` draws exactly
    what a replay of the whole plan would draw (failed_step and the step indices in the result
    stay relative to `steps`). `resume`: the `resumes` of a replay of the local parts of the
    same steps from the same start; each check that starts where that replay's did goes on
    from its candidate search instead of computing the local parts again (the same result).
    """
    t0 = time.perf_counter()
    state = start if start is not None else _start_state(scene, q_start, held)
    own = world is None
    if world is None:
        world = World(scene.with_state(state.boxes))
    try:
        _load(world, scene, state)
        return _run(world, steps, state, motion, first_index, t0, resume or {})
    finally:
        if own:
            world.close()


VERIFY_STREAM = 0x5E9F
"""Keys the verifier's seeds apart from the other streams derived from the same run seed."""


def step_seed(motion: MotionSettings, index: int, regrasp: int = 0) -> int:
    """The seed of the check of step `index` of a plan (its `regrasp`-th retry, for the pick
    and the place after it), drawn from a `numpy.random.SeedSequence` keyed by (run seed,
    stream, step, regrasp): distinct keys give independent seeds, whatever the plan's length
    or the number of retries."""
    ss = np.random.SeedSequence([motion.seed % 2**63, VERIFY_STREAM, index, regrasp])
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def _snapshot(world: World, q) -> PlanState:
    return PlanState(np.asarray(q, float), world.state())


def _apply(world: World, step: Step, res: ActionResult) -> None:
    """Move the world to the state after a feasible step."""
    if step.kind == ActionKind.PICK:
        assert res.grasp is not None      # a feasible pick has its grasp
        world.set_q(res.q_end)
        world.attach(step.box, res.grasp)
    else:
        world.detach(step.pose)
        world.set_q(res.q_end)


def _check(world: World, step: Step, q, motion: MotionSettings, seed: int,
           skip: tuple[Grasp, ...] = (), resume: LocalSearch | None = None) -> ActionResult:
    budget, planner = motion.capped().budget, motion.planner
    if step.kind == ActionKind.PICK:
        if world.held is not None:
            raise ValueError(f"pick of {step.box!r} while holding {world.held.name!r}")
        if not world.has_box(step.box):
            raise ValueError(f"pick of {step.box!r}, which does not stand in the world")
        at = world.box_pose(step.box)
        if np.linalg.norm(np.subtract(at.position, step.pose.position)) > POSE_TOL:
            raise ValueError(f"pick of {step.box!r} at {step.pose}, but it stands at {at}")
        return check_pick(world, step.box, step.grasp, q, seed=seed, budget=budget,
                          planner=planner, skip=skip, transit=motion.transits, resume=resume)
    if world.held is None or world.held.name != step.box:
        what = world.held.name if world.held is not None else "nothing"
        raise ValueError(f"place of {step.box!r} while holding {what}")
    if world.held.grasp.type != GraspType(step.grasp):
        raise ValueError(f"place of {step.box!r} with {step.grasp}, but it is held with "
                         f"{world.held.grasp.type.value}")
    return check_place(world, step.box, world.held.grasp, step.pose, q, seed=seed,
                       budget=budget, planner=planner, transit=motion.transits, resume=resume)


def _checked(world: World, step: Step, q, motion: MotionSettings, index: int, k: int,
             out: VerifyResult, resumes: dict[tuple[int, int], LocalSearch],
             skip: tuple[Grasp, ...] = ()) -> ActionResult:
    """`_check` of step `index` (its `k`-th retry), going on from the local replay's search
    of the same check if there is one; a local check's own search goes to `out.resumes`."""
    res = _check(world, step, q, motion, step_seed(motion, index, k), skip,
                 resumes.pop((index, k), None))
    if res.resume is not None:
        out.resumes[(index, k)] = res.resume
        res.resume = None
    return res


def _run(world: World, steps, state: PlanState, motion: MotionSettings, first: int,
         t0, resumes: dict[tuple[int, int], LocalSearch]) -> VerifyResult:
    out = VerifyResult(ok=False, start=state)
    q = state.q
    results: list[StepResult] = []
    i = 0
    while i < len(steps):
        step = steps[i]
        if motion.passed():
            out.timed_out = True
            out.failed_step, out.reason = i, FailureReason.NO_PATH
            out.detail = "time limit reached before this step was checked"
            break
        res = _checked(world, step, q, motion, first + i, 0, out, resumes)
        out.n_motion_calls += 1
        out.n_planner_calls += res.n_motion_calls
        if (not res.feasible and step.kind == ActionKind.PLACE and i > 0 and results
                and steps[i - 1].kind == ActionKind.PICK and steps[i - 1].box == step.box
                and len(results) == i):
            res = _regrasp(world, steps, i, results, out, motion, first, res, resumes)
        if not res.feasible:
            out.n_infeasible += 1
            results.append(StepResult(step, res, None))
            out.failed_step, out.reason, out.detail = i, res.reason, res.detail
            out.collision, out.blocked = res.collision, res.blocked
            out.timed_out = motion.passed()  # its budget may have been cut short
            break
        _apply(world, step, res)
        assert res.q_end is not None      # a feasible step ends somewhere
        q = res.q_end
        results.append(StepResult(step, res, _snapshot(world, q)))
        i += 1
    else:
        out.ok = True
    out.step_results = results
    out.time = time.perf_counter() - t0
    return out


def _regrasp(world: World, steps, i, results, out: VerifyResult, motion: MotionSettings,
             first: int, failed: ActionResult,
             resumes: dict[tuple[int, int], LocalSearch]) -> ActionResult:
    """Retry the pick at i-1 with other candidates, then the place at i again."""
    pick_step = steps[i - 1]
    prev = results[i - 2].state if i >= 2 else out.start
    assert prev is not None              # the steps before a feasible pick were feasible
    before = prev.q
    used = [results[i - 1].result.grasp]
    for k in range(1, motion.max_regrasps + 1):
        out.n_infeasible += 1                    # the failed place
        world.detach(pick_step.pose)             # undo the pick
        pick = _checked(world, pick_step, before, motion, first + i - 1, k, out, resumes,
                        tuple(used))
        out.n_motion_calls += 1
        out.n_planner_calls += pick.n_motion_calls
        if not pick.feasible:
            out.n_infeasible += 1
            # put the hand back as it was after the original pick, report the place failure
            world.set_q(results[i - 1].state.q)
            world.attach(pick_step.box, results[i - 1].result.grasp)
            return failed
        used.append(pick.grasp)
        _apply(world, pick_step, pick)
        results[i - 1] = StepResult(pick_step, pick, _snapshot(world, pick.q_end))
        failed = _checked(world, steps[i], pick.q_end, motion, first + i, k, out, resumes)
        out.n_motion_calls += 1
        out.n_planner_calls += failed.n_motion_calls
        if failed.feasible:
            return failed
    return failed
