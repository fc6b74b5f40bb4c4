"""Sampling rounds with the real verifier: a step that a verifier seed's draws miss passes with
another round's draws, and the verifier keeps what it verified across a new seed.

The problem is a random one (`bench.random_problems`, cupboards, seed 2008) on which the
planner at seed 0 used to say "no plan" in one search; the plan beside it is what seed 1 found.
"""

from __future__ import annotations

from pathlib import Path

from afp_pddl.pddl.plan_io import parse_plan
from afp_pddl.tamp.sampling_rounds import round_seed
from afp_pddl.tamp.solve import load_problem, plan_operators, solve, verify_plan
from afp_pddl.tamp.verifier import GeometricVerifier
from geometry.motion import MotionSettings

ROOT = Path(__file__).resolve().parents[1]
DOMAIN = ROOT / "domains/pick-place/domain.pddl"
DATA = Path(__file__).parent / "data" / "rounds"


def _problem():
    return load_problem(DOMAIN, DATA / "cupboards-3-2008.pddl")


def _plan(tp):
    return plan_operators(tp, parse_plan((DATA / "cupboards-3-2008.plan").read_text()))


def test_a_plan_whose_draws_missed_passes_with_a_new_rounds_seed():
    tp = _problem()
    plan = _plan(tp)
    missed = verify_plan(tp, plan, seed=0)
    assert not missed.ok and missed.verdict is not None
    assert missed.verdict.failed_index == 13   # the retreat of a place, an arm link at a box
    with GeometricVerifier(tp.bridge, MotionSettings(seed=0), precheck=True) as ver:
        assert not ver.verify(plan).ok
        ver.reseed(round_seed(0, 1))
        again = ver.verify(plan)
    assert again.ok
    # the prefix verified before the new seed was kept: only the later steps were checked
    assert 0 < again.local_checks < len(plan)


def test_the_planner_finds_the_plan_in_a_later_round():
    """Seed 0's first two searches reject every plan; the third round's draws verify one."""
    tp = _problem()
    run = solve(tp, predictor="none", seed=0, time_limit=120, rounds=3)
    assert run.solved and run.result.stats.rounds > 1
    assert run.verified is not None and len(run.verified.step_results) == len(run.result.plan)
    assert run.result.stats.infeasible_task_plans == len(run.result.rejected)
