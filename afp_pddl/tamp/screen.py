"""Steps that no state can make feasible, dropped before the TAMP search begins.

Whether the gripper's fingers fit a box's side and whether the arm reaches a hand pose at all
(inverse kinematics, which ignores obstacles) depend only on the box, the pose and the grasp
type, never on where the other boxes stand (`geometry.scene_checks.never_feasible`). A
pick or place that fails them fails in every state, so every task plan through it would be
built, verified and rejected for nothing; on a problem whose goal needs one (a box out of
reach that must move, one too wide for every grasp type), the search would reject every plan
until its symbolic space is exhausted.

The screen asks this of the steps a delete-relaxed plan from the initial state would take
(h_FF's plan on the task with its negative preconditions compiled, `goal_distance`): a step
found infeasible leaves the relaxation and the plan is extracted again, until every step of
it passes or no relaxed plan is left. Only these few steps are checked, so the screen costs a
few IK solves on a problem whose relaxed plan is feasible; the search then runs on the task
without the dropped operators (its goal distance no longer counts on them). When no relaxed
plan is left, the problem has no plan: no task plan avoids the dropped steps, and the run ends
there, with the dropped steps as its reason.

Before that, every pick whose grasp type cannot hold its box at its pose at all (the side it
closes on is wider than the opening: `geometry.grasps.graspable`, exact and without IK) is
dropped, whether or not a relaxed plan takes it: that costs a little arithmetic per operator,
where the search would otherwise build and reject a plan through each of them.

Each (kind, box, pose, grasp type) is checked once. A pick is asked whether its grasp type
holds the box there and reaches it (`geometry.scene_checks.never_feasible`); a place, which
holds the box with the grasp of its pick, whether any grasp of its type that a pick at one of
the box's poses can take reaches the target (`never_placeable`).
`StepScreen` keeps the answers, so the search can ask the same question of a step the verifier
rejected for a reason no state changes (`afp_pddl.tamp.failures`) without asking it twice.
"""

from __future__ import annotations

import math
import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from afp_pddl.planning.task import Operator, Task
from afp_pddl.tamp.goal_distance import RelaxedPlanLength
from geometry.actions import FailureReason
from geometry.grasp_types import ActionKind
from geometry.verify import Step

if TYPE_CHECKING:
    from afp_pddl.tamp.bridge import Bridge
    from afp_pddl.tamp.search_result import TampStats
    from geometry.robot import Panda
    from geometry.scene import Pose
    from geometry.world import World


@dataclass(frozen=True)
class DroppedStep:
    """An operator whose step no state makes feasible, and why."""

    op: Operator
    step: Step
    reason: FailureReason
    detail: str


@dataclass
class Screen:
    """What the screen found: the task without the dropped operators, whether the goal is
    still reachable in its relaxation (`dead`: it is not, so no plan exists), the dropped
    steps, how many distinct (box, pose, grasp type) it checked and the seconds it took.
    `goal_distance`: h_FF of `task` when nothing was dropped (the relaxation the screen
    built, for the search to reuse), else None; `steps`: its answers, for the search to ask
    more (`StepScreen`)."""

    task: Task
    dead: bool = False
    dropped: list[DroppedStep] = field(default_factory=list)
    checks: int = 0
    time: float = 0.0
    goal_distance: RelaxedPlanLength | None = None
    steps: StepScreen | None = None

    def charge(self, stats: TampStats, *, dropped: bool = True) -> None:
        """Count the screen in a run's statistics: its seconds (in the total) and, when the
        run planned on `task` (`dropped`), the steps it dropped."""
        if dropped:
            stats.screened_steps = len(self.dropped)
        stats.time_screen = self.time
        stats.time_total += self.time

    def explain(self, bridge: Bridge, most: int = 3) -> str:
        """One line on the steps dropped, grouped by box, kind and pose: 'red: no grasp type
        can pick it at its start pose far (no_ik for 6)'. The groups that leave the fewest
        grasp types come first (a box no grasp type can take or put down where it must is the
        likely reason), at most `most` of them, and a count of the rest."""
        groups: dict[tuple[str, str, str], list[DroppedStep]] = defaultdict(list)
        for d in self.dropped:
            groups[(d.step.box, d.step.kind.value, _pose_name(d.op, bridge))].append(d)
        init = bridge.state(bridge.task.init)
        n_types = len(set(bridge.binding.grasps.values()))
        parts: list[tuple[int, bool, str]] = []
        for (box, kind, pose), steps in groups.items():
            by_type = {d.step.grasp: d for d in steps}
            counts = Counter(d.reason.value for d in by_type.values())
            why = ", ".join(f"{r} for {c}" for r, c in counts.most_common())
            at = init.pose(box)
            start = at is not None and at == steps[0].step.pose
            where = f"its start pose {pose}" if start else f"pose {pose}"
            verb = "pick it at" if kind == "pick" else "put it down at"
            if len(by_type) >= n_types:
                line = f"{box}: no grasp type can {verb} {where} ({why})"
            else:
                names = ", ".join(sorted(g.value for g in by_type))
                line = f"{box}: cannot {verb} {where} with {names} ({why})"
            parts.append((-len(by_type), not start, line))
        parts.sort(key=lambda x: x[:2])  # stable: file order among equals
        lines = [line for _, _, line in parts[:most]]
        rest = sum(-n for n, _, _ in parts[most:])
        if rest:
            lines.append(f"and {rest} more dropped steps")
        return "; ".join(lines)


