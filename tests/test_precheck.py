"""The verifier's pre-check: the local parts of every step before any motion is planned.

The local pass reaches the very states the full replay reaches; a plan that fails locally is
rejected at the step the full replay rejects, with no motion planned; a feasible plan goes on to
the same full replay; the search rejects the same steps with and without it; its states are
cached apart from the verified ones.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from afp_pddl.tamp.solve import load_problem, solve
from afp_pddl.tamp.verifier import GeometricVerifier
from geometry.motion import MotionSettings
from geometry.verify import verify
from geometry.world import World
from tests.test_verify import PLAN, SCENE

M0 = MotionSettings(seed=0)
ROOT = Path(__file__).resolve().parents[1]
DOMAIN = ROOT / "domains/pick-place/domain.pddl"


@pytest.fixture(scope="module")
def world():
    with World(SCENE) as w:
        yield w


def test_local_pass_reaches_the_states_of_the_full_replay(world):
    full = verify(SCENE, PLAN, motion=M0, world=world)
    local = verify(SCENE, PLAN, motion=replace(M0, transits=False), world=world)
    assert full.ok and local.ok
    for a, b in zip(local.step_results, full.step_results, strict=True):
        assert np.array_equal(a.state.q, b.state.q)
        assert a.state.boxes == b.state.boxes
        assert a.result.grasp == b.result.grasp


@pytest.fixture(scope="module")
def reorder2():
    """Reorder-2 planned with and without the pre-check (the `none` predictor: it verifies
    plans that fail at lower shelves, locally)."""
    tp = load_problem(DOMAIN, ROOT / "domains/pick-place/reorder-2.pddl")
    return (tp, solve(tp, predictor="none", seed=0, time_limit=120),
            solve(tp, predictor="none", seed=0, time_limit=120, precheck=False))


def test_search_with_and_without_precheck_rejects_the_same_steps(reorder2):
    _, on, off = reorder2
    assert on.solved and off.solved
    assert [op.label for op in on.result.failed_steps] == \
        [op.label for op in off.result.failed_steps]
    assert on.plan_text() == off.plan_text()
    s_on, s_off = on.result.stats, off.result.stats
    assert s_on.prechecked_task_plans == s_on.infeasible_task_plans > 0
    assert s_off.prechecked_task_plans == 0
    assert s_on.motion_planning_calls < s_off.motion_planning_calls
    assert all(v.prechecked and v.motion_calls == 0 for v in on.result.rejected)


def test_local_failure_is_rejected_where_the_full_replay_rejects_it(reorder2):
    tp, on, _ = reorder2
    with GeometricVerifier(tp.bridge, M0, cache=False, precheck=True) as v_pre, \
            GeometricVerifier(tp.bridge, M0, cache=False) as v_full:
        for rejected in on.result.rejected[:2]:
            plan = _plan_of(tp, rejected)
            pre, full = v_pre.verify(plan), v_full.verify(plan)
            assert pre.prechecked and not full.prechecked and not pre.ok and not full.ok
            assert (pre.failed_index, pre.reason, pre.detail) == \
                (full.failed_index, full.reason, full.detail)
            assert pre.motion_calls == 0 and full.motion_calls > 0
            assert pre.local_checks == full.motion_calls   # the same steps and retries
            # the pre-check's steps hold no transit or transfer
            assert all(seg.name not in ("transit", "transfer")
                       for sr in pre.result.step_results if sr.result.feasible
                       for seg in sr.result.segments)


def test_feasible_plan_goes_on_to_the_same_full_replay(reorder2):
    _, on, off = reorder2
    pre, plain = on.result.verdict, off.result.verdict
    assert pre.ok and plain.ok and not pre.prechecked
    assert pre.local_checks > 0 and plain.local_checks == 0
    for t1, t2 in zip(pre.result.trajectory, plain.result.trajectory, strict=True):
        assert len(t1) == len(t2) and all(np.array_equal(a, b) for a, b in zip(t1, t2,
                                                                                strict=True))


def test_full_replay_goes_on_from_the_prechecks_searches(reorder2):
    """A feasible plan costs the same collision checks with the pre-check as without: the full
    replay takes up each step's suspended candidate search instead of redoing its local
    parts."""
    tp, on, _ = reorder2
    counts = []
    for precheck in (True, False):
        with GeometricVerifier(tp.bridge, M0, cache=False, precheck=precheck) as v:
            n0 = v.world.n_checks
            verdict = v.verify(on.result.plan)
            assert verdict.ok
            counts.append(v.world.n_checks - n0)
    assert counts[0] == counts[1]


def test_prechecked_states_are_cached_apart_from_the_verified(reorder2):
    tp, on, _ = reorder2
    plan = _plan_of(tp, max(on.result.rejected, key=lambda r: len(r.result.step_results)))
    assert len(plan) >= 3
    with GeometricVerifier(tp.bridge, M0, precheck=True) as v:
        first = v.verify(plan)
        again = v.verify(plan)
        assert first.prechecked and again.prechecked
        assert again.local_checks < first.local_checks   # from its pre-checked prefix
        assert not v._cache                               # nothing verified: no motion


def _plan_of(tp, verdict):
    """Task operators whose geometric steps are those of `verdict` (its checked steps)."""
    task, state, ops = tp.task, tp.task.init, []
    for sr in verdict.result.step_results:
        op = next(o for o in task.applicable(state) if tp.bridge.step(o) == sr.step)
        ops.append(op)
        state = task.apply(state, op)
    return ops


def test_plan_command_takes_no_precheck():
    from afp_pddl.cli.main import build_parser

    args = ["plan", str(DOMAIN), str(ROOT / "domains/pick-place/reorder-2.pddl")]
    assert build_parser().parse_args(args).precheck is True
    assert build_parser().parse_args([*args, "--no-precheck"]).precheck is False
