"""Delete-relaxation heuristics: h_max, h_add and h_FF (with helpful actions).

All three run a generalised Dijkstra over the relaxed task (`RelaxedTask`): facts true in the
state cost 0; a relaxed operator becomes reachable when all its precondition facts are, at cost
``combine(pre costs) + cost`` (``combine`` = max for h_max, sum for h_add). The search stops once
every goal fact is settled.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from afp_pddl.planning.deadline import NO_DEADLINE, Deadline
from afp_pddl.planning.task import Task, bit_list, bits

if TYPE_CHECKING:
    from afp_pddl.planning.heuristics.hadd_arrays import ArrayHAdd

INF = math.inf

ARRAY_MIN_OPERATORS = 1000
"""From this many relaxed operators on, h_add runs over arrays (`hadd_arrays`); below it the
heap's per-pair loop is as fast as the arrays' fixed cost per call."""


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
    pre_len: list[int] = field(init=False, repr=False)
    fire_order: list[int] = field(init=False, repr=False)
    positive_costs: bool = field(init=False, repr=False)
    int_costs: list[int] | None = field(init=False, repr=False)
    last_counts: dict[int, tuple[int, list[int]]] = field(init=False, repr=False)
    arrays: ArrayHAdd | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        """What `relaxed_costs` precomputes: the precondition counts, the operators with
        preconditions in the order a Dijkstra over the state's facts (lowest fact first)
        completes them, and whether every cost is positive (the condition of that shortcut)."""
        self.pre_len = [len(p) for p in self.pre]
        self.fire_order = sorted((r for r, p in enumerate(self.pre) if p),
                                 key=lambda r: (self.pre[r][-1], r))
        self.positive_costs = all(c > 0 for c in self.cost)
        whole = self.positive_costs and all(float(c).is_integer() for c in self.cost)
        self.int_costs = [int(c) for c in self.cost] if whole else None
        self.last_counts = {}
        self.arrays = None

    def use_arrays(self) -> None:
        """Compute h_add over arrays from now on (`hadd_arrays`) if the task has at least
        `ARRAY_MIN_OPERATORS` relaxed operators, all of integer cost."""
        if len(self.pre) >= ARRAY_MIN_OPERATORS and self.int_costs is not None:
            from afp_pddl.planning.heuristics.hadd_arrays import ArrayHAdd  # numpy, when used

            self.arrays = ArrayHAdd(self)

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
                  ) -> tuple[list[float], Sequence[int]]:
    """Fact costs under h_max (``use_max``) or h_add, and each fact's best supporter (-1: none).

    ``costs`` overrides the relaxed operators' costs (LM-cut uses it). Stops when every goal
    fact is settled; unsettled facts may keep an over-estimate (or inf).

    With the task's own costs, all positive, and a goal fact false in ``state``, the facts true
    in ``state`` are settled in bulk (`_settle_state`) instead of one heap entry each: the
    Dijkstra pops them first anyway (cost 0, nothing else costs 0), so the result, supporters
    included, is the same; most facts of a pick-and-place state are true "not f" facts, each
    a precondition of many places.

    After `RelaxedTask.use_arrays`, h_add comes from whole-array passes (`hadd_arrays`): the
    same costs and supporters, several times faster on a large task. (It is an option: the
    passes visit every false fact's operators, where the Dijkstra stops at the goal, which on
    a deep classical task may be far sooner.)
    """
    if costs is None and not use_max and rt.arrays is not None:
        return rt.arrays.costs(state)
    if costs is None and rt.positive_costs:
        return _settle_state(rt, state, use_max)
    return _dijkstra(rt, state, use_max, costs)


def _settle_state(rt: RelaxedTask, state: int, use_max: bool) -> tuple[list[float], list[int]]:
    """`relaxed_costs` with positive costs: the state's facts cost 0, each operator's counter
    starts at its preconditions false in ``state``, and the operators whose preconditions all
    hold fire in the order in which the Dijkstra would have completed them (by their highest
    precondition fact, then by number), before the search over the other facts begins."""
    n = rt.n_facts
    goal_fact = bytearray(n)
    for g in rt.goals:
        for f in g:
            goal_fact[f] = 1
    pending = sum(1 for f in range(n) if goal_fact[f] and not state >> f & 1)
    if not pending:  # a goal state: the Dijkstra stops among the state's facts
        return _dijkstra(rt, state, use_max, None)
    packed = not use_max and rt.int_costs is not None
    op_cost, add = (rt.int_costs if packed else rt.cost), rt.add
    cost: list = [INF] * n
    sup = [-1] * n
    for f in bits(state):
        cost[f] = 0
    heap: list[tuple[float, int]] = []
    push = heapq.heappush
    for r in rt.no_pre:
        v = op_cost[r]
        for a in add[r]:
            if v < cost[a]:
                cost[a] = v
                sup[a] = r
                push(heap, (v, a))
    scale = _PACK if packed else 1  # `_propagate_packed`'s numbers: counter * _PACK + 0
    counter = _open_counts(rt, state, scale)
    for r in rt.fire_order:
        if counter[r]:
            continue
        v = op_cost[r]
        for a in add[r]:
            if v < cost[a]:
                cost[a] = v
                sup[a] = r
                push(heap, (v, a))
    if not packed:
        _propagate(rt, heap, cost, sup, counter, goal_fact, pending, use_max, op_cost)
        return cost, sup
    _propagate_packed(rt, heap, cost, sup, counter, goal_fact, pending, op_cost)
    if any(c >= _PACK_LIMIT for c in cost if c != INF):
        return _dijkstra(rt, state, use_max, None)
    return [float(c) for c in cost], sup


_DIFF_LIMIT = 32
"""At most this many facts of difference from the previous state: its counts are adjusted."""


def _open_counts(rt: RelaxedTask, state: int, scale: int) -> list[int]:
    """Each operator's preconditions false in `state`, times `scale`. The states a search
    evaluates one after another are mostly siblings, a few facts apart, so the counts of the
    previous state (kept per `scale`) are adjusted fact by fact instead of recounted over
    every operator's precondition mask."""
    last = rt.last_counts.get(scale)
    diff = state ^ last[0] if last is not None else -1
    if last is not None and diff.bit_count() <= _DIFF_LIMIT:
        counter = list(last[1])
        pre_of = rt.pre_of
        for f in bits(diff):
            d = -scale if state >> f & 1 else scale
            for r in pre_of[f]:
                counter[r] += d
    else:
        off = ~state
        counter = [(m & off).bit_count() * scale for m in rt.pre_mask]
    rt.last_counts[scale] = (state, list(counter))
    return counter


