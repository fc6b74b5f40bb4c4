"""The planner end to end on the six bundled problems: real PDDL, real PyBullet, real OMPL.

Every plan found is valid symbolically (our lifted validator) and its trajectory, re-checked
independently at 1 cm / 1 degree in a fresh world, touches nothing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from afp_pddl.pddl.plan_io import steps_of
from afp_pddl.planning.validate import validate_plan
from afp_pddl.tamp.solve import load_problem, solve
from geometry.trajectory import recheck

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"
DOMAIN = DOMAINS / "domain.pddl"
TIME_LIMIT = {"reorder-2": 60, "unpack-2": 60, "swap-2": 60,
              "reorder-5": 120, "unpack-5": 120, "swap-5": 180}


def _check_run(tp, run):
    assert run.solved, run.stats_table()
    # symbolically valid
    v = validate_plan(tp.domain, tp.problem, steps_of(run.result.plan))
    assert v.valid, v.message()
    # re-checked independently from the initial scene
    scene0 = tp.bridge.scene_for(tp.task.init)
    segments = [sr.result.segments for sr in run.verified.step_results]
    assert len(segments) == len(run.result.plan)
    assert recheck(scene0, run.verified.steps, segments) is None
    s = run.result.stats
    assert s.motion_planning_calls >= len(run.result.plan)
    assert s.plan_length == len(run.result.plan)


PROBLEMS_FAST = [("reorder-2", "none"), ("swap-2", "none"), ("swap-2", "oracle"),
                 pytest.param("unpack-2", "none", marks=pytest.mark.slow),
                 pytest.param("reorder-2", "oracle", marks=pytest.mark.slow),
                 pytest.param("reorder-5", "none", marks=pytest.mark.slow),
                 pytest.param("unpack-5", "none", marks=pytest.mark.slow)]
PROBLEMS_SLOW = [("unpack-2", "oracle"), ("swap-5", "none"), ("reorder-5", "oracle"),
                 ("unpack-5", "oracle"), ("swap-5", "oracle")]


@pytest.mark.parametrize("name,predictor", PROBLEMS_FAST)
def test_problem_solved_valid_and_collision_free(name, predictor):
    tp = load_problem(DOMAIN, DOMAINS / f"{name}.pddl")
    run = solve(tp, predictor=predictor, seed=0, time_limit=TIME_LIMIT[name])
    _check_run(tp, run)


@pytest.mark.slow
@pytest.mark.parametrize("name,predictor", PROBLEMS_SLOW)
def test_problem_solved_slow(name, predictor):
    tp = load_problem(DOMAIN, DOMAINS / f"{name}.pddl")
    run = solve(tp, predictor=predictor, seed=0, time_limit=TIME_LIMIT[name])
    _check_run(tp, run)


def test_same_seed_same_plan_and_statistics():
    tp = load_problem(DOMAIN, DOMAINS / "swap-2.pddl")
    a = solve(tp, predictor="none", seed=3, time_limit=60)
    b = solve(tp, predictor="none", seed=3, time_limit=60)
    assert [o.label for o in a.result.plan] == [o.label for o in b.result.plan]
    sa, sb = a.result.stats, b.result.stats
    assert (sa.infeasible_task_plans, sa.motion_planning_calls, sa.expanded_nodes) == \
        (sb.infeasible_task_plans, sb.motion_planning_calls, sb.expanded_nodes)


def test_prefix_cache_counts_only_new_checks():
    """Verifying a plan twice costs no motion-planning call the second time, same verdict."""
    from afp_pddl.tamp.verifier import GeometricVerifier
    from geometry.motion import MotionSettings

    tp = load_problem(DOMAIN, DOMAINS / "reorder-2.pddl")
    run = solve(tp, predictor="none", seed=0, time_limit=60)
    with GeometricVerifier(tp.bridge, MotionSettings(seed=0)) as v:
        first = v.verify(run.result.plan)
        again = v.verify(run.result.plan)
    assert first.ok and again.ok
    assert first.motion_calls >= len(run.result.plan)
    assert again.motion_calls == 0
    # the cached verdict's geometric result still covers every step, with the same paths
    assert again.result.steps == first.result.steps
    assert len(again.result.step_results) == len(run.result.plan)
    for a, b in zip(again.result.trajectory, first.result.trajectory, strict=False):
        assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