def _pose_name(op: Operator, bridge: Bridge) -> str:
    ab = bridge.binding.action(op.name)
    return op.args[ab.pose_arg] if ab is not None else "?"


def screen_task(task: Task, bridge: Bridge, deadline: float | None = None, *,
                robot: Panda | None = None, world: World | None = None) -> Screen:
    """Drop the operators of the initial state's relaxed plans whose step is never feasible
    (see the module docstring); stops checking at `deadline` (`time.perf_counter()`), keeping
    what it found. `robot`: an arm to solve IK with (e.g. the verifier's: IK ignores the
    world around it); None: one of its own, in a client of its own. `world`: the one its
    `StepScreen` asks `alone` in (see there; None: `alone` answers None)."""
    t0 = time.perf_counter()
    if robot is not None:
        return _screen(task, bridge, deadline, robot, t0, world)
    from geometry.bullet import c_output_silenced, p
    from geometry.robot import Panda

    with c_output_silenced():
        client = p.connect(p.DIRECT)
    try:
        return _screen(task, bridge, deadline, Panda(client), t0, world)
    finally:
        p.disconnect(client)


class StepScreen:
    """`never_feasible` of the picks of one problem's operators and `never_placeable` of its
    places, each (kind, box, pose, grasp type) asked once: (reason, detail) for a step that no
    state makes feasible, else None.

    `alone` asks a stronger question, with the hand's collisions: does every grasp the step
    could use lack an IK solution or put the hand into the fixed scene
    (`geometry.alone_checks`)? It needs `world`, a world of the problem's fixed scene that it
    may empty (the verifier's: each replay loads its own state again), and it is asked only of
    steps that a verified failure points at, as it costs tens of IK solves."""

    def __init__(self, bridge: Bridge, robot: Panda, world: World | None = None) -> None:
        self.bridge, self.robot, self.world = bridge, robot, world
        self.known: dict[tuple, tuple[FailureReason, str] | None] = {}
        self.known_alone: dict[tuple, tuple[FailureReason, str] | None] = {}

    def knows(self, step: Step) -> bool:
        return self._key(step) in self.known

    def _key(self, step: Step) -> tuple:
        if step.kind is ActionKind.PICK:  # a box of the same size: the same answer
            return (step.kind, self.bridge.scene.box(step.box).size, step.pose, step.grasp)
        return (step.kind, step.box, step.pose, step.grasp)

    def pick_poses(self, box: str) -> list[Pose]:
        """Where `box` can be picked: its start and every pose of the problem."""
        scene = self.bridge.scene
        start = [scene.placements[box]] if box in scene.placements else []
        return start + [scene.resolve(name, box) for name in self.bridge.poses.values()]

    def check(self, step: Step) -> tuple[FailureReason, str] | None:
        from geometry.scene_checks import never_feasible, never_placeable

        key = self._key(step)
        if key not in self.known:
            box = self.bridge.scene.box(step.box)
            if step.kind is ActionKind.PICK:
                why = never_feasible(self.robot, box, step.pose, step.grasp)
            else:
                why = never_placeable(self.robot, box, step.pose, step.grasp,
                                      self.pick_poses(step.box))
            self.known[key] = why
        return self.known[key]

    def alone(self, step: Step, pick_pose: Pose | None = None
              ) -> tuple[FailureReason, str] | None:
        """Why no state makes `step` feasible by what no arm posture changes (no IK, the hand
        in the fixed scene: `geometry.alone_checks`), or None if one may, or without a
        `world`. A place is asked after a pick of its box at `pick_pose` (None: the answer is
        None), as its held grasp comes from there."""
        from geometry.alone_checks import never_pickable_alone, never_placeable_after

        if self.world is None or (step.kind is ActionKind.PLACE and pick_pose is None):
            return None
        key = (self._key(step), pick_pose)
        if key not in self.known_alone:
            world, box = self.world, self.bridge.scene.box(step.box)
            world.reset(self.bridge.scene.with_placements({}))
            if step.kind is ActionKind.PICK:
                why = never_pickable_alone(world, box, step.pose, step.grasp)
            else:
                assert pick_pose is not None
                why = never_placeable_after(world, box, pick_pose, step.pose, step.grasp)
            self.known_alone[key] = why
        return self.known_alone[key]

    def dropped_step(self, op: Operator) -> DroppedStep | None:
        """The operator as a `DroppedStep` if its step is never feasible, else None."""
        step = self.bridge.step(op)
        if step is None:
            return None
        why = self.check(step)
        return None if why is None else DroppedStep(op, step, why[0], why[1])