_PACK = 1 << 62
"""The weight of one unsettled precondition in `_propagate_packed`'s per-operator number."""
_PACK_LIMIT = 1 << 48
"""Fact costs below this keep an operator's summed precondition costs below `_PACK` (with at
most 2^14 preconditions); a larger one sends the state back to the plain Dijkstra."""


def _propagate_packed(rt: RelaxedTask, heap: list[tuple[float, int]], cost: list,
                      sup: list[int], counter: list[int], goal_fact: bytearray, pending: int,
                      op_cost: list[int]) -> None:
    """`_propagate` for h_add with integer costs: an operator's unsettled preconditions and
    the sum of its settled ones' costs are one exact integer, counter * `_PACK` + sum, so a
    settled precondition is one addition and an operator is complete when the number drops
    below `_PACK` (then it is the sum). Fewer list operations per (fact, operator) pair, which
    is where h_add spends its time. `counter` holds these numbers (updated in place)."""
    x = counter
    pre_of, add = rt.pre_of, rt.add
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
        d = c - _PACK
        for r in pre_of[f]:
            v = x[r] + d
            x[r] = v
            if v >= _PACK:
                continue
            v += op_cost[r]
            for a in add[r]:
                if v < cost[a]:
                    cost[a] = v
                    sup[a] = r
                    push(heap, (v, a))


def _propagate(rt: RelaxedTask, heap: list[tuple[float, int]], cost: list[float],
               sup: list[int], counter: list[int], goal_fact: bytearray, pending: int,
               use_max: bool, op_cost: list[float]) -> None:
    """The Dijkstra's loop from `heap` until every goal fact is settled (see
    `relaxed_costs`); `counter[r]`: preconditions of r not yet settled."""
    acc = [0.0] * len(rt.pre)
    pre_of, add = rt.pre_of, rt.add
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
            counter[r] -= 1
            if use_max:
                if counter[r]:
                    continue
                v = c + op_cost[r]
            else:
                acc[r] += c
                if counter[r]:
                    continue
                v = acc[r] + op_cost[r]
            for a in add[r]:
                if v < cost[a]:
                    cost[a] = v
                    sup[a] = r
                    push(heap, (v, a))


def _dijkstra(rt: RelaxedTask, state: int, use_max: bool, costs: list[float] | None
              ) -> tuple[list[float], list[int]]:
    """`relaxed_costs` one heap entry per fact of ``state`` (any costs)."""
    n = rt.n_facts
    op_cost = rt.cost if costs is None else costs
    cost = [INF] * n
    sup = [-1] * n
    counter = list(rt.pre_len)
    add = rt.add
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
    _propagate(rt, heap, cost, sup, counter, goal_fact, pending, use_max, op_cost)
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
