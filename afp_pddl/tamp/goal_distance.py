"""Goal distances of symbolic states for the TAMP search's cost.

`GoalCount` is the number of unsatisfied goal atoms. `RelaxedPlanLength` is h_FF, the length of
a delete-relaxed plan, on the task with its negative preconditions compiled into facts of their
own: for every fact f that some precondition or goal wants false, a fact "not f" holds where f
does not, an operator that deletes f adds "not f", and a precondition `(not f)` becomes "not f".
Without that compilation the relaxation drops negative preconditions, and in a domain whose
place requires `(forall (?o) (not (at ?o ?p)))` it could not see that a pose must be cleared:
the compiled h_FF counts the pick of a blocker that the goal count misses, and it counts a pick
of a misplaced box as progress (only its place remains), so a goal-directed pick no longer
costs as much as a detour.
"""

from __future__ import annotations

import heapq
import math
from typing import Protocol

import numpy as np

from afp_pddl.planning.heuristics import RelaxedTask
from afp_pddl.planning.heuristics.hadd_arrays import state_bits
from afp_pddl.planning.heuristics.relaxation import relaxed_costs
from afp_pddl.planning.task import Task, bit_list

HEURISTICS = ("goals", "ff")
"""The goal distances that `make_goal_distance` builds, by name."""


class GoalDistance(Protocol):
    def __call__(self, state: int) -> float:
        """The estimated number of steps from `state` to a goal (`math.inf`: none reachable)."""


class GoalCount:
    """The number of unsatisfied goal atoms (minimum over goal disjuncts)."""

    def __init__(self, task: Task) -> None:
        self.task = task

    def __call__(self, state: int) -> float:
        return float(self.task.unsatisfied_goals(state))


class RelaxedPlanLength:
    """h_FF of the task with negative preconditions compiled into positive facts (see the
    module docstring); values are kept by state, since many paths reach the same state."""

    def __init__(self, task: Task) -> None:
        task.prepare()
        self.task = task
        negated = 0
        for op in task.operators:
            negated |= op.neg or 0  # prepared: every mask is an int
            for c in op.cond:
                negated |= c.neg
        for _pos, neg in task.goals:
            negated |= neg
        self.negated = bit_list(negated)
        n = len(task.facts)
        self.comp = {f: n + j for j, f in enumerate(self.negated)}
        self.negated_index = np.array(self.negated, dtype=np.intp)
        self.relaxed = RelaxedTask.from_task(task, negated=self._mask,
                                             n_facts=n + len(self.negated))
        self.relaxed.use_arrays()
        self.add_of: list[list[int]] = [[] for _ in range(self.relaxed.n_facts)]
        for r, adds in enumerate(self.relaxed.add):
            for f in adds:
                self.add_of[f].append(r)
        self.memo: dict[int, float] = {}
        self.costs: list[float] | None = None  # the relaxed costs, once an operator is dropped

    def drop(self, index: int) -> bool:
        """Forget the task's operator `index` (no state makes it feasible): the relaxation no
        longer uses it for states not valued yet (the values kept stay: computing them again
        would cost more than their guidance loses). Whether the goal stays reachable in the
        relaxation from the task's initial state, computed afresh."""
        rt = self.relaxed
        gone = [r for r, i in enumerate(rt.op) if i == index]
        if rt.arrays is not None:  # the array passes keep their speed: the operator costs inf
            rt.arrays.op_cost[gone] = math.inf
        else:
            if self.costs is None:
                self.costs = list(rt.cost)
            for r in gone:
                self.costs[r] = math.inf
        return math.isfinite(self.plan_length(self.compiled(self.task.init)))

    def _mask(self, mask: int) -> int:
        """The "not f" facts of the facts of `mask` that have one."""
        out = 0
        for f in bit_list(mask):
            j = self.comp.get(f)
            if j is not None:
                out |= 1 << j
        return out


    def compiled(self, state: int) -> int:
        """`state` with the "not f" facts of the negated facts it lacks."""
        n = len(self.task.facts)
        if len(self.negated) >= 64:  # one array pass instead of a loop over the negated facts
            lacks = ~state_bits(state, n)[self.negated_index]
            return state | int.from_bytes(np.packbits(lacks, bitorder="little").tobytes(),
                                          "little") << n
        out = state
        for f, j in self.comp.items():
            if not state >> f & 1:
                out |= 1 << j
        return out

    def __call__(self, state: int) -> float:
        h = self.memo.get(state)
        if h is None:
            goal = self.task.is_goal(state)
            h = 0.0 if goal else self.plan_length(self.compiled(state))
            self.memo[state] = h
        return h


    def plan_length(self, state: int) -> float:
        """The cost of a relaxed plan from the compiled `state` (`plan_ops`; inf: none)."""
        ops = self.plan_ops(state, self.costs)
        return math.inf if ops is None else float(sum(ops.values()))

    def plan_ops(self, state: int, costs: list[float] | None = None
                 ) -> dict[int, float] | None:
        """A relaxed plan from the compiled `state`, as {operator index: cost}; None when the
        goal is unreachable. h_add's best supporters, extracted from the costliest open fact
        down, and a fact that an operator already in the plan achieves at its h_add cost takes
        that operator instead of another (a place chosen for a goal also frees the hand:
        counting a second place for the hand would make a pick of a misplaced box look like
        no progress). `costs` overrides the relaxed operators' costs (inf: an operator the
        relaxation may not use)."""
        rt = self.relaxed
        cost, sup = relaxed_costs(rt, state, use_max=False, costs=costs)
        best, goal = math.inf, tuple[int, ...]()
        for g in rt.goals:
            v = sum(cost[f] for f in g)
            if v < best:
                best, goal = v, g
        if best == math.inf:
            return None
        chosen: set[int] = set()
        seen = {f for f in goal if not state >> f & 1}
        heap = [(-cost[f], f) for f in seen]
        heapq.heapify(heap)
        while heap:
            c, f = heapq.heappop(heap)
            r = next((r for r in self.add_of[f] if r in chosen
                      and all(cost[p] < -c for p in rt.pre[r])), sup[f])
            if r < 0 or r in chosen:
                continue
            chosen.add(r)
            for p in rt.pre[r]:
                if p not in seen and not state >> p & 1:
                    seen.add(p)
                    heapq.heappush(heap, (-cost[p], p))
        return {rt.op[r]: rt.cost[r] for r in chosen}


def make_goal_distance(name: str, task: Task) -> GoalDistance:
    """The goal distance called `name` (one of `HEURISTICS`) for `task`."""
    if name == "goals":
        return GoalCount(task)
    if name == "ff":
        return RelaxedPlanLength(task)
    raise ValueError(f"unknown goal distance {name!r}; expected one of {', '.join(HEURISTICS)}")
