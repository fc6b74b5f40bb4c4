"""Scoring and ranking task plans by predicted feasibility.

`score_plan` replays a plan symbolically from a start state (the initial state by default),
asks the predictor for p of each step in the state it is taken in, and sums log p: under the
predictor's independence assumption, exp(log_p) is the chance that the whole plan is
geometrically feasible. It also names the first step whose p is below a threshold, the step a
planner should reconsider first. `rank_plans` orders several plans by that log p, highest
first (ties keep the given order). A plan need not reach the goal: prefixes score too, and
`reaches_goal` says whether it does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from afp_pddl.planning.task import Operator
from afp_pddl.tamp.pddl_state import Fact, PddlReader, label
from afp_pddl.tamp.predictors import FeasibilityPredictor
from afp_pddl.tamp.query_errors import ErrorCode, QueryError

DEFAULT_THRESHOLD = 0.5
"""The p below which a step is reported as the plan's first doubtful step."""


@dataclass(frozen=True)
class PlanScore:
    """The predicted feasibility of one plan, step by step."""

    steps: tuple[str, ...]
    """The plan's actions as PDDL text."""
    p: tuple[float, ...]
    """p of each step, in the state the plan reaches before it."""
    log_p: float
    """Sum of log p over the steps; -inf when some p is 0."""
    first_below: int | None
    """Index (from 0) of the first step with p < `threshold`, or None."""
    threshold: float
    reaches_goal: bool

    @property
    def p_plan(self) -> float:
        """exp(log_p): the product of the steps' p."""
        return math.exp(self.log_p)


@dataclass(frozen=True)
class Replay:
    """A plan replayed symbolically: its operators, the state before each and at the end."""

    ops: tuple[Operator, ...]
    before: tuple[int, ...]
    end: int


def replay(reader: PddlReader, plan: Sequence[Fact], start: int) -> Replay:
    """The plan's operators and states from `start`; `not_applicable` names the first step
    whose precondition is false."""
    state, ops, before = start, [], []
    for k, fact in enumerate(plan):
        try:
            op = reader.operator(fact, state)
        except QueryError as exc:
            raise QueryError(exc.code, f"step {k}: {exc.message}", step=k) from None
        ops.append(op)
        before.append(state)
        state = reader.task.apply(state, op)
    return Replay(tuple(ops), tuple(before), state)


def score_plan(reader: PddlReader, predictor: FeasibilityPredictor, plan: Sequence[Fact], *,
               start: int | None = None, threshold: float = DEFAULT_THRESHOLD) -> PlanScore:
    """p of every step along the states the plan passes (see the module docstring)."""
    if not 0.0 <= threshold <= 1.0:
        raise QueryError(ErrorCode.BAD_REQUEST, f"threshold must be in [0, 1], got {threshold}")
    task = reader.task
    r = replay(reader, plan, task.init if start is None else start)
    p = [float(predictor.predict(s, [op])[0]) for s, op in zip(r.before, r.ops, strict=True)]
    log_p = sum(math.log(x) if x > 0.0 else -math.inf for x in p)
    below = next((k for k, x in enumerate(p) if x < threshold), None)
    return PlanScore(tuple(label(f) for f in plan), tuple(p), log_p, below, threshold,
                     task.is_goal(r.end))


@dataclass(frozen=True)
class Ranking:
    """Plans ordered by predicted feasibility."""

    order: tuple[int, ...]
    """Indices into the given plans, the most likely feasible first."""
    scores: tuple[PlanScore, ...]
    """The score of each plan, in the given order."""


def rank_plans(reader: PddlReader, predictor: FeasibilityPredictor,
               plans: Sequence[Sequence[Fact]], *, start: int | None = None,
               threshold: float = DEFAULT_THRESHOLD) -> Ranking:
    """`score_plan` of each plan and their order by log p, highest first (stable)."""
    scores = []
    for i, plan in enumerate(plans):
        try:
            scores.append(score_plan(reader, predictor, plan, start=start,
                                     threshold=threshold))
        except QueryError as exc:
            raise QueryError(exc.code, f"plan {i}: {exc.message}", step=exc.step) from None
    order = sorted(range(len(scores)), key=lambda i: -scores[i].log_p)
    return Ranking(tuple(order), tuple(scores))