def _unholdable(task: Task, bridge: Bridge) -> list[DroppedStep]:
    """The picks whose grasp type cannot hold their box at their pose (exact, no IK; a place
    holds the box with the grasp of its pick, whatever the target)."""
    from geometry.actions import too_wide
    from geometry.grasps import graspable

    out = []
    for op in task.operators:
        step = bridge.step(op)
        if step is None or step.kind is not ActionKind.PICK:
            continue
        box = bridge.scene.box(step.box)
        if not graspable(box, step.pose, step.grasp):
            out.append(DroppedStep(op, step, FailureReason.NOT_GRASPABLE,
                                   too_wide(box, step.pose, step.grasp)))
    return out


def _screen(task: Task, bridge: Bridge, deadline: float | None, robot: Panda, t0: float,
            world: World | None = None) -> Screen:
    h = RelaxedPlanLength(task)
    by_index = {op.index: op for op in task.operators}
    relaxed_of: dict[int, list[int]] = defaultdict(list)
    for r, i in enumerate(h.relaxed.op):
        relaxed_of[i].append(r)
    costs = list(h.relaxed.cost)
    steps = StepScreen(bridge, robot, world)
    dropped = _unholdable(task, bridge)
    for d in dropped:
        for r in relaxed_of[d.op.index]:
            costs[r] = math.inf
    gone = {d.op.index for d in dropped}
    state = h.compiled(task.init)
    dead = False
    late = task.is_goal(task.init)  # a goal at the start: nothing to screen
    while not late:
        plan = h.plan_ops(state, costs)
        if plan is None:  # with nothing dropped, the task itself has no plan: the search says so
            dead = bool(dropped)
            break
        found = False
        for i in sorted(plan):
            op = by_index[i]
            step = bridge.step(op)
            if step is None or i in gone:
                continue
            if not steps.knows(step) and deadline is not None and time.perf_counter() > deadline:
                late = True  # what was found stands; the search then meets the limit
                break
            found_step = steps.dropped_step(op)
            if found_step is None:
                continue
            found = True
            dropped.append(found_step)
            gone.add(i)
            for r in relaxed_of[i]:
                costs[r] = math.inf
        if not found:
            break
    kept = task if not gone else Task(task.name, task.facts, task.init, task.goals,
                                      tuple(op for op in task.operators
                                            if op.index not in gone), task.has_costs)
    return Screen(kept, dead, dropped, len(steps.known), time.perf_counter() - t0,
                  None if gone else h, steps)
