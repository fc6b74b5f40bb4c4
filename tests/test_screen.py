"""The screen: steps no state makes feasible, dropped before the TAMP search.

A goal that needs such a step ends the run at once with "no plan" and the step named; the
steps the screen drops are ones the verifier itself rejects; a goal with another way is planned
that way; a problem where the screen drops nothing is searched exactly as without it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from afp_pddl.cli.main import main
from afp_pddl.tamp.screen import StepScreen, screen_task
from afp_pddl.tamp.solve import load_problem, solve
from geometry.actions import FailureReason, check_action
from geometry.alone_checks import never_pickable_alone, never_placeable_after
from geometry.bullet import p
from geometry.grasp_types import GraspType
from geometry.grasps import graspable
from geometry.robot import HOME_Q, Panda
from geometry.scene import Box, Pose
from geometry.scene_checks import never_feasible
from geometry.world import World

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks/tamp/pick-place"
DATA = Path(__file__).resolve().parent / "data/screen"


@pytest.fixture(scope="module")
def robot():
    client = p.connect(p.DIRECT)
    yield Panda(client)
    p.disconnect(client)


def test_a_goal_that_needs_an_unreachable_pick_ends_at_once(capsys):
    rc = main(["plan", str(BENCH / "domain.pddl"), str(BENCH / "infeasible-reach-2.pddl"),
               "--predictor", "afpnet"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "red: no grasp type can pick it at its start pose far (no_ik for 6)" in err
    assert "expanded nodes               0" in err
    assert "infeasible task plans        0" in err


def test_a_box_too_wide_for_every_grasp_type_is_named(capsys):
    tp = load_problem(BENCH / "domain.pddl", BENCH / "infeasible-wide-2.pddl")
    run = solve(tp, predictor="none")
    assert not run.solved and run.result.stats.expanded_nodes == 0
    assert {d.reason for d in run.screen.dropped} == {FailureReason.NOT_GRASPABLE}
    assert "orange: no grasp type can pick it at its start pose table-1 (not_graspable for 6)" \
        in run.explain()


def test_the_steps_dropped_are_ones_the_verifier_rejects():
    tp = load_problem(BENCH / "domain.pddl", BENCH / "infeasible-reach-2.pddl")
    screen = screen_task(tp.task, tp.bridge)
    assert screen.dead and screen.dropped
    picks = [d for d in screen.dropped if d.step.kind.value == "pick"]
    assert {d.step.grasp for d in picks} == set(GraspType)
    with World(tp.bridge.scene_for(tp.task.init)) as world:
        for d in picks:
            res = check_action(world, d.step.kind, d.step.box, d.step.grasp, HOME_Q)
            assert not res.feasible and res.reason is FailureReason.NO_IK


def test_a_goal_with_another_way_is_planned_that_way():
    tp = load_problem(BENCH / "domain.pddl", DATA / "either-2.pddl",
                      scene=DATA / "either-2.scene.yaml")
    run = solve(tp, predictor="none", time_limit=60)
    assert run.solved
    assert run.result.stats.screened_steps == len(run.screen.dropped) > 0
    assert all("far" in d.op.args and d.step.kind.value == "place" for d in run.screen.dropped)
    assert run.plan_text().splitlines()[-2].endswith("on-plate)")
    assert run.result.stats.infeasible_task_plans == 0


def test_where_nothing_is_dropped_the_search_is_unchanged():
    tp = load_problem(ROOT / "domains/pick-place/domain.pddl",
                      ROOT / "domains/pick-place/reorder-2.pddl")
    on = solve(tp, predictor="none", seed=0, time_limit=120)
    off = solve(tp, predictor="none", seed=0, time_limit=120, screen=False)
    assert on.solved and off.solved and on.result.stats.screened_steps == 0
    assert on.plan_text() == off.plan_text()
    assert [op.label for op in on.result.failed_steps] == \
        [op.label for op in off.result.failed_steps]
    assert on.result.stats.expanded_nodes == off.result.stats.expanded_nodes


def test_every_pick_too_wide_for_its_grasp_is_dropped_before_the_search():
    """Off the relaxed plan too: a random problem of the cupboards layout, 3 boxes, where the
    search used to build and reject a plan through ten such steps (bench.random_problems).
    A place keeps the grasp of its pick, so no place is dropped for its width."""
    tp = load_problem(ROOT / "domains/pick-place/domain.pddl", DATA / "cupboards-3.pddl")
    wide = set()
    for op in tp.task.operators:
        step = tp.bridge.step(op)
        if step is not None and step.kind.value == "pick" and not graspable(
                tp.bridge.scene.box(step.box), step.pose, step.grasp):
            wide.add(op.index)
    screen = screen_task(tp.task, tp.bridge)
    assert wide and wide <= {d.op.index for d in screen.dropped} and not screen.dead
    assert not any(d.reason is FailureReason.NOT_GRASPABLE and d.step.kind.value == "place"
                   for d in screen.dropped)
    assert not wide & {op.index for op in screen.task.operators}
    run = solve(tp, predictor="none", seed=0, time_limit=60)
    assert run.solved and "not_graspable" not in run.result.stats.failure_reasons


def test_a_place_is_judged_with_the_grasp_of_its_pick():
    """A random problem (cupboards layout, 4 boxes) whose only plans put a box down with a
    grasp type that could not pick it at the target: judged by that grasp type's width at the
    target, as a pick there would be, those places would be dropped and no plan reported."""
    tp = load_problem(ROOT / "domains/pick-place/domain.pddl", DATA / "cupboards-4.pddl")
    run = solve(tp, predictor="none", seed=0, time_limit=60)
    assert run.solved
    places = [tp.bridge.step(op) for op in run.result.plan]
    assert any(st.kind.value == "place" and not graspable(tp.bridge.scene.box(st.box),
                                                          st.pose, st.grasp)
               for st in places)


def test_a_step_the_verifier_finds_out_of_reach_is_not_tried_again():
    """A `no_ik` rejection that the screen's test confirms drops the operator everywhere."""
    tp = load_problem(ROOT / "domains/pick-place/domain.pddl", DATA / "cupboards-3.pddl")
    for seed in (0, 1):
        run = solve(tp, predictor="none", seed=seed, time_limit=60)
        assert run.solved and run.result.stats.dropped_steps >= 1
        out_of_reach = [op.label for op, v in zip(run.result.failed_steps, run.result.rejected,
                                                  strict=True)
                        if v.reason is FailureReason.NO_IK]
        assert out_of_reach and len(out_of_reach) == len(set(out_of_reach))


