"""Delete-relaxation heuristics: h_max, h_add and h_FF (with helpful actions).

All three run a generalised Dijkstra over the relaxed task (`RelaxedTask`): facts true in the
state cost 0; a relaxed operator becomes reachable when all its precondition facts are, at cost
``combine(pre costs) + cost`` (``combine`` = max for h_max, sum for h_add). The search stops once
every goal fact is settled.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass

from afp_pddl.planning.deadline import NO_DEADLINE, Deadline
from afp_pddl.planning.task import Task, bit_list, bits

INF = math.inf


@dataclass
class RelaxedTask:
    """The delete relaxation of a task, as flat lists indexed by relaxed-operator number.

    One relaxed operator per operator (its unconditional adds) plus one per conditional effect
    (precondition = operator precondition plus effect condition, adds = the effect's adds).
    """

    n_facts: int
    pre: list[tuple[int, ...]]
    pre_mask: list[int]
    add: list[tuple[int, ...]]
    cost: list[float]
    op: list[int]
    pre_of: list[list[int]]
    no_pre: list[int]
    goals: list[tuple[int, ...]]

    @classmethod
    def from_task(cls, task: Task, deadline: Deadline = NO_DEADLINE, *,
                  negated: Callable[[int], int] | None = None,
                  n_facts: int | None = None) -> RelaxedTask:
        """The relaxation of ``task``; raises `TimeLimitReached` once ``deadline`` passed.

        ``negated`` compiles negative literals into positive facts: it maps a mask of facts to
        the mask of their "not f" facts (numbered from ``len(task.facts)`` up to ``n_facts``),
        which then join the preconditions and goals where f must be false and the adds where f
        is deleted. Without it negative literals are dropped, as the delete relaxation does."""
        task.prepare(deadline)
        neg = negated or (lambda _mask: 0)
        pre, pre_mask, add, cost, op_of = [], [], [], [], []

        def push(p: int, a: int, c: float, i: int) -> None:
            if not a:
                return
            pre.append(tuple(bit_list(p)))
            pre_mask.append(p)
            add.append(tuple(bit_list(a)))
            cost.append(c)
            op_of.append(i)

        for op in task.operators:
            if not op.index & 1023:
                deadline.check()
            op_pre, op_neg = op.pre or 0, op.neg or 0  # prepared: every mask is an int
            push(op_pre | neg(op_neg), (op.add or 0) | neg(op.delete or 0), op.cost, op.index)
            for c in op.cond:
                push(op_pre | c.pre | neg(op_neg | c.neg), c.add | neg(c.delete), op.cost,
                     op.index)
        n = len(task.facts) if n_facts is None else n_facts
        pre_of: list[list[int]] = [[] for _ in range(n)]
        no_pre = []
        for r, p in enumerate(pre):
            if not r & 4095:
                deadline.check()
            if not p:
                no_pre.append(r)
            for f in p:
                pre_of[f].append(r)
        goals = [tuple(bit_list(pos | neg(gneg))) for pos, gneg in task.goals]
        return cls(n, pre, pre_mask, add, cost, op_of, pre_of, no_pre, goals)


def relaxed_costs(rt: RelaxedTask, state: int, use_max: bool, costs: list[float] | None = None
                  ) -> tuple[list[float], list[int]]:
    """Fact costs under h_max (``use_max``) or h_add, and each fact's best supporter (-1: none).

    ``costs`` overrides the relaxed operators' costs (LM-cut uses it). Stops when every goal
    fact is settled; unsettled facts may keep an over-estimate (or inf).
    """
    n = rt.n_facts
    op_cost = rt.cost if costs is None else costs
    cost = [INF] * n
    sup = [-1] * n
    counter = [len(p) for p in rt.pre]
    acc = [0.0] * len(rt.pre)
    pre_of, add = rt.pre_of, rt.add
    goal_fact = bytearray(n)
    for g in rt.goals:
        for f in g:
            goal_fact[f] = 1
    pending = sum(goal_fact)
    heap: list[tuple[float, int]] = []
    for f in bits(state):
        cost[f] = 0
        heap.append((0, f))
    for r in rt.no_pre:
        v = op_cost[r]
        for a in add[r]:
            if v < cost[a]:
                cost[a] = v
                sup[a] = r
                heapq.heappush(heap, (v, a))
    heapq.heapify(heap)
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        c, f = pop(heap)
        if c > cost[f]:
            continue
        if goal_fact[f]:
            goal_fact[f] = 0
            pending -= 1
            if not pending:
                break
        for r in pre_of[f]:
            if use_max:
                counter[r] -= 1
                if counter[r]:
                    continue
                v = c + op_cost[r]
            else:
                acc[r] += c
                counter[r] -= 1
                if counter[r]:
                    continue
                v = acc[r] + op_cost[r]
            for a in add[r]:
                if v < cost[a]:
                    cost[a] = v
                    sup[a] = r
                    push(heap, (v, a))
    return cost, sup


def _goal_value(rt: RelaxedTask, cost: list[float], use_max: bool) -> tuple[float, int]:
    """(value, index of the best goal disjunct) from fact costs."""
    best, best_i = INF, -1
    for i, g in enumerate(rt.goals):
        v = max((cost[f] for f in g), default=0) if use_max else sum(cost[f] for f in g)
        if v < best:
            best, best_i = v, i
    return best, best_i


class HMax:
    """h_max: the costliest goal fact under max-propagation. Admissible and consistent."""

    admissible = True

    def __init__(self, task: Task, deadline: Deadline = NO_DEADLINE):
        self.task = task
        self.relaxed = RelaxedTask.from_task(task, deadline)

    def __call__(self, state: int) -> float:
        cost, _ = relaxed_costs(self.relaxed, state, use_max=True)
        return _goal_value(self.relaxed, cost, True)[0]


class HAdd:
    """h_add: the sum of the goal facts' additive costs. Not admissible; good for GBFS."""

    admissible = False

    def __init__(self, task: Task, deadline: Deadline = NO_DEADLINE):
        self.task = task
        self.relaxed = RelaxedTask.from_task(task, deadline)

    def __call__(self, state: int) -> float:
        return self.evaluate(state)[0]

    def evaluate(self, state: int) -> tuple[float, frozenset[int]]:
        """h_add and the preferred operators (applicable best supporters on a relaxed plan)."""
        return _relaxed_plan(self.relaxed, state, want_value="hadd")


class HFF:
    """h_FF: the cost of a relaxed plan built from h_add best supporters, with helpful actions."""

    admissible = False

    def __init__(self, task: Task, deadline: Deadline = NO_DEADLINE):
        self.task = task
        self.relaxed = RelaxedTask.from_task(task, deadline)

    def __call__(self, state: int) -> float:
        return self.evaluate(state)[0]

    def evaluate(self, state: int) -> tuple[float, frozenset[int]]:
        """(h_FF, helpful operators: relaxed-plan operators applicable in ``state``)."""
        return _relaxed_plan(self.relaxed, state, want_value="hff")


def _relaxed_plan(rt: RelaxedTask, state: int, want_value: str) -> tuple[float, frozenset[int]]:
    cost, sup = relaxed_costs(rt, state, use_max=False)
    hadd, gi = _goal_value(rt, cost, False)
    if hadd == INF:
        return INF, frozenset()
    chosen: set[int] = set()
    seen: set[int] = set()
    stack = [f for f in rt.goals[gi] if not state >> f & 1]
    while stack:
        f = stack.pop()
        if f in seen:
            continue
        seen.add(f)
        r = sup[f]
        if r < 0 or r in chosen:
            continue
        chosen.add(r)
        for p in rt.pre[r]:
            if not state >> p & 1 and p not in seen:
                stack.append(p)
    helpful = frozenset(rt.op[r] for r in chosen if state & rt.pre_mask[r] == rt.pre_mask[r])
    if want_value == "hadd":
        return hadd, helpful
    ops: dict[int, float] = {}
    for r in chosen:
        ops[rt.op[r]] = rt.cost[r]
    return float(sum(ops.values())), helpful
