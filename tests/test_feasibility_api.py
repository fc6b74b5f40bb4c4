"""The public feasibility API on the bundled Reorder-2 problem: states from PDDL atoms, checked
predictions, plan scores, ranking, grasp repair and verification, with real files, the real
AFP-Net weights where p matters and the `none` predictor where it does not."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from afp_pddl import ErrorCode, FeasibilityBridge, QueryError

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"
DOMAIN, PROBLEM = DOMAINS / "domain.pddl", DOMAINS / "reorder-2.pddl"
INIT = ["(handempty)", "(at red a-low-1)", "(at green a-up-1)"]
# a symbolic planner's plan: a top grasp of the red box, which stands under a shelf
BLIND = ["(pick red top-x a-low-1)", "(place red top-x b-up-1)",
         "(pick green front a-up-1)", "(place green front b-low-1)"]


@pytest.fixture(scope="module")
def plain():
    with FeasibilityBridge.open(DOMAIN, PROBLEM, predictor="none") as fb:
        yield fb


@pytest.fixture(scope="module")
def afp():
    with FeasibilityBridge.open(DOMAIN, PROBLEM, predictor="afpnet") as fb:
        yield fb


def _code(call) -> ErrorCode:
    with pytest.raises(QueryError) as info:
        call()
    assert info.value.message
    return info.value.code


def test_import_is_light_and_exports_the_api():
    code = ("import sys, afp_pddl; assert 'FeasibilityBridge' in afp_pddl.__all__; "
            "print(sorted(m for m in ('torch', 'pybullet', 'ompl') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_state_from_atoms_is_the_bridge_state(plain):
    s = plain.state_from_atoms(INIT)
    assert s == plain.initial_state
    assert s.pose("red") is not None and s.held is None
    held = plain.state_from_atoms(["(holding red front)", "(at green a-up-1)"])
    assert held.held.box == "red" and held.pose("red") is None


@pytest.mark.parametrize("atoms, code, words", [
    (["(at red a-low-1)", "(at red b-up-1)", "(at green a-up-1)"],
     ErrorCode.INCONSISTENT_STATE, "two poses"),
    (["(at red a-low-1)", "(at green a-low-1)"], ErrorCode.INCONSISTENT_STATE, "two boxes"),
    (["(holding red top-x)", "(at red a-low-1)", "(at green a-up-1)"],
     ErrorCode.INCONSISTENT_STATE, "also stands"),
    (["(holding red top-x)", "(holding green front)"], ErrorCode.INCONSISTENT_STATE,
     "more than one"),
    (["(at red a-low-1)"], ErrorCode.INCONSISTENT_STATE, "'green' is nowhere"),
    (["(on red green)"], ErrorCode.UNKNOWN_ATOM, "no predicate 'on'"),
    (["(at red)"], ErrorCode.UNKNOWN_ATOM, "takes 2"),
    (["(at blue a-low-1)"], ErrorCode.UNKNOWN_ATOM, "'blue'"),
    (["(at top-x a-low-1)"], ErrorCode.UNKNOWN_ATOM, "not of type box"),
    (["at red a-low-1"], ErrorCode.BAD_REQUEST, "PDDL text"),
    ("(at red a-low-1)", ErrorCode.BAD_REQUEST, "list of atoms"),
])
def test_bad_states_are_clear_errors(plain, atoms, code, words):
    with pytest.raises(QueryError) as info:
        plain.state_from_atoms(atoms)
    assert info.value.code is code and words in info.value.message


def test_boxes_that_intersect_are_inconsistent(tmp_path):
    scene = (DOMAINS / "reorder-2.scene.yaml").read_text()
    path = tmp_path / "near.scene.yaml"
    path.write_text(scene.replace("a-low-2: {surface: a-low, x: 0.5, y: 0.3}",
                                  "a-low-2: {surface: a-low, x: 0.5, y: 0.2}"))
    with FeasibilityBridge.open(DOMAIN, PROBLEM, scene=path, predictor="none") as fb, \
            pytest.raises(QueryError) as info:
        fb.state_from_atoms(["(handempty)", "(at red a-low-1)", "(at green a-low-2)"])
    assert info.value.code is ErrorCode.INCONSISTENT_STATE
    assert "intersects" in info.value.message


@pytest.mark.parametrize("action, code", [
    ("(pick red top-x b-up-1)", ErrorCode.NOT_APPLICABLE),     # red is not there
    ("(place red front b-up-1)", ErrorCode.NOT_APPLICABLE),    # nothing held
    ("(pick red top-x)", ErrorCode.UNKNOWN_ACTION),
    ("(fly red)", ErrorCode.UNKNOWN_ACTION),
    ("(pick red sideways a-low-1)", ErrorCode.UNKNOWN_ACTION),
    ("pick red", ErrorCode.BAD_REQUEST),
])
def test_bad_actions_are_clear_errors(plain, action, code):
    assert _code(lambda: plain.predict(INIT, [action])) is code


def test_applicability_check_on_a_box_state_and_skipping_it(plain):
    s = plain.state_from_atoms(["(holding red front)", "(at green a-up-1)"])
    assert plain.predict(s, ["(place red front b-up-1)"]) == [1.0]
    assert _code(lambda: plain.predict(s, ["(place red top-x b-up-1)"])) \
        is ErrorCode.NOT_APPLICABLE                       # held with another grasp
    assert _code(lambda: plain.predict(s, ["(place red front a-up-1)"])) \
        is ErrorCode.NOT_APPLICABLE                       # green stands there
    assert plain.predict(INIT, ["(pick red top-x b-up-1)"], check=False) == [1.0]


def test_score_checks_each_step_and_reports_prefixes(plain):
    s = plain.score(BLIND[:2])
    assert s.p == (1.0, 1.0) and s.log_p == 0.0 and not s.reaches_goal
    assert plain.score(BLIND).reaches_goal
    with pytest.raises(QueryError) as info:
        plain.score([BLIND[0], "(place red front b-up-1)"])
    assert info.value.code is ErrorCode.NOT_APPLICABLE and info.value.step == 1


def test_afpnet_scores_ranks_and_repairs_grasps(afp):
    p_top, p_front = afp.predict(INIT, ["(pick red top-x a-low-1)", "(pick red front a-low-1)"])
    assert p_top < 0.5 < p_front   # no top grasp under a shelf
    blind = afp.score(BLIND)
    assert blind.first_below == 0 and math.isclose(blind.p[0], p_top)
    fixed = afp.repair(BLIND)
    assert fixed.changed == (0, 1)
    grasp = fixed.plan[0].split()[2]
    assert fixed.plan[1] == f"(place red {grasp} b-up-1)"       # the pick's grasp
    assert fixed.plan[2:] == tuple(BLIND[2:])                  # same skeleton
    assert fixed.score.log_p > blind.log_p and fixed.score.reaches_goal
    ranking = afp.rank([BLIND, list(fixed.plan)])
    assert ranking.order == (1, 0)


def test_verify_names_the_failure_and_accepts_the_repaired_prefix(afp):
    bad = afp.verify(BLIND[:1], seed=0)
    assert not bad.feasible and bad.failed_step == 0 and bad.reason.value == "grasp_collision"
    assert "green" in bad.collided and not bad.reaches_goal
    good = afp.verify(list(afp.repair(BLIND).plan[:2]), seed=0)
    assert good.feasible and good.failed_step is None and not good.reaches_goal
    assert len(good.trajectory_json()["steps"]) == 2
    assert _code(lambda: afp.verify(BLIND[1:])) is ErrorCode.NOT_APPLICABLE
    assert _code(lambda: afp.verify(BLIND, seed=-1)) is ErrorCode.BAD_REQUEST
