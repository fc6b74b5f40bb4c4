"""What the TAMP search learns from verified failures, on real problems and bridges."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from afp_pddl.tamp.failures import KNOWN_FAILURE_P, FailureMemory
from afp_pddl.tamp.search_result import Verdict
from afp_pddl.tamp.solve import load_problem, solve
from geometry.actions import FailureReason
from geometry.world import Collision

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = ROOT / "domains" / "pick-place"
BENCH = ROOT / "benchmarks" / "tamp" / "pick-place"


def _op(task, label):
    return next(op for op in task.operators if op.label == label)


def _states(tp):
    """The initial state, and the state after moving green from its start to another pose."""
    task = tp.task
    init = task.init
    pick = next(op for op in task.applicable(init) if op.label.startswith("(pick green"))
    held = task.apply(init, pick)
    place = next(op for op in task.applicable(held) if op.label.startswith("(place green"))
    return init, task.apply(held, place)


def test_a_collision_with_a_box_is_suspect_only_where_that_box_stands_there():
    tp = load_problem(DOMAINS / "domain.pddl", DOMAINS / "reorder-2.pddl")
    task = tp.task
    init, moved = _states(tp)
    red_pick = next(op for op in task.applicable(init) if op.label.startswith("(pick red"))
    assert red_pick in list(task.applicable(moved))
    memory = FailureMemory(tp.bridge)
    green = tp.bridge.boxes["green"]
    memory.record(init, red_pick, Verdict(False, 0, FailureReason.GRASP_COLLISION, "",
                                          Collision("panda_hand", green, -0.004)))
    ops = [red_pick]
    assert memory.adjust(init, ops, np.array([0.9]))[0] == KNOWN_FAILURE_P
    # green stands elsewhere now: the failure says nothing about the same pick there
    assert memory.adjust(moved, ops, np.array([0.9]))[0] == 0.9


def _move(task, state, box, src, dst):
    """`state` after picking `box` at `src` (any grasp) and placing it at `dst`."""
    pick = next(op for op in task.applicable(state) if op.label.startswith(f"(pick {box} ")
                and op.label.endswith(f" {src})"))
    held = task.apply(state, pick)
    place = next(op for op in task.applicable(held) if op.label.startswith(f"(place {box} ")
                 and op.label.endswith(f" {dst})"))
    return task.apply(held, place)


def test_a_collision_with_a_box_is_suspect_wherever_a_box_as_large_stands_in_its_place():
    """The arm that went 10 mm into green at a-low-2 goes into magenta there (at least as
    wide and as tall), not necessarily into the shorter orange, and into nothing when the
    pose is free."""
    tp = load_problem(DOMAINS / "domain.pddl", DOMAINS / "reorder-5.pddl")
    task = tp.task
    init = task.init
    red_pick = next(op for op in task.applicable(init) if op.label.startswith("(pick red "))
    memory = FailureMemory(tp.bridge)
    memory.record(init, red_pick, Verdict(False, 0, FailureReason.GRASP_COLLISION, "",
                                          Collision("panda_link6", "green", -0.010)))
    away = _move(task, init, "green", "a-low-2", "b-low-3")
    magenta_there = _move(task, away, "magenta", "a-up-1", "a-low-2")
    orange_there = _move(task, away, "orange", "a-up-2", "a-low-2")
    p = np.array([0.9])
    for state, suspect in ((init, True), (magenta_there, True), (orange_there, False),
                           (away, False)):
        assert red_pick in list(task.applicable(state))
        assert memory.adjust(state, [red_pick], p)[0] == (KNOWN_FAILURE_P if suspect else 0.9)


def test_a_step_whose_tried_configurations_a_fixed_solid_also_blocked_keeps_their_share():
    """Three arm configurations were tried and blocked: one by green alone, two by green and
    the shelf above. Where green stands, all three still are (the least p); where it is gone,
    one in three would be free, so p is scaled by 1/3."""
    tp = load_problem(DOMAINS / "domain.pddl", DOMAINS / "reorder-5.pddl")
    task = tp.task
    init = task.init
    red_pick = next(op for op in task.applicable(init) if op.label.startswith("(pick red "))
    alone = Collision("panda_link6", "green", -0.012, (("green", 0.012),))
    both = Collision("panda_link6", "green", -0.030, (("green", 0.030), ("a-up", 0.020)))
    memory = FailureMemory(tp.bridge)
    memory.record(init, red_pick, Verdict(False, 0, FailureReason.GRASP_COLLISION, "", both,
                                          blocked=(alone, both, both)))
    away = _move(task, init, "green", "a-low-2", "b-low-3")
    assert memory.adjust(init, [red_pick], np.array([0.9]))[0] == KNOWN_FAILURE_P
    assert memory.adjust(away, [red_pick], np.array([0.9]))[0] == pytest.approx(0.3)


def test_out_of_reach_is_suspect_everywhere_and_other_failures_only_in_the_same_state():
    tp = load_problem(DOMAINS / "domain.pddl", DOMAINS / "reorder-2.pddl")
    task = tp.task
    init, moved = _states(tp)
    picks = [op for op in task.applicable(init) if op.label.startswith("(pick red")]
    memory = FailureMemory(tp.bridge)
    memory.record(init, picks[0], Verdict(False, 0, FailureReason.NO_IK, ""))
    memory.record(init, picks[1], Verdict(False, 0, FailureReason.NO_PATH, ""))
    p = np.array([0.8, 0.7, 0.6])[: len(picks[:3])]
    assert list(memory.adjust(init, picks[:3], p)) == [KNOWN_FAILURE_P, KNOWN_FAILURE_P,
                                                       *p[2:]]
    assert list(memory.adjust(moved, picks[:3], p)) == [KNOWN_FAILURE_P, *p[1:]]


def test_no_plan_names_the_box_out_of_reach():
    """From the rejected plans of a search (the screen, which would end it first, is off)."""
    tp = load_problem(BENCH / "domain.pddl", BENCH / "infeasible-reach-2.pddl")
    run = solve(tp, predictor="none", seed=0, time_limit=120, screen=False)
    assert run.result.status.value == "unsolvable"
    why = run.explain()
    assert "red: no grasp type reaches it at its start pose" in why
    assert "reasons:" in why and "no_ik" in why
    assert sum(run.result.stats.failure_reasons.values()) == run.result.stats.infeasible_task_plans
