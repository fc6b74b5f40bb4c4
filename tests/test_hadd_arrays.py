"""h_add over arrays (`hadd_arrays.ArrayHAdd`) gives the heap Dijkstra's fact costs and best
supporters exactly, tie-breaks included, on states of random walks through real tasks (IPC
domains and the benchmark's 10-box pick-and-place): h_FF's relaxed plan, and so the TAMP
search's order, depends on both."""

from __future__ import annotations

import dataclasses
import random
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis.strategies import data as st_data

from afp_pddl.pddl.checks import load
from afp_pddl.planning.grounding import ground
from afp_pddl.planning.heuristics import RelaxedTask
from afp_pddl.planning.heuristics.hadd_arrays import ArrayHAdd
from afp_pddl.planning.heuristics.relaxation import _dijkstra
from afp_pddl.tamp.goal_distance import RelaxedPlanLength

ROOT = Path(__file__).resolve().parents[1]
CASES = [("benchmarks/tamp/pick-place/domain.pddl", "benchmarks/tamp/pick-place/unpack-10.pddl"),
         ("benchmarks/tamp/pick-place/domain.pddl", "benchmarks/tamp/pick-place/swap-10.pddl"),
         ("benchmarks/tamp/stockroom/domain.pddl", "benchmarks/tamp/stockroom/rack-5.pddl"),
         ("benchmarks/pddl/blocks/domain.pddl", "benchmarks/pddl/blocks/probBLOCKS-5-2.pddl"),
         ("benchmarks/pddl/gripper/domain.pddl", "benchmarks/pddl/gripper/prob01.pddl"),
         ("benchmarks/pddl/logistics00/domain.pddl",
          "benchmarks/pddl/logistics00/problogistics-4-0.pddl"),
         ("benchmarks/pddl/depot/domain.pddl", "benchmarks/pddl/depot/pfile1.pddl"),
         ("benchmarks/pddl/miconic-fulladl/domain.pddl",
          "benchmarks/pddl/miconic-fulladl/f1-0.pddl")]


def _walk_states(task, rng: random.Random, walks: int = 3, steps: int = 20) -> list[int]:
    out = []
    for _ in range(walks):
        state = task.init
        for _step in range(steps):
            out.append(state)
            ops = list(task.applicable(state))
            if not ops:
                break
            state = task.apply(state, rng.choice(ops))
    return out


@pytest.mark.parametrize("domain,problem", CASES)
def test_array_hadd_equals_the_exhaustive_dijkstra(domain, problem):
    """Every fact's cost and supporter, against a Dijkstra that runs until the queue is empty
    (no goal facts: nothing stops it early), on the plain and the compiled relaxation."""
    task = ground(*load(ROOT / domain, ROOT / problem))
    compiled = RelaxedPlanLength(task)
    rng = random.Random(0)
    checked = 0
    for rt, lift in ((RelaxedTask.from_task(task), lambda s: s),
                     (compiled.relaxed, compiled.compiled)):
        if rt.int_costs is None:
            continue
        arrays = ArrayHAdd(rt)
        exhaustive = dataclasses.replace(rt, goals=[])
        for state in _walk_states(task, rng):
            s = lift(state)
            cost, sup = arrays.costs(s)
            assert (cost, sup[:]) == _dijkstra(exhaustive, s, False, None)
            checked += 1
    assert checked >= 40


@pytest.mark.parametrize("domain,problem", CASES[:2])
def test_the_tamp_goal_distance_is_unchanged_by_the_arrays(domain, problem):
    """h_FF with the arrays on (the TAMP goal distance's default on these large tasks) and off
    gives the same relaxed plan in every state."""
    task = ground(*load(ROOT / domain, ROOT / problem))
    on, off = RelaxedPlanLength(task), RelaxedPlanLength(task)
    assert on.relaxed.arrays is not None
    off.relaxed.arrays = None
    for state in _walk_states(task, random.Random(1)):
        s = on.compiled(state)
        assert on.plan_ops(s) == off.plan_ops(s)


def test_a_task_with_zero_costs_is_refused():
    task = ground(*load(ROOT / CASES[3][0], ROOT / CASES[3][1]))
    rt = RelaxedTask.from_task(task)
    zero = dataclasses.replace(rt, cost=[0.0] * len(rt.cost))
    with pytest.raises(ValueError, match="integer"):
        ArrayHAdd(zero)
    zero.use_arrays()
    assert zero.arrays is None


def _random_relaxed(data) -> tuple[RelaxedTask, int]:
    """A random delete relaxation (facts, operators with precondition and add sets, integer
    costs, some without preconditions, some facts without achievers) and a random state."""
    from hypothesis import strategies as st

    n = data.draw(st.integers(1, 14))
    fact = st.integers(0, n - 1)
    n_ops = data.draw(st.integers(0, 24))
    pre, add, cost = [], [], []
    for _ in range(n_ops):
        pre.append(tuple(sorted(set(data.draw(st.lists(fact, max_size=4))))))
        add.append(tuple(sorted(set(data.draw(st.lists(fact, min_size=1, max_size=3))))))
        cost.append(float(data.draw(st.integers(1, 3))))
    pre_of: list[list[int]] = [[] for _ in range(n)]
    for r, p in enumerate(pre):
        for f in p:
            pre_of[f].append(r)
    rt = RelaxedTask(n, pre, [sum(1 << f for f in p) for p in pre], add, cost,
                     list(range(n_ops)), pre_of, [r for r, p in enumerate(pre) if not p], [])
    state = sum(1 << f for f in set(data.draw(st.lists(fact, max_size=n))))
    return rt, state


@settings(max_examples=300, deadline=None)
@given(data=st_data())
def test_array_hadd_equals_the_dijkstra_on_random_relaxations(data):
    rt, state = _random_relaxed(data)
    cost, sup = ArrayHAdd(rt).costs(state)
    assert (cost, sup[:]) == _dijkstra(rt, state, False, None)
