"""Repairing a task plan's grasp choices by predicted feasibility.

A symbolic planner picks grasps blindly: every grasp type is the same to PDDL. `repair_plan`
keeps the plan's skeleton (the same actions on the same boxes and poses, in the same order) and
chooses, for each pick and the place of the same box that follows it, the one grasp that
maximises p(pick) * p(place), each predicted in the state the plan is in before that step. The
pair stays consistent (the place uses the grasp of its pick, as the domain's holding fact
requires) and every step stays applicable: a grasp that would make any step of the pair (or
between them) inapplicable is not considered. On a tie the plan's own grasp is kept, then the
first in the binding's order. A pick whose place is not in the plan is chosen by p(pick); a
place whose pick happened before the plan starts keeps the grasp the hand holds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from afp_pddl.planning.task import Operator
from afp_pddl.tamp.binding import ActionBinding
from afp_pddl.tamp.pddl_state import Fact, PddlReader, label
from afp_pddl.tamp.plan_scoring import DEFAULT_THRESHOLD, PlanScore, replay, score_plan
from afp_pddl.tamp.predictors import FeasibilityPredictor
from afp_pddl.tamp.query_errors import QueryError
from geometry.grasp_types import ActionKind


@dataclass(frozen=True)
class Repair:
    """A plan with its grasps chosen by p."""

    plan: tuple[str, ...]
    """The repaired plan's actions as PDDL text (same length and skeleton as the given one)."""
    changed: tuple[int, ...]
    """Indices of the steps whose grasp changed."""
    score: PlanScore
    """The repaired plan's score."""
    before: PlanScore
    """The given plan's score."""


def repair_plan(reader: PddlReader, predictor: FeasibilityPredictor, plan: Sequence[Fact], *,
                start: int | None = None, threshold: float = DEFAULT_THRESHOLD) -> Repair:
    """The plan with each pick/place pair's grasp chosen by p (see the module docstring)."""
    task, binding = reader.task, reader.bridge.binding
    start_state = task.init if start is None else start
    before = score_plan(reader, predictor, plan, start=start_state, threshold=threshold)
    steps = list(plan)
    state, k = start_state, 0
    while k < len(steps):
        ab = binding.action(steps[k][0])
        if ab is not None and ab.kind is ActionKind.PICK:
            end = _place_of(reader, steps, k, ab)
            steps[k:end + 1] = _best_pair(reader, predictor, steps[k:end + 1], state, ab,
                                          binding.action(steps[end][0]) if end > k else None)
            for fact in steps[k:end + 1]:
                state = task.apply(state, reader.operator(fact, state))
            k = end + 1
        else:
            state = task.apply(state, reader.operator(steps[k], state))
            k += 1
    changed = tuple(i for i, (a, b) in enumerate(zip(plan, steps, strict=True)) if a != b)
    score = score_plan(reader, predictor, steps, start=start_state, threshold=threshold)
    return Repair(tuple(label(f) for f in steps), changed, score, before)


def _place_of(reader: PddlReader, steps: list[Fact], k: int, pick: ActionBinding) -> int:
    """The index of the place of the box picked at step k (k itself when there is none)."""
    box = steps[k][1 + pick.object_arg]
    for j in range(k + 1, len(steps)):
        ab = reader.bridge.binding.action(steps[j][0])
        if ab is not None and steps[j][1 + ab.object_arg] == box:
            return j if ab.kind is ActionKind.PLACE else k
    return k


def _with_grasp(fact: Fact, ab: ActionBinding, grasp: str) -> Fact:
    args = list(fact[1:])
    args[ab.grasp_arg] = grasp
    return (fact[0], *args)


def _best_pair(reader: PddlReader, predictor: FeasibilityPredictor, segment: list[Fact],
               state: int, pick: ActionBinding, place: ActionBinding | None) -> list[Fact]:
    """`segment` (a pick, the steps after it, its place last if `place`) with the grasp that
    maximises p(pick) * p(place) among those that keep every step applicable."""
    own = segment[0][1 + pick.grasp_arg]
    grasps = [own] + [g for g in reader.bridge.binding.grasps if g != own]
    best: tuple[float, list[Fact]] | None = None
    for g in grasps:
        cand = list(segment)
        cand[0] = _with_grasp(cand[0], pick, g)
        if place is not None:
            cand[-1] = _with_grasp(cand[-1], place, g)
        try:
            r = replay(reader, cand, state)
        except QueryError:
            continue   # this grasp is not a ground action here, or breaks a step
        p = _p(predictor, r.before[0], r.ops[0])
        if place is not None and p > 0.0:
            p *= _p(predictor, r.before[-1], r.ops[-1])
        if best is None or p > best[0]:
            best = (p, cand)
    assert best is not None   # the plan's own grasp replays (the caller checked the plan)
    return best[1]


def _p(predictor: FeasibilityPredictor, state: int, op: Operator) -> float:
    return float(predictor.predict(state, [op])[0])
