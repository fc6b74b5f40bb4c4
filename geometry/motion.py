"""Joint-space motion for the Panda: dense straight-line checks, OMPL planning, Cartesian segments.

`plan_motion` first tries the straight joint-space line (often valid and ~100x cheaper than a
planner call), then straight lines through the home configuration or through "lifted" copies
of the two ends (shoulder back, elbow bent: the hand rises), then OMPL (PyPI `ompl` 2.x) over a
7-D RealVectorStateSpace bounded by the Panda's joint limits, with the World's collision query
as validity checker. The planner is chosen by name (`PLANNERS`: RRTConnect by default, RRT,
KPIECE1, BKPIECE1, RRTstar), runs for at most `budget` seconds' worth of validity checks
(`CHECKS_PER_SECOND`, so not the clock), and is seeded before every solve
(`ompl.util.RNG.setSeed`) so the same seed gives the same path, in one process and across
processes. The result is shortcut-simplified (`shortcut`: greedy, deterministic and much
cheaper than OMPL's) and re-checked.

Clearance (why free-space motions cannot graze anything between two checked states): every
free-space line (straight line, via path, OMPL path, shortcut) is checked with
`free_path_collision`, which keeps a clearance `CLEARANCE` (5 mm) from everything at the checked
states and spaces them by a *Cartesian* bound, not a joint step. A point at distance r from a
revolute axis moves at most r |dq| when the joint turns by dq; `World.lever_arms()` bounds r per
joint (R_i, held box included), so between two states of a straight joint line no point of the
arm or the held box moves more than D = sum_i R_i |dq_i| (`displacement_bound`). Distances are
1-Lipschitz in that displacement (for a link pair of the arm itself too: their relative motion
comes from the joints between them only, also bounded by D), so a checked state with clearance
c certifies every state on the line within displacement c of it. Checked states are spaced by
D <= 2 * CLEARANCE, so each state between two of them is within D/2 <= CLEARANCE of one that
has CLEARANCE: nothing on the line is nearer than 0. With MAX_STEP alone (every joint <= 0.01
rad) D reaches sum_i R_i * 0.01 = 4.7 cm on the Panda, which is how 1.5-2 mm grazes got through.

The two ends of a motion (a pre-grasp, the end of a lift or retreat) may legitimately be nearer
than CLEARANCE to something (they come from the Cartesian segments). Near an end the states are
placed by conservative advancement instead: a state with clearance c covers displacement
c + 0.9 * tolerance around it (an end is accepted by the planner with up to `tolerance`
penetration, and the independent re-check counts as a collision only deeper than that), and
the next state is placed where the covered intervals still overlap, until the uniformly spaced
interior states take over. Cartesian segments (approach, lift, descent, retreat) keep the plain
penetration test at MAX_STEP: their fingers come within millimetres of the target box by design.

OMPL's console log is switched off when this module is imported (OMPL's logger is process-wide).
All OMPL objects live inside one function call, so none outlive the interpreter (no nanobind
leak report at exit).

`cartesian_path` moves the hand frame along a straight line at fixed orientation: IK at every
`CART_STEP` along the line, each seeded with the previous solution, rejecting joint jumps, and
checking collision densely between the solutions.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from geometry.robot import HOME_Q, LOWER, UPPER
from geometry.world import CLEARANCE, Collision, World

ou.setLogLevel(ou.LOG_NONE)

MAX_STEP = 0.01
"""Largest joint change (rad, any joint) between two densely checked states (~0.6 degree)."""
PLAN_STEP = 0.02
"""OMPL's motion-validator resolution (rad, L2 in joint space) while searching; the result is
re-checked at MAX_STEP and, if that finds a collision, planned again at MAX_STEP."""
CART_STEP = 0.01
"""Spacing of IK solutions along a Cartesian segment (m)."""
MAX_JOINT_JUMP = 0.25
"""Largest joint change (rad) allowed between IK solutions 1 cm apart (continuity)."""
DEFAULT_BUDGET = 0.25
"""OMPL time per action (s), counted as validity checks (`CHECKS_PER_SECOND`)."""
CHECKS_PER_SECOND = 40_000
"""How a time budget is spent: as validity checks, at a nominal 25 us each (the measured median
of a collision check in a 4-surface, 10-box scene). Counting checks instead of reading the clock
makes a planner's answer independent of machine load: the same seed gives the same path, and
the same `no_path`, on a busy laptop, in CI, or in a Ray worker. A wall-clock cap of
`WALL_CAP` times the budget still bounds a pathologically slow machine."""
WALL_CAP = 20.0
VIA_POINTS = (HOME_Q,)
"""Tried as a two-segment path (q_start -> via -> q_goal) before calling OMPL."""
LIFTS = ((0.3, 0.3), (0.5, 0.3))
"""(shoulder, elbow) offsets of three-segment paths q_start -> lifted q_start -> lifted q_goal
-> q_goal tried before OMPL: on the bench scenes they replace ~1/3 of the OMPL calls."""

RRTCONNECT_RANGE = 0.4
"""RRTConnect's extension length (rad). OMPL's default (0.2 x the space's extent, ~2.4 rad)
timed out in 4 of 41 hard transit/transfer problems of the bench scenes at 0.25 s; 0.4 in none,
at about the same mean time."""


@dataclass(frozen=True)
class MotionSettings:
    """How the geometric checks of one run plan: its seed, the OMPL time per action, the OMPL
    planner, and how many other grasps a failed place may try for the pick before it.

    One value travels from the caller (the CLI, `afp_pddl.tamp.solve`) to the predictor and the
    verifier; the seed of each action check is derived from `seed` there."""

    seed: int = 0
    budget: float = DEFAULT_BUDGET
    planner: str = "rrtconnect"
    max_regrasps: int = 2
    deadline: float | None = None
    """An absolute `time.perf_counter()` time (a command's time limit): no check starts after
    it and a check's OMPL time is capped by what is left before it; None: no limit."""
    transits: bool = True
    """False: an action check does its local parts only (IK, the grasp or place pose, the
    straight approach, lift, descent and retreat) and takes the transit or transfer before
    them as given, unplanned: the cheap pre-check of a plan (`geometry.verify`)."""

    def passed(self) -> bool:
        """Whether the deadline has passed."""
        return self.deadline is not None and time.perf_counter() >= self.deadline

    def capped(self) -> MotionSettings:
        """These settings with the OMPL budget cut to the time left before the deadline (the
        same settings where that is more than the budget, or without a deadline)."""
        if self.deadline is None:
            return self
        left = self.deadline - time.perf_counter()
        return self if left >= self.budget else replace(self, budget=max(left, 1e-3))

    def __post_init__(self) -> None:
        if not self.budget > 0:
            raise ValueError(f"budget must be positive, got {self.budget!r}")
        if self.max_regrasps < 0:
            raise ValueError(f"max_regrasps must be >= 0, got {self.max_regrasps!r}")


DEFAULT_MOTION = MotionSettings()
"""The settings when a caller gives none: seed 0, `DEFAULT_BUDGET`, RRTConnect, 2 regrasps."""


def _rrtconnect(si):
    planner = og.RRTConnect(si)
    planner.setRange(RRTCONNECT_RANGE)
    return planner


# No PRM: OMPL's PRM (and PRMstar) grows its roadmap in a second thread, which calls the Python
# validity checker while solve() holds the GIL in the first; seen to deadlock about one run in
# six. Every planner here runs in the calling thread only.
PLANNERS = {
    "rrtconnect": _rrtconnect,
    "rrt": og.RRT,
    "kpiece": og.KPIECE1,
    "bkpiece": og.BKPIECE1,
    "rrtstar": og.RRTstar,
}


@dataclass
class MotionResult:
    """A collision-free joint path (start and goal included) or why there is none.

    status: 'direct' (straight line valid), 'via' (straight lines through via points),
    'planned' (OMPL), 'invalid_start', 'invalid_goal'
    (`collision` says what), 'timeout' (no path within the budget), 'recheck_failed'.
    """

    path: list[np.ndarray] | None
    status: str
    collision: Collision | None = None
    time: float = 0.0
    n_checks: int = 0
    planner_calls: int = 0

    @property
    def ok(self) -> bool:
        return self.path is not None


def interpolate(qa, qb, max_step: float = MAX_STEP) -> np.ndarray:
    """States from qa to qb (both included) with every joint moving <= max_step per step."""
    qa, qb = np.asarray(qa, dtype=float), np.asarray(qb, dtype=float)
    n = max(1, int(np.ceil(np.max(np.abs(qb - qa)) / max_step)))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    return qa + t * (qb - qa)


def _bisection_order(n: int) -> list[int]:
    """0..n-1 ordered coarse to fine (ends, middle, quarters, ...): a collision on a line is
    usually found after a few checks instead of after half of them."""
    if n <= 2:
        return list(range(n))
    order, seen = [n - 1, 0], {0, n - 1}
    spans = [(0, n - 1)]
    while spans:
        nxt = []
        for lo, hi in spans:
            if hi - lo < 2:
                continue
            mid = (lo + hi) // 2
            if mid not in seen:
                seen.add(mid)
                order.append(mid)
            nxt += [(lo, mid), (mid, hi)]
        spans = nxt
    return order


def segment_collision(world: World, qa, qb, max_step: float = MAX_STEP,
                      include_start: bool = True) -> Collision | None:
    """First collision found on the straight joint line qa -> qb, checked every max_step
    (coarse to fine), or None."""
    states = interpolate(qa, qb, max_step)
    if not include_start:
        states = states[1:]
    for i in _bisection_order(len(states)):
        c = world.collision(states[i])
        if c is not None:
            return c
    return None


def displacement_bound(world: World, qa, qb) -> float:
    """Upper bound (m) on how far any point of the arm or the held box moves along the straight
    joint line qa -> qb (see the module docstring)."""
    return float(world.lever_arms() @ np.abs(np.asarray(qb, float) - np.asarray(qa, float)))


END_SLACK = 0.9
"""Fraction of the World's tolerance an end neighbourhood may use (see the module docstring)."""
_MIN_RADIUS = 1e-4
_MAX_SHRINK = 12


def _radius(world: World, q, margin: float) -> tuple[float, Collision | None]:
    """Displacement around q certified collision-free (<= 0: none), and the nearest pair."""
    c, d = world.nearest(q, margin)
    if d >= margin:
        return margin, None
    return d + END_SLACK * world.tolerance, c


def _walk(world: World, q_end, q_other, length: float, r0: float, target: float,
          margin: float) -> Collision | None:
    """Conservative advancement from q_end towards q_other along their line (`length` = its
    displacement bound) until the certified displacement reaches `target`."""
    u, r = 0.0, r0
    while u + r < target:
        nxt = min(u + 2.0 * r, length)
        for _ in range(_MAX_SHRINK):
            q = q_end + (q_other - q_end) * (nxt / length)
            r_next, c = _radius(world, q, margin)
            if r_next < _MIN_RADIUS:
                return c if c is not None else world.collision(q, margin)
            if nxt - r_next <= u + r:
                break
            nxt = u + r + r_next   # the intervals would not overlap: come closer
        else:   # the clearance keeps shrinking ahead: treat as blocked
            return c if c is not None else world.collision(q, margin)
        u, r = nxt, r_next
    return None


def free_segment_collision(world: World, qa, qb, margin: float = CLEARANCE, *,
                           a_end: bool = False, b_end: bool = False,
                           check_a: bool = True) -> Collision | None:
    """None if no state on the straight joint line qa -> qb comes nearer than 0 to anything
    (deeper than the tolerance near an end), else the collision (or too-near pair) found.

    Interior states (and a non-end qa / qb) must keep `margin`; `a_end` / `b_end` mark the
    motion's ends, which need only be collision-free (their neighbourhood is walked).
    `check_a=False` skips the margin test of qa (already done by the previous segment)."""
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    length = displacement_bound(world, qa, qb)
    n = max(1, int(np.ceil(length / (2.0 * margin))))
    radii = []
    for q, is_end, check in ((qa, a_end, check_a), (qb, b_end, True)):
        if is_end:
            r, c = _radius(world, q, margin)
            if r < _MIN_RADIUS:
                return c if c is not None else world.collision(q, margin)
        else:
            if check:
                c = world.collision(q, margin)
                if c is not None:
                    return c
            r = margin
        radii.append(r)
    if n > 1:
        for i in _bisection_order(n - 1):
            q = qa + (qb - qa) * ((i + 1) / n)
            c = world.collision(q, margin)
            if c is not None:
                return c
        targets = (length / n - margin, length / n - margin)
    else:
        targets = (length - radii[1], length - radii[0])
    if radii[0] < targets[0]:
        c = _walk(world, qa, qb, length, radii[0], targets[0], margin)
        if c is not None:
            return c
    if radii[1] < targets[1]:
        c = _walk(world, qb, qa, length, radii[1], targets[1], margin)
        if c is not None:
            return c
    return None


def free_path_collision(world: World, path, margin: float = CLEARANCE,
                        checked: Sequence[bool] = ()) -> Collision | None:
    """`free_segment_collision` along a piecewise-linear motion: path[0] and path[-1] are its
    ends, every other waypoint keeps `margin`. `checked[i]` True: segment i was already
    checked exactly so (same ends, margin and end flags; `shortcut` says which) and is
    skipped."""
    path = [np.asarray(q, float) for q in path]
    if len(path) == 1:
        return world.collision(path[0])
    last = len(path) - 2
    for i in range(len(path) - 1):
        if i < len(checked) and checked[i]:
            continue
        c = free_segment_collision(world, path[i], path[i + 1], margin, a_end=(i == 0),
                                   b_end=(i == last), check_a=(i == 0))
        if c is not None:
            return c
    return None


def path_collision(world: World, path, max_step: float = MAX_STEP) -> Collision | None:
    """First collision along a piecewise-linear joint path, or None."""
    if len(path) == 1:
        return world.collision(path[0])
    for i in range(len(path) - 1):
        c = segment_collision(world, path[i], path[i + 1], max_step, include_start=(i == 0))
        if c is not None:
            return c
    return None


def shortcut(world: World, path: list[np.ndarray],
             margin: float = CLEARANCE) -> tuple[list[np.ndarray], list[bool]]:
    """Greedy, deterministic shortcutting: from each kept state jump to the farthest later state
    that a clearance-checked straight line reaches (`free_segment_collision`; path[0] and
    path[-1] are the motion's ends). (OMPL's own simplifier spends most of a planning call on
    B-spline smoothing; this costs a few hundred checks.) Also says, per segment of the
    result, whether it was checked so (a jump) or is one of the path's own (not checked):
    the re-check of the result (`free_path_collision(..., checked=...)`) skips the jumps."""
    last = len(path) - 1
    out, checked = [path[0]], []
    i = 0
    while i < last:
        j = last
        while j > i + 1 and free_segment_collision(world, path[i], path[j], margin,
                                                   a_end=(i == 0), b_end=(j == last),
                                                   check_a=False) is not None:
            j -= 1
        # a jump is checked as the re-check would check it; its start keeps `margin` if the
        # segment before it (a jump here, or a path segment in the re-check) ends clear
        checked.append(j > i + 1)
        out.append(path[j])
        i = j
    return out, checked


def _lifted(q: np.ndarray, d_shoulder: float, d_elbow: float) -> np.ndarray:
    """q with the shoulder (joint 2) pulled back and the elbow (joint 4) bent more: the hand
    rises and comes closer, keeping its base angle and wrist."""
    v = q.copy()
    v[1] -= d_shoulder
    v[3] -= d_elbow
    return np.clip(v, LOWER, UPPER)


def _via_paths(q_start: np.ndarray, q_goal: np.ndarray) -> list[list[np.ndarray]]:
    """Cheap candidate paths tried before OMPL, in order."""
    out = [[q_start, np.array(v), q_goal] for v in VIA_POINTS]
    for ds, de in LIFTS:
        out.append([q_start, _lifted(q_start, ds, de), _lifted(q_goal, ds, de), q_goal])
    return out


def _chain_free(world: World, path: list[np.ndarray]) -> bool:
    if any(world.collision(v, CLEARANCE) is not None for v in path[1:-1]):
        return False
    return free_path_collision(world, path) is None


def _ompl_seed(seed: int) -> int:
    return int((int(seed) * 2654435761 + 12345) % (2**31 - 1)) + 1


def _solve_ompl(world: World, q_start, q_goal, seed: int, max_checks: int, planner: str,
                simplify: bool, step: float, deadline: float
                ) -> tuple[list[np.ndarray], list[bool]] | None:
    """OMPL's path q_start -> q_goal (shortcut if `simplify`) and which of its segments are
    checked exactly already (`shortcut`), or None within the budget."""
    space = ob.RealVectorStateSpace(7)
    bounds = ob.RealVectorBounds(7)
    for i in range(7):
        bounds.setLow(i, float(LOWER[i]))
        bounds.setHigh(i, float(UPPER[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    q = np.zeros(7)
    q_start, q_goal = np.asarray(q_start, float), np.asarray(q_goal, float)
    levers = world.lever_arms()

    def valid(state) -> bool:
        # the clearance to keep grows from 0 at the motion's ends (which may be near things)
        # to CLEARANCE half a clearance-spacing away; the result is checked exactly afterwards
        for i in range(7):
            q[i] = state[i]
        near = min(float(levers @ np.abs(q - q_start)), float(levers @ np.abs(q - q_goal)))
        margin = min(CLEARANCE, 0.5 * near)
        return world.collision(q, margin) is None

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(step / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for i in range(7):
        start[i] = float(q_start[i])
        goal[i] = float(q_goal[i])
    ss.setStartAndGoalStates(start, goal)
    try:
        cls = PLANNERS[planner]
    except KeyError:
        raise ValueError(f"unknown planner {planner!r}; expected one of "
                         f"{', '.join(PLANNERS)}") from None
    ss.setPlanner(cls(si))
    ou.RNG.setSeed(_ompl_seed(seed))
    n_start = world.n_checks
    ptc = ob.PlannerTerminationCondition(
        lambda: world.n_checks - n_start >= max_checks or time.perf_counter() > deadline)
    status = ss.solve(ptc)
    if not (bool(status) and ss.haveExactSolutionPath()):
        return None
    path = ss.getSolutionPath()
    states = [np.array([s[i] for i in range(7)]) for s in path.getStates()]
    if simplify:
        return shortcut(world, states)
    return states, []


def plan_motion(world: World, q_start, q_goal, *, seed: int = 0,
                budget: float = DEFAULT_BUDGET, planner: str = "rrtconnect",
                simplify: bool = True, try_direct: bool = True) -> MotionResult:
    """A collision-free joint path q_start -> q_goal in the world as it is (held box included)."""
    t0 = time.perf_counter()
    n0 = world.n_checks
    q_start, q_goal = np.asarray(q_start, float), np.asarray(q_goal, float)
    c = world.collision(q_start)
    if c is not None:
        return MotionResult(None, "invalid_start", c, time.perf_counter() - t0, 1)
    c = world.collision(q_goal)
    if c is not None:
        return MotionResult(None, "invalid_goal", c, time.perf_counter() - t0, 2)
    if try_direct:
        if free_path_collision(world, [q_start, q_goal]) is None:
            return MotionResult([q_start, q_goal], "direct", None, time.perf_counter() - t0,
                                world.n_checks - n0)
        for via in _via_paths(q_start, q_goal):
            if _chain_free(world, via):
                return MotionResult(via, "via", None, time.perf_counter() - t0,
                                    world.n_checks - n0)
    calls = 0
    c = None
    max_checks = int(budget * CHECKS_PER_SECOND)
    deadline = t0 + WALL_CAP * budget
    for step in (PLAN_STEP, MAX_STEP):
        left = max_checks - (world.n_checks - n0)
        if left <= 0:
            break
        calls += 1
        found = _solve_ompl(world, q_start, q_goal, seed, left, planner, simplify, step,
                            deadline)
        if found is None:
            return MotionResult(None, "timeout", None, time.perf_counter() - t0,
                                world.n_checks - n0, calls)
        path, checked = found
        path[0], path[-1] = q_start, q_goal
        c = free_path_collision(world, path, checked=checked)
        if c is None:
            return MotionResult(path, "planned", None, time.perf_counter() - t0,
                                world.n_checks - n0, calls)
        # OMPL checked its motions at PLAN_STEP without the exact clearance bound: plan again
        # at MAX_STEP
    return MotionResult(None, "recheck_failed" if c is not None else "timeout", c,
                        time.perf_counter() - t0, world.n_checks - n0, calls)


@dataclass
class CartesianResult:
    path: list[np.ndarray] | None
    reason: str | None = None      # 'no_ik', 'discontinuous', 'collision'
    collision: Collision | None = None


def cartesian_path(world: World, q_from, pos_from, pos_to, quat, *,
                   rng: np.random.Generator | None = None,
                   step: float = CART_STEP) -> CartesianResult:
    """Joint path moving the hand frame in a straight line pos_from -> pos_to at orientation quat.

    `q_from` must already put the hand at pos_from. Checks collision densely (including q_from
    and the end) in the world as it is.
    """
    pos_from, pos_to = np.asarray(pos_from, float), np.asarray(pos_to, float)
    n = max(1, int(np.ceil(np.linalg.norm(pos_to - pos_from) / step)))
    path = [np.asarray(q_from, float)]
    for k in range(1, n + 1):
        target = pos_from + (pos_to - pos_from) * (k / n)
        q = world.robot.ik(target, quat, rng, restarts=0, seeds=[path[-1]])
        if q is None:
            return CartesianResult(None, "no_ik")
        if np.max(np.abs(q - path[-1])) > MAX_JOINT_JUMP:
            return CartesianResult(None, "discontinuous")
        path.append(q)
    c = path_collision(world, path)
    if c is not None:
        return CartesianResult(None, "collision", c)
    return CartesianResult(path)