def _static(verdict) -> bool:
    """A rejection for want of IK, or against the fixed scene alone (no box touched)."""
    if verdict.reason is FailureReason.NO_IK:
        return True
    blocked = verdict.blocked or (verdict.collision,)
    return verdict.reason in (FailureReason.GRASP_COLLISION, FailureReason.APPROACH_COLLISION) \
        and all(c is not None and not any(n.startswith("b") and n[1:].isdigit()
                                          for n, _ in c.touching or ((c.b, 0.0),))
                for c in blocked)


def test_a_step_no_arm_posture_makes_feasible_is_not_tried_again(monkeypatch):
    """A random problem (reach layout, 4 boxes; boxes named b0..b3) with many steps at the edge
    of reach and against fixed surfaces: a pick rejected for want of IK or against the fixed
    scene alone, for which every grasp lacks IK or puts the hand into the fixed scene, is never
    verified again, nor is a place after a pick from the same pose; without those checks the
    same search rejects more plans."""
    tp = load_problem(ROOT / "domains/pick-place/domain.pddl", DATA / "reach-4.pddl")
    run = solve(tp, predictor="none", seed=0, time_limit=60)
    assert run.solved and run.result.stats.dropped_steps >= 1
    seen: set = set()
    plans = run.result.rejected
    scene = tp.bridge.scene
    with World(scene.with_placements({})) as empty:
        for op, verdict in zip(run.result.failed_steps, plans, strict=True):
            if not _static(verdict):
                continue
            res = verdict.result
            step, box = res.steps[res.failed_step], scene.box(res.steps[res.failed_step].box)
            if step.kind.value == "pick":
                key, alone = (op.index, None), never_pickable_alone(empty, box, step.pose,
                                                                   step.grasp)
            else:
                picked = res.steps[res.failed_step - 1].pose
                key = (op.index, picked)
                alone = never_placeable_after(empty, box, picked, step.pose, step.grasp)
            assert key not in seen, f"{op.label} verified again after it failed alone"
            if alone is not None:
                seen.add(key)
    assert seen
    monkeypatch.setattr(StepScreen, "alone", lambda self, step, pick_pose=None: None)
    without = solve(tp, predictor="none", seed=0, time_limit=60)
    assert without.solved
    assert len(without.result.rejected) > len(plans)


def test_the_reason_of_a_dead_problem_stays_one_short_line(tmp_path):
    """Seed 101 of the reach layout ends in the screen with dozens of steps dropped over many
    (box, kind, pose) groups: the line names the three that leave the fewest grasp types, the
    start pose first among equals, and counts the rest."""
    from bench import random_problems

    path = random_problems.write_set(tmp_path, 101, 1, layout="reach", screened=False)
    entry = yaml_entries(path)[0]
    tp = load_problem(entry["domain"], entry["problem"])
    run = solve(tp, predictor="none", seed=0)
    why = run.explain()
    assert not run.solved and run.result.stats.expanded_nodes == 0
    assert why.count(";") == 3 and why.endswith("more dropped steps")
    assert "b1: cannot pick it at its start pose p1 with front, left, right, top_x, top_y" in why


def yaml_entries(path):
    import yaml

    return yaml.safe_load(path.read_text())["problems"]


def test_never_feasible_answers_by_reach_and_width(robot):
    box = Box("b", (0.05, 0.05, 0.1))
    near, far = Pose(0.45, 0.0, 0.05, 0.0), Pose(1.0, 0.0, 0.05, 0.0)  # IK, not the bound
    assert never_feasible(robot, box, near, GraspType.TOP_X) is None
    why = never_feasible(robot, box, far, GraspType.TOP_X)
    assert why is not None and why[0] is FailureReason.NO_IK
    wide = Box("w", (0.09, 0.09, 0.1))
    why = never_feasible(robot, wide, near, GraspType.FRONT)
    assert why is not None and why[0] is FailureReason.NOT_GRASPABLE


def test_an_external_planner_also_ends_in_the_screen(capsys):
    pytest.importorskip("pyperplan")
    stock = ROOT / "benchmarks/tamp/stockroom"
    rc = main(["plan", str(stock / "domain.pddl"), str(stock / "rack-far-2.pddl"),
               "--task-planner", "pyperplan"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "jar: no grasp type can pick it at its start pose far-counter (no_ik for 6)" in err
