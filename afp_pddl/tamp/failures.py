"""What the TAMP search learns from verified failures, and how it explains a search that fails.

`FailureMemory` keeps each verified failure as evidence about the same step elsewhere in the
search tree, at the scope that its reason supports:

- `not_graspable`, `no_ik`: the step's box, pose and grasp type are out of the gripper's or the
  arm's reach whatever else stands where (inverse kinematics ignores obstacles), so the same
  ground action is suspect in every state;
- `grasp_collision`, `approach_collision`: the arm configurations that the check tried were
  blocked, each by the solids it went into (`ActionResult.blocked`, `Collision.touching`). A
  configuration stays blocked in another state if one of its solids is still there: a fixed
  part of the scene (a shelf, the table), the robot itself or the step's own box always are;
  a movable box is if a box stands at the same spot that is at least as large in every
  dimension, less half the contact's depth, so the contact's deepest point would still be at
  least half the depth inside it. That is the box met itself or another one as large in its
  place: the robot moves the same way to the same pose whichever box stands beside it, so the
  arm that went through green where green stood goes through blue if blue stands there;
- anything else (`no_path`, no reason given): the same action in the same geometric state.

A `not_graspable` or `no_ik` failure that the screen's own test confirms (`never`: the
problem's `screen.StepScreen`, the question it asks before the search, now of this step) makes
the action impossible (`impossible`): the search drops it from every state, as the screen would
have, instead of verifying it again wherever it is applicable. A `no_ik` failure that test does
not confirm, and a collision of the hand or held box whose every blocked configuration met only
the fixed scene, the robot or the step's own box, are asked again by what no arm posture
changes (`StepScreen.alone`, `geometry.alone_checks`: for each of 20 grasps spread over the
candidate space, no IK solution at the hand pose, or the hand in the fixed scene). If every
grasp fails so, no state makes the step feasible: a pick becomes impossible; a place, whose
held grasp comes from its pick, becomes impossible right after a pick of its box at the pose
where the failing plan picked it (`impossible_after`). A collision of an arm link, or a
straight approach or retreat out of reach, is never such proof: another posture of the arm,
from another path, may avoid it. Without that confirmation (at the very edge of reach the verifier's
random draws may miss what the screen's find), it stays a suspect like the others.

An action suspect in a state (no configuration that its failures tried would be free there,
or a failure of the first or last kind) gets p at most `KNOWN_FAILURE_P`: below every
threshold but the last, so the search tries it again only once the search-wide threshold
reaches its last level (it stays complete: the verifier may still find a grasp or a path that
the failing plan did not); a node's own, local level never goes that low. At that level (which
a level's expansion budget can bring early, `search.LEVEL_EXPANSIONS`) a suspect is admitted
like any action, and p only orders it among equal costs. Where only some of the tried
configurations would be free, p is scaled by their share: the step works there only if the
verifier finds a free configuration, and of those it tried for this step, that share would
be. (At Swap-5, seed 3, a place tried three arm configurations with blue beside its target:
all three went into blue, two of them also into a fixed plate; with blue gone, one in three
would be free, and the place, p 0.75 before, waits below the first threshold.)

`explain_failure` turns the rejected plans of a search without a plan into one line: the most
frequent failing step, and a box that no grasp type could take from its start pose.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from afp_pddl.planning.task import Operator
from geometry.actions import FailureReason
from geometry.grasp_types import ActionKind
from geometry.scene import Pose

if TYPE_CHECKING:
    from afp_pddl.tamp.bridge import Bridge
    from afp_pddl.tamp.screen import StepScreen
    from afp_pddl.tamp.search_result import TampResult, Verdict
    from geometry.state import BoxState
    from geometry.verify import Step
    from geometry.world import Collision

KNOWN_FAILURE_P = 1e-3
"""The p of an action that a verified failure speaks against (below the threshold 0.005)."""

_ANYWHERE = frozenset({FailureReason.NOT_GRASPABLE, FailureReason.NO_IK})
_LOCAL = frozenset({FailureReason.GRASP_COLLISION, FailureReason.APPROACH_COLLISION})


Need = tuple[tuple[float, ...], tuple[float, ...]] | None
"""What keeps one blocked configuration blocked: a box at a spot (`_spot`) at least this large
(`_least_size`), or None for a solid that is always there (the fixed scene, the robot itself,
the step's own box)."""


class FailureMemory:
    """Verified failures of one problem, kept per ground action (see the module docstring)."""

    def __init__(self, bridge: Bridge, never: StepScreen | None = None) -> None:
        self.bridge, self.never = bridge, never
        self.impossible_ops: set[int] = set()  # operator indices confirmed by `never`
        self._size = {b.name: tuple(b.size) for b in bridge.scene.boxes}
        self._anywhere: set[int] = set()
        # per action: every blocked arm configuration of its failures, each as the solids
        # that blocked it, with how many failures met it
        self._blocked: dict[int, Counter[tuple[Need, ...]]] = defaultdict(Counter)
        self._exact: set[tuple[int, BoxState]] = set()
        # per action: `free_share` in the states asked about since its failures last changed
        self._shares: dict[int, dict[BoxState, float]] = {}
        # per place: the poses of a pick after which it is impossible (`impossible_after`)
        self._after: dict[int, set[Pose]] = defaultdict(set)

    def record(self, state: int, op: Operator, verdict: Verdict) -> None:
        reason = _reason(verdict.reason)
        if reason in _ANYWHERE:
            self._anywhere.add(op.index)
            if self.never is not None and op.index not in self.impossible_ops:
                if self.never.dropped_step(op) is not None:
                    self.impossible_ops.add(op.index)
                else:
                    self._confirm_alone(op, verdict)
            return
        geo = self.bridge.state(state)
        if reason in _LOCAL and verdict.collision is not None:
            step = self.bridge.step(op)
            own = step.box if step is not None else None
            needs = [self._needs(c, geo, own) for c in verdict.blocked or (verdict.collision,)]
            configs = [c for c in needs if c is not None]
            if len(configs) == len(needs):
                self._blocked[op.index].update(configs)
                self._shares.pop(op.index, None)
                if not verdict.collision.arm and all(n is None for c in configs for n in c):
                    self._confirm_alone(op, verdict)  # the hand against the fixed scene
                return
        self._exact.add((op.index, geo))
        self._shares.pop(op.index, None)

    def _confirm_alone(self, op: Operator, verdict: Verdict) -> None:
        """A step that failed for want of IK or with its hand against the fixed scene: if
        every grasp it could use fails so (`StepScreen.alone`), no state makes it feasible: a
        pick becomes impossible; a place becomes impossible after a pick of its box where the
        failing plan picked it (`impossible_after`)."""
        step = self.bridge.step(op)
        if self.never is None or step is None or op.index in self.impossible_ops:
            return
        if step.kind is ActionKind.PICK:
            if self.never.alone(step) is not None:
                self.impossible_ops.add(op.index)
            return
        pick = _pick_before(verdict, step.box)
        if pick is not None and self.never.alone(step, pick.pose) is not None:
            self._after[op.index].add(pick.pose)

    def impossible_after(self, prev: Operator | None, op: Operator) -> bool:
        """Whether `op`, a place taken right after the pick `prev`, is shown infeasible in
        every state by a verified failure that `StepScreen.alone` confirmed: the box held with
        any grasp that the pick can take cannot be put down there."""
        poses = self._after.get(op.index)
        if not poses or prev is None:
            return False
        step = self.bridge.step(prev)
        return step is not None and step.kind is ActionKind.PICK and step.pose in poses

    def _needs(self, c: Collision, geo: BoxState, own: str | None) -> tuple[Need, ...] | None:
        """What blocked one configuration (`Collision.touching`, or its deepest pair's other
        solid); None if a box it touched stands nowhere in `geo` (then it is not this state's
        geometry)."""
        touching = c.touching or ((c.b, max(-c.distance, 0.0)),)
        needs: list[Need] = []
        for name, depth in touching:
            if name not in self._size or name == own:
                needs.append(None)
                continue
            pose = geo.pose(name)
            if pose is None:
                return None
            needs.append((_spot(pose, self._size[name]), _least_size(self._size[name], depth)))
        return tuple(needs)

    def impossible(self, op: Operator) -> bool:
        """Whether a verified failure of `op`, confirmed by the screen's test, shows that no
        state makes it feasible (the search then drops it everywhere)."""
        return op.index in self.impossible_ops

    def adjust(self, state: int, ops: Sequence[Operator], probs: np.ndarray) -> np.ndarray:
        out: np.ndarray | None = None
        geo: BoxState | None = None
        standing: list[tuple[tuple[float, ...], tuple[float, ...]]] = []
        for i, op in enumerate(ops):
            idx = op.index
            if idx not in self._anywhere and idx not in self._blocked and not self._exact:
                continue
            if geo is None:
                geo = self.bridge.state(state)
                standing = self._standing(geo)
            free = self.free_share(idx, geo, standing)
            if free < 1.0:
                if out is None:
                    out = np.array(probs, dtype=float)
                out[i] = min(out[i], KNOWN_FAILURE_P) if free == 0.0 else out[i] * free
        return probs if out is None else out

    def _standing(self, geo: BoxState) -> list[tuple[tuple[float, ...], tuple[float, ...]]]:
        """(spot, size) of every box standing in `geo`."""
        return [(_spot(pose, self._size[n]), self._size[n]) for n, pose in geo.placements]

    def free_share(self, idx: int, geo: BoxState, standing: list | None = None) -> float:
        """Of the arm configurations that failures of action `idx` found blocked, the share
        that nothing standing in `geo` blocks (0 for an action suspect here whatever it
        tries; 1 when no failure speaks against it here). `standing`: `_standing(geo)`, if
        the caller has it already. The share is kept per state until a new failure of the
        action changes it: the search asks about the same steps in the same states at every
        expansion of their parents and every pop of their descendants."""
        if idx in self._anywhere or (idx, geo) in self._exact:
            return 0.0
        configs = self._blocked.get(idx)
        if not configs:
            return 1.0
        known = self._shares.setdefault(idx, {})
        share = known.get(geo)
        if share is None:
            share = known[geo] = _free_share(configs, self._standing(geo) if standing is None
                                             else standing)
        return share


def _free_share(configs: Counter[tuple[Need, ...]],
                standing: list[tuple[tuple[float, ...], tuple[float, ...]]]) -> float:
    """`FailureMemory.free_share` computed: the share of `configs` (each counted as often as
    failures met it) that no box of `standing` blocks."""

    def present(need: Need) -> bool:
        if need is None:
            return True
        at, least = need
        return any(_same_spot(at, spot) and all(s >= m for s, m in zip(size, least, strict=True))
                   for spot, size in standing)

    free = sum(n for config, n in configs.items() if not any(present(need) for need in config))
    return free / configs.total()


def _pick_before(verdict: Verdict, box: str) -> Step | None:
    """The pick of `box` before the failing step of a verified plan, if there is one."""
    res = verdict.result
    if res is None or res.failed_step is None:
        return None
    steps = res.steps
    for j in range(min(res.failed_step, len(steps)) - 1, -1, -1):
        if steps[j].box == box:
            return steps[j] if steps[j].kind is ActionKind.PICK else None
    return None


def _least_size(size: tuple[float, ...], depth: float) -> tuple[float, ...]:
    """The least size of a box standing where a box of `size` was met `depth` deep that still
    holds the contact's deepest point at least half the depth inside: half the depth less in
    every dimension (a quarter on each side; on top, half, as the bottom stands on the same
    surface)."""
    sx, sy, sz = size
    return (sx - 0.5 * depth, sy - 0.5 * depth, sz - 0.5 * depth)


def _spot(pose: Pose, size: tuple[float, ...]) -> tuple[float, ...]:
    """Where a box of `size` at `pose` stands: x, y, the height of its bottom, yaw (a pose's z
    is the box's centre, so two boxes at one symbolic pose differ in z by their heights)."""
    return (pose.x, pose.y, pose.z - 0.5 * size[2], pose.yaw)


def _same_spot(a: tuple[float, ...], b: tuple[float, ...], tol: float = 1e-6) -> bool:
    return all(abs(u - v) <= tol for u, v in zip(a, b, strict=True))


def _reason(reason: object) -> FailureReason | None:
    try:
        return FailureReason(str(getattr(reason, "value", reason)))
    except ValueError:
        return None


def explain_failure(result: TampResult, bridge: Bridge | None) -> str:
    """One line on why a search found no feasible plan, from its rejected plans."""
    if not result.rejected:
        return "no task plan reached the goal" if result.stats.expanded_nodes else ""
    reasons = Counter(result.stats.failure_reasons)  # counted once, by the search
    n = len(result.rejected)
    rounds = result.stats.rounds
    parts = [f"{rounds} sampling rounds"] if rounds > 1 else []
    if bridge is not None:
        hopeless = _boxes_out_of_reach(result, bridge)
        if hopeless:
            parts.append(hopeless)
        steps = Counter(_step_words(op, bridge) for op in result.failed_steps)
        (what, count), = steps.most_common(1)
        parts.append(f"{count} of {n} rejected plans failed at {what}")
    parts.append("reasons: " + ", ".join(f"{r} {c}" for r, c in reasons.most_common()))
    return "; ".join(parts)


def _step_words(op: Operator, bridge: Bridge) -> str:
    step = bridge.step(op)
    if step is None:
        return op.label
    return f"a {step.kind.value} of {step.box}"


def _boxes_out_of_reach(result: TampResult, bridge: Bridge) -> str:
    """'crate: no grasp type reaches it at its start pose (no_ik for 6)' for each box whose
    pick failed for every grasp type at its initial pose for a reason no move can change."""
    init = bridge.state(bridge.task.init)
    failed: dict[str, dict[str, str]] = defaultdict(dict)
    for op, verdict in zip(result.failed_steps, result.rejected, strict=True):
        step = bridge.step(op)
        reason = _reason(verdict.reason)
        if step is None or step.kind is not ActionKind.PICK or reason not in _ANYWHERE:
            continue
        at = init.pose(step.box)
        if at is not None and np.allclose(at.position, step.pose.position, atol=1e-6):
            failed[step.box][step.grasp.value] = reason.value
    kinds = set(bridge.binding.grasps.values())
    lines = []
    for box, by_grasp in failed.items():
        if len(by_grasp) >= len(kinds):
            counts = Counter(by_grasp.values())
            why = ", ".join(f"{r} for {c}" for r, c in counts.most_common())
            lines.append(f"{box}: no grasp type reaches it at its start pose ({why})")
    return "; ".join(lines)
