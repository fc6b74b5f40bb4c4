"""The shortcuts of `relaxed_costs` (the state's facts settled in bulk, counts carried over from
the previous state, h_add's packed counters) give the plain Dijkstra's fact costs and best
supporters exactly, on states of random walks: h_FF and the search order depend on both."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from afp_pddl.pddl.checks import load
from afp_pddl.planning.grounding import ground
from afp_pddl.planning.heuristics import RelaxedTask
from afp_pddl.planning.heuristics.relaxation import _dijkstra, relaxed_costs
from afp_pddl.tamp.goal_distance import RelaxedPlanLength

ROOT = Path(__file__).resolve().parents[1]
CASES = [("domains/pick-place/domain.pddl", "domains/pick-place/swap-5.pddl"),
         ("benchmarks/tamp/stockroom/domain.pddl", "benchmarks/tamp/stockroom/rack-5.pddl"),
         ("benchmarks/pddl/blocks/domain.pddl", "benchmarks/pddl/blocks/probBLOCKS-5-2.pddl"),
         ("benchmarks/pddl/gripper/domain.pddl", "benchmarks/pddl/gripper/prob01.pddl")]


@pytest.mark.parametrize("domain,problem", CASES)
def test_relaxed_costs_equal_the_plain_dijkstra(domain, problem):
    task = ground(*load(ROOT / domain, ROOT / problem))
    compiled = RelaxedPlanLength(task)
    relaxations = [(RelaxedTask.from_task(task), lambda s: s),
                   (compiled.relaxed, compiled.compiled)]
    rng = random.Random(0)
    checked = 0
    for rt, lift in relaxations:
        for _walk in range(3):
            state = task.init
            for _step in range(25):
                s = lift(state)
                for use_max in (False, True):
                    assert relaxed_costs(rt, s, use_max) == _dijkstra(rt, s, use_max, None)
                    checked += 1
                ops = list(task.applicable(state))
                if not ops:
                    break
                state = task.apply(state, rng.choice(ops))
    assert checked >= 100
