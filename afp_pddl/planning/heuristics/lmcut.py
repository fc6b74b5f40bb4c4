"""The landmark-cut heuristic (Helmert & Domshlak 2009): admissible, far stronger than h_max.

Repeatedly: compute h_max with precondition-choice function (the costliest precondition of each
relaxed operator), build the justification graph, find the cut between the facts reachable from
the state and the goal zone (facts from which the goal is reached through zero-cost edges), add
the cheapest cut operator's cost to h and subtract it from every operator in the cut. Stops when
h_max of the goal reaches 0. Conditional effects are relaxed operators of their own (see
`RelaxedTask`). With a disjunctive goal, LM-cut runs once per goal conjunction and returns the
minimum, which is still a lower bound.
"""

from __future__ import annotations

import heapq
import math

from afp_pddl.planning.deadline import NO_DEADLINE, Deadline
from afp_pddl.planning.heuristics.relaxation import RelaxedTask
from afp_pddl.planning.task import Task, bits

INF = math.inf


class LMCut:
    """Admissible landmark-cut heuristic over the delete relaxation."""

    admissible = True

    def __init__(self, task: Task, deadline: Deadline = NO_DEADLINE):
        self.task = task
        self.relaxed = RelaxedTask.from_task(task, deadline)
        rt = self.relaxed
        # add lists per fact for the backward goal-zone search: achievers[f] = relaxed ops adding f
        self._achievers: list[list[int]] = [[] for _ in range(rt.n_facts)]
        for r, adds in enumerate(rt.add):
            for a in adds:
                self._achievers[a].append(r)

    def __call__(self, state: int) -> float:
        best = INF
        for goal in self.relaxed.goals:
            v = self._lmcut(state, goal)
            best = min(best, v)
        return best

    # -- one goal conjunction ---------------------------------------------------------------
    def _hmax_pcf(self, state: int, costs: list[float]) -> tuple[list[float], list[int]]:
        """h_max fact costs and, per relaxed op, its precondition choice (-2: no pre, -1: not
        reached)."""
        rt = self.relaxed
        n = rt.n_facts
        cost = [INF] * n
        pcf = [-1] * len(rt.pre)
        counter = [len(p) for p in rt.pre]
        heap: list[tuple[float, int]] = []
        for f in bits(state):
            cost[f] = 0
            heap.append((0, f))
        for r in rt.no_pre:
            pcf[r] = -2
            v = costs[r]
            for a in rt.add[r]:
                if v < cost[a]:
                    cost[a] = v
                    heap.append((v, a))
        heapq.heapify(heap)
        pre_of, add = rt.pre_of, rt.add
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            c, f = pop(heap)
            if c > cost[f]:
                continue
            for r in pre_of[f]:
                counter[r] -= 1
                if counter[r]:
                    continue
                pcf[r] = f
                v = c + costs[r]
                for a in add[r]:
                    if v < cost[a]:
                        cost[a] = v
                        push(heap, (v, a))
        return cost, pcf

    def _lmcut(self, state: int, goal: tuple[int, ...]) -> float:
        rt = self.relaxed
        if all(state >> g & 1 for g in goal):
            return 0
        costs = list(rt.cost)
        h = 0.0
        cost, pcf = self._hmax_pcf(state, costs)
        while True:
            gval = max((cost[g] for g in goal), default=0)
            if gval == INF:
                return INF
            if gval == 0:
                return h
            # goal zone: the costliest goal fact (the artificial goal operator's precondition
            # choice) and every pcf of a zero-cost operator adding a goal-zone fact
            zone = bytearray(rt.n_facts)
            top = max(goal, key=cost.__getitem__)
            stack = [top]
            zone[top] = 1
            while stack:
                f = stack.pop()
                for r in self._achievers[f]:
                    p = pcf[r]
                    if costs[r] == 0 and p >= 0 and not zone[p]:
                        zone[p] = 1
                        stack.append(p)
            # forward from the state (and the artificial init feeding no-pre ops) avoiding zone
            reach = bytearray(rt.n_facts)
            cut: list[int] = []
            in_cut = set()
            frontier = [f for f in bits(state) if not zone[f]]
            for f in frontier:
                reach[f] = 1
            ops_from: dict[int, list[int]] = {}
            roots: list[int] = []
            for r, p in enumerate(pcf):
                if p >= 0:
                    ops_from.setdefault(p, []).append(r)
                elif p == -2:
                    roots.append(r)

            todo = roots  # relaxed operators whose pcf has been reached
            while todo or frontier:
                if not todo:
                    todo = list(ops_from.get(frontier.pop(), ()))
                    continue
                r = todo.pop()
                hits_zone = False
                for a in rt.add[r]:
                    if zone[a]:
                        hits_zone = True
                    elif not reach[a]:
                        reach[a] = 1
                        frontier.append(a)
                if hits_zone and r not in in_cut:
                    in_cut.add(r)
                    cut.append(r)
            if not cut:  # cannot happen for a finite positive h_max; stay safe
                return h
            m = min(costs[r] for r in cut)
            h += m
            for r in cut:
                costs[r] -= m
            self._decrease(cut, cost, pcf, costs)

    def _decrease(self, cut: list[int], cost: list[float], pcf: list[int],
                  costs: list[float]) -> None:
        """Update h_max fact costs and precondition choices after the cut operators got
        cheaper (incremental h_max, as in Fast Downward: values only ever decrease, so a
        Dijkstra from the changed operators' effects suffices; an operator's choice is re-made
        only when its chosen precondition got cheaper)."""
        rt = self.relaxed
        add, pre, pre_of = rt.add, rt.pre, rt.pre_of
        heap: list[tuple[float, int]] = []
        for r in cut:
            p = pcf[r]
            v = costs[r] + (cost[p] if p >= 0 else 0)
            for a in add[r]:
                if v < cost[a]:
                    cost[a] = v
                    heap.append((v, a))
        heapq.heapify(heap)
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            c, f = pop(heap)
            if c > cost[f]:
                continue
            for r in pre_of[f]:
                if pcf[r] != f:
                    continue  # its costliest precondition is another fact: value unchanged
                best, bv = f, c
                for q in pre[r]:
                    if cost[q] > bv:
                        best, bv = q, cost[q]
                pcf[r] = best
                v = bv + costs[r]
                for a in add[r]:
                    if v < cost[a]:
                        cost[a] = v
                        push(heap, (v, a))
