"""Plan files (IPC format) and the lifted plan validator."""

from __future__ import annotations

import pytest
from pddl_corpus import CORPUS

from afp_pddl.errors import InputError
from afp_pddl.pddl import load, parse_domain, parse_problem
from afp_pddl.pddl.plan_io import PlanStep, format_plan, parse_plan, read_plan, write_plan
from afp_pddl.planning.validate import validate_plan

GRIPPER = (CORPUS / "gripper" / "domain.pddl", CORPUS / "gripper" / "prob01.pddl")


def test_format_and_parse_round_trip(tmp_path):
    steps = [PlanStep("pick", ("ball1", "rooma", "left")), PlanStep("move", ("rooma", "roomb"))]
    text = format_plan(steps)
    assert text == "(pick ball1 rooma left)\n(move rooma roomb)\n; cost = 2 (unit cost)\n"
    assert parse_plan(text) == steps
    assert format_plan(steps, 42, unit_cost=False).endswith("; cost = 42 (general cost)\n")
    path = tmp_path / "p.plan"
    write_plan(path, steps, 2)
    assert read_plan(path) == steps
    assert not list(tmp_path.glob("*.tmp"))


def test_reader_is_tolerant():
    text = ("; a comment\n\n  (PICK Ball1 RoomA Left)  ; trailing\n"
            "0.000: (move rooma roomb) [1.000]\n(drop ball1 roomb left)(move roomb rooma)\n"
            "; cost = 4 (unit cost)\n")
    steps = parse_plan(text, "x.plan")
    assert [s.label for s in steps] == ["(pick ball1 rooma left)", "(move rooma roomb)",
                                        "(drop ball1 roomb left)", "(move roomb rooma)"]
    assert (steps[0].loc.line, steps[0].loc.col) == (3, 3)
    assert (steps[3].loc.line, steps[3].loc.col) == (5, 24)


@pytest.mark.parametrize("text,line,col,message", [
    ("(pick a b", 1, 1, "not closed"),
    ("(pick a)\nmove a b)", 2, 1, "expected '('"),
    ("()", 1, 2, "empty plan step"),
    ("(a (b))", 1, 4, "inside a plan step"),
    ("(a b))", 1, 6, "without a matching"),
])
def test_reader_errors_are_located(text, line, col, message):
    with pytest.raises(InputError) as exc:
        parse_plan(text, "bad.plan")
    assert message in exc.value.message
    loc = exc.value.location
    assert (loc.file, loc.line, loc.col) == ("bad.plan", line, col)


def test_binary_and_missing_plan_files(tmp_path):
    (tmp_path / "bin.plan").write_bytes(b"\x00\x01\x02(a)")
    with pytest.raises(InputError, match="binary"):
        read_plan(tmp_path / "bin.plan")
    (tmp_path / "latin.plan").write_bytes(b"(caf\xe9)")
    with pytest.raises(InputError, match="UTF-8"):
        read_plan(tmp_path / "latin.plan")
    with pytest.raises(InputError, match="cannot read"):
        read_plan(tmp_path / "nope.plan")


GOOD = """(pick ball1 rooma left)
(pick ball2 rooma right)
(move rooma roomb)
(drop ball1 roomb left)
(drop ball2 roomb right)
(move roomb rooma)
(pick ball3 rooma left)
(pick ball4 rooma right)
(move rooma roomb)
(drop ball3 roomb left)
(drop ball4 roomb right)
"""


def test_valid_plan():
    domain, problem = load(*GRIPPER)
    result = validate_plan(domain, problem, parse_plan(GOOD))
    assert result.valid and result.cost == 11 and result.steps_applied == 11
    assert result.message() == "plan valid: 11 steps, cost 11"


def test_first_inapplicable_step_and_its_precondition():
    domain, problem = load(*GRIPPER)
    bad = GOOD.replace("(move rooma roomb)\n(drop ball1", "(drop ball1", 1)
    result = validate_plan(domain, problem, parse_plan(bad, "bad.plan"))
    assert not result.valid and result.failed_step == 3
    assert result.step_label == "(drop ball1 roomb left)"
    assert result.reason == "precondition not satisfied: (at-robby roomb) is false"
    assert result.message().startswith("bad.plan:3:1: step 3 (drop ball1 roomb left)")


def test_goal_atoms_left_unsatisfied():
    domain, problem = load(*GRIPPER)
    short = "".join(GOOD.splitlines(keepends=True)[:6])
    result = validate_plan(domain, problem, parse_plan(short))
    assert not result.valid and result.failed_step is None
    assert result.unsatisfied_goals == ["(at ball4 roomb)", "(at ball3 roomb)"]  # goal order
    assert "goal is not satisfied: (at ball4 roomb), (at ball3 roomb)" in result.message()


@pytest.mark.parametrize("step,reason", [
    ("(fly ball1 rooma)", "unknown action 'fly'"),
    ("(pick ball1 rooma)", "takes 3 arguments, the step gives 2"),
    ("(pick ball9 rooma left)", "unknown object 'ball9'"),
])
def test_wrong_steps(step, reason):
    domain, problem = load(*GRIPPER)
    result = validate_plan(domain, problem, parse_plan(step))
    assert not result.valid and result.failed_step == 1 and reason in result.reason


TYPED = """(define (domain t) (:requirements :adl :action-costs)
  (:types box room)
  (:predicates (at ?b - box ?r - room) (clean ?r - room) (seen ?b - box))
  (:functions (total-cost) - number (price ?r - room) - number)
  (:action look :parameters (?r - room)
    :precondition (forall (?b - box) (imply (at ?b ?r) (not (clean ?r))))
    :effect (and (forall (?b - box) (when (at ?b ?r) (seen ?b)))
                 (increase (total-cost) (price ?r)))))"""
TYPED_P = """(define (problem tp) (:domain t) (:objects b1 b2 - box r1 r2 - room)
  (:init (at b1 r1) (at b2 r2) (clean r2) (= (price r1) 5) (= (price r2) 7))
  (:goal (and (seen b1) (seen b2))) (:metric minimize (total-cost)))"""


def test_lifted_semantics_types_quantifiers_costs():
    domain, problem = parse_domain(TYPED), parse_problem(TYPED_P)
    ok = validate_plan(domain, problem, parse_plan("(look r1)"))
    assert not ok.valid and ok.unsatisfied_goals == ["(seen b2)"]
    assert ok.cost == 5  # general cost from the static function
    bad = validate_plan(domain, problem, parse_plan("(look r1)(look r2)"))
    assert bad.failed_step == 2
    assert bad.reason == ("precondition not satisfied: (at b2 r2) holds but (clean r2) is true "
                          "(for ?b = b2)")
    typed = validate_plan(domain, problem, parse_plan("(look b1)"))
    assert "not of type room" in typed.reason
