"""The K* top-k planner for real (kstar-planner, Fast Downward inside): its plans of the STRIPS
pick/place problems, their ranking by AFP-Net, and `afp-pddl plan --task-planner kstar`."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

from afp_pddl.cli.main import main
from afp_pddl.errors import InputError
from afp_pddl.external.feasibility import PlanFeasibility
from afp_pddl.pddl.checks import load
from afp_pddl.pddl.plan_io import parse_plan
from afp_pddl.planning.validate import validate_plan
from afp_pddl.tamp.predictors import make_predictor
from afp_pddl.tamp.solve import load_problem

pytest.importorskip("kstar_planner")

from afp_pddl.external.kstar_topk import kstar_topk  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
STRIPS = ROOT / "domains" / "pick-place-strips"
ADL = ROOT / "domains" / "pick-place"


def test_topk_plans_are_valid_in_the_adl_domain(tmp_path):
    top = kstar_topk(STRIPS / "domain.pddl", STRIPS / "swap-2.pddl", 40)
    assert len(top.plans) == 40 and not top.timed_out
    d, p = load(ADL / "domain.pddl", ADL / "swap-2.pddl")
    lengths = [len(plan) for plan in top.plans]
    assert lengths == sorted(lengths) and lengths[0] == 6  # cheapest first
    for plan in top.plans:
        check = validate_plan(d, p, parse_plan("\n".join(f"({a})" for a in plan)))
        assert check.valid, check.message()
    assert not list(tmp_path.iterdir()) and not (Path.cwd() / "output.sas").exists()


def test_kstar_refuses_the_adl_domain_by_its_file():
    with pytest.raises(InputError, match="STRIPS") as err:
        kstar_topk(ADL / "domain.pddl", ADL / "reorder-2.pddl", 5)
    assert str(err.value.location) == str(ADL / "domain.pddl")


def test_ranking_orders_by_the_product_of_p():
    tp = load_problem(STRIPS / "domain.pddl", STRIPS / "reorder-2.pddl")
    feas = PlanFeasibility(tp, make_predictor("afpnet", tp.bridge))
    top = kstar_topk(STRIPS / "domain.pddl", STRIPS / "reorder-2.pddl", 30)
    plans = [[feas.operator(a.split()[0], a.split()[1:]) for a in plan] for plan in top.plans]
    ranked = feas.rank(plans)
    assert sorted(i for i, _ in ranked) == list(range(30))
    scores = [s for _, s in ranked]
    assert scores == sorted(scores, reverse=True)
    for i, log_p in ranked[:3] + ranked[-3:]:
        assert log_p == pytest.approx(sum(math.log(max(p, 1e-9)) for p in feas.step_p(plans[i])))
    # the best plan believes in every step; a grasp from behind the box (the robot's rear side
    # of it faces away from the robot) makes the worst
    assert min(feas.step_p(plans[ranked[0][0]])) > 0.5
    assert {op.args[1] for op in plans[ranked[-1][0]]} == {"rear"}


@pytest.mark.slow
def test_plan_command_with_kstar(tmp_path, capsys):
    stats = tmp_path / "s.json"
    rc = main(["plan", str(STRIPS / "domain.pddl"), str(STRIPS / "swap-2.pddl"),
               "--task-planner", "kstar", "--predictor", "afpnet", "--top-k", "20",
               "--stats", str(stats)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    d, p = load(ADL / "domain.pddl", ADL / "swap-2.pddl")
    assert validate_plan(d, p, parse_plan(cap.out)).valid
    assert "task planner             kstar" in cap.err
    import json
    s = json.loads(stats.read_text())
    assert s["status"] == "solved" and s["task_planner"] == "kstar" and s["kstar_calls"] >= 1


@pytest.mark.parametrize("extra, message", [
    (["--top-k", "0"], "--top-k: must be at least 1"),
    (["--symbolic"], "needs a scene"),
])
def test_bad_external_options_are_bad_input(capsys, extra, message):
    rc = main(["plan", str(STRIPS / "domain.pddl"), str(STRIPS / "swap-2.pddl"),
               "--task-planner", "kstar", *extra])
    assert rc == 2 and message in capsys.readouterr().err


def test_a_missing_extra_says_how_to_install_it(monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "kstar_planner" else real(name, *a))
    rc = main(["plan", str(STRIPS / "domain.pddl"), str(STRIPS / "swap-2.pddl"),
               "--task-planner", "kstar"])
    err = capsys.readouterr().err
    assert rc == 2 and 'pip install -e ".[planners]"' in err and "Traceback" not in err
