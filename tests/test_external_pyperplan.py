"""pyperplan for real with the feasibility bridge: its search filtered by AFP-Net's p, its plan's
grasps repaired by p, the plan verified by the motion planner; `--task-planner pyperplan`."""

from __future__ import annotations

from pathlib import Path

import pytest

from afp_pddl.cli.main import main
from afp_pddl.external.feasibility import PlanFeasibility
from afp_pddl.pddl.checks import load
from afp_pddl.pddl.plan_io import parse_plan, steps_of
from afp_pddl.planning.validate import validate_plan
from afp_pddl.tamp.predictors import make_predictor
from afp_pddl.tamp.solve import load_problem, plan_operators, verify_plan

pytest.importorskip("pyperplan")

from afp_pddl.external.pyperplan_search import PyperplanConfig, plan_pyperplan  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
STRIPS = ROOT / "domains" / "pick-place-strips"
ADL = ROOT / "domains" / "pick-place"


@pytest.fixture(scope="module")
def reorder2():
    tp = load_problem(STRIPS / "domain.pddl", STRIPS / "reorder-2.pddl")
    return tp, PlanFeasibility(tp, make_predictor("afpnet", tp.bridge))


def test_pyperplan_with_afpnet_finds_a_verified_plan(reorder2):
    tp, _ = reorder2
    run = plan_pyperplan(tp, predictor="afpnet", seed=0)
    assert run.solved and run.verified is not None
    assert run.extra["task_planner"] == "pyperplan" and run.result.stats.expanded_nodes > 0
    d, p = load(ADL / "domain.pddl", ADL / "reorder-2.pddl")
    assert validate_plan(d, p, steps_of(run.result.plan)).valid


def test_repair_chooses_grasps_by_p_and_keeps_pairs(reorder2):
    """A symbolic planner's top grasp of a box under a shelf, repaired: same skeleton, each
    pick/place pair one grasp, every step more likely feasible, and the repaired plan is
    verified feasible where the original fails."""
    tp, feas = reorder2
    text = ("(pick red top-x a-low-1)\n(place red top-x b-up-1)\n"
            "(pick green top-x a-up-1)\n(place green top-x b-low-1)\n")
    plan = plan_operators(tp, parse_plan(text))
    repaired = feas.repair(plan)
    assert [(op.name, op.args[0], op.args[2]) for op in repaired] == \
        [(op.name, op.args[0], op.args[2]) for op in plan]
    for pick, place in zip(repaired[::2], repaired[1::2], strict=True):
        assert pick.args[1] == place.args[1]
    assert sum(feas.rank([repaired])[0][1:]) > sum(feas.rank([plan])[0][1:])
    assert min(feas.step_p(repaired)) > 0.5 > min(feas.step_p(plan))
    assert not verify_plan(tp, plan, seed=0).ok
    assert verify_plan(tp, repaired, seed=0).ok


def test_a_blocked_step_is_filtered_out(reorder2):
    tp, feas = reorder2
    pick = feas.operator("pick", ["red", "front", "a-low-1"])
    assert feas.predict(tp.task.init, [pick])[0] > 0.5
    feas.block(tp.task.init, pick)
    assert feas.predict(tp.task.init, [pick]) == [0.0] and feas.is_blocked(tp.task.init, pick)
    feas.blocked.clear()


@pytest.mark.slow
def test_plan_command_with_pyperplan_and_a_heuristic_term(capsys):
    rc = main(["plan", str(STRIPS / "domain.pddl"), str(STRIPS / "swap-2.pddl"),
               "--task-planner", "pyperplan", "--predictor", "afpnet",
               "--feasibility-weight", "0.5", "--thresholds", "0.3,0"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    d, p = load(ADL / "domain.pddl", ADL / "swap-2.pddl")
    assert validate_plan(d, p, parse_plan(cap.out)).valid
    assert "task planner             pyperplan" in cap.err


def test_unknown_search_is_bad_input(reorder2):
    tp, _ = reorder2
    from afp_pddl.errors import InputError
    with pytest.raises(InputError, match="no search 'nope'"):
        plan_pyperplan(tp, predictor="none", config=PyperplanConfig(search="nope"))
