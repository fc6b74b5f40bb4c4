"""Semantic checks: every kind of error, located at the offending token, and what passes."""

from __future__ import annotations

import re

import pytest

from afp_pddl.errors import PDDLError, PDDLUnsupportedError
from afp_pddl.pddl import (
    check_domain,
    check_problem,
    load,
    objects_by_type,
    parse_domain,
    parse_problem,
    type_hierarchy,
)

DOMAIN = """(define (domain store)
  (:requirements :typing :adl :action-costs)
  (:types area crate - surface
          depot - area
          box - crate)
  (:constants dock - depot)
  (:predicates (on ?c - crate ?s - surface) (clear ?s - surface)
               (in ?x - (either crate area) ?a - area) (home ?d - depot))
  (:functions (total-cost) - number (dist ?a ?b - area) - number)
  (:action move
    :parameters (?c - crate ?from ?to - surface)
    :precondition (and (on ?c ?from) (clear ?to) (not (= ?from ?to)))
    :effect (and (not (on ?c ?from)) (on ?c ?to) (clear ?from)
                 (increase (total-cost) 1)))
  (:action go
    :parameters (?a ?b - area)
    :precondition (forall (?c - crate) (imply (in ?c ?a) (exists (?s - surface) (on ?c ?s))))
    :effect (and (forall (?c - crate) (when (in ?c ?a) (in ?c ?b)))
                 (increase (total-cost) (dist ?a ?b)))))
"""

PROBLEM = """(define (problem p1) (:domain store)
  (:objects a1 a2 - area c1 - crate b1 - box)
  (:init (on c1 a1) (on b1 c1) (clear b1) (clear a2) (in c1 a1) (home dock)
         (= (dist a1 a2) 3) (= (dist a2 a1) 3))
  (:goal (and (on b1 a2) (in b1 dock)))
  (:metric minimize (total-cost)))
"""


def domain_error(text: str, exc=PDDLError):
    with pytest.raises(exc) as e:
        check_domain(parse_domain(text, "d.pddl"))
    return e.value


def problem_error(text: str, domain: str = DOMAIN, exc=PDDLError):
    with pytest.raises(exc) as e:
        check_problem(parse_problem(text, "p.pddl"), parse_domain(domain, "d.pddl"))
    return e.value


def at(err: PDDLError) -> tuple[int | None, int | None]:
    return err.location.line, err.location.col


def token_at(text: str, err: PDDLError) -> str:
    """The word of `text` that the error's location points at."""
    line = text.splitlines()[err.location.line - 1]
    return re.match(r"[^\s()]+|[()]", line[err.location.col - 1:]).group()


def test_a_correct_domain_and_problem_pass(tmp_path):
    check_problem(parse_problem(PROBLEM), parse_domain(DOMAIN))
    (tmp_path / "d.pddl").write_text(DOMAIN)
    (tmp_path / "p.pddl").write_text(PROBLEM)
    domain, problem = load(tmp_path / "d.pddl", tmp_path / "p.pddl")
    assert domain.name == "store" and problem.name == "p1"


def test_type_hierarchy_and_objects_by_type():
    domain = parse_domain(DOMAIN)
    h = type_hierarchy(domain)
    assert h.is_subtype("depot", "surface") and h.is_subtype("box", "object")
    assert not h.is_subtype("surface", "area")
    assert h.fits(("box",), ("crate", "area")) and not h.fits(("surface",), ("crate",))
    objs = objects_by_type(parse_problem(PROBLEM), domain)
    assert objs["area"] == ("dock", "a1", "a2")
    assert objs["crate"] == ("c1", "b1")
    assert objs["surface"] == ("dock", "a1", "a2", "c1", "b1")
    assert objs["object"] == objs["surface"]


# ----------------------------------------------------------------------------- domain errors


def test_unknown_predicate_lists_what_is_declared():
    err = domain_error(DOMAIN.replace("(clear ?to)", "(free ?to)"))
    assert err.message == "unknown predicate 'free' (declared: clear, home, in, on)"
    assert at(err) == (12, 39)
    assert err.location.file == "d.pddl"


def test_unknown_predicate_suggests_a_close_name():
    err = domain_error(DOMAIN.replace("(clear ?to)", "(claer ?to)"))
    assert err.message == "unknown predicate 'claer' (did you mean 'clear'?)"


def test_unknown_type():
    err = domain_error(DOMAIN.replace("?from ?to - surface", "?from ?to - surfce"))
    assert err.message == "unknown type 'surfce' (did you mean 'surface'?)"
    assert at(err) == (11, 41)


def test_undeclared_parent_type_is_an_implicit_subtype_of_object():
    # `surface` is only ever a parent in DOMAIN, never declared itself.
    h = type_hierarchy(parse_domain(DOMAIN))
    assert h.ancestors["surface"] == {"surface", "object"}
    assert h.ancestors["box"] == {"box", "crate", "surface", "object"}


def test_cycle_in_types():
    err = domain_error(DOMAIN.replace("box - crate)", "box - crate\n  surface - box)"))
    assert "is its own ancestor" in err.message


def test_wrong_arity():
    text = DOMAIN.replace("(on ?c ?to)", "(on ?c)")
    err = domain_error(text)
    assert err.message == ("wrong number of arguments for 'on': expected 2, got 1 "
                           "(declared at 7:17)")
    assert err.location.line == 13 and token_at(text, err) == "on"
    assert text.splitlines()[12][err.location.col - 2:].startswith("(on ?c)")


def test_free_variable():
    text = DOMAIN.replace("(clear ?from)", "(clear ?x)")
    err = domain_error(text)
    assert err.message == ("free variable '?x': not an action parameter nor bound by a "
                           "quantifier (in scope: ?c, ?from, ?to)")
    assert err.location.line == 13 and token_at(text, err) == "?x"


def test_variable_bound_by_a_quantifier_is_not_visible_outside_it():
    text = DOMAIN.replace("(exists (?s - surface) (on ?c ?s))",
                          "(and (exists (?s - surface) (on ?c ?s)) (clear ?s))")
    err = domain_error(text)
    assert "free variable '?s'" in err.message


def test_unknown_constant():
    err = domain_error(DOMAIN.replace("(not (= ?from ?to))", "(not (= ?from dok))"))
    assert err.message == "unknown object or constant 'dok' (did you mean 'dock'?)"


def test_constant_type_mismatch_respects_hierarchy_and_either():
    # dock is a depot, hence an area and a surface: fine in all of these.
    ok = DOMAIN.replace("(clear ?to)", "(clear dock) (in dock dock) (on ?c dock)")
    check_domain(parse_domain(ok))
    text = DOMAIN.replace("(clear ?to)", "(on dock ?to)")
    err = domain_error(text)
    assert err.message == ("type mismatch: 'dock' is of type depot but argument 1 of 'on' "
                           "must be of type crate")
    assert err.location.line == 12 and token_at(text, err) == "dock"


def test_variable_whose_type_can_never_fit():
    err = domain_error(DOMAIN.replace("(imply (in ?c ?a)", "(imply (home ?c)"))
    assert err.message == ("type mismatch: variable '?c' is of type crate, which can never be "
                           "argument 1 of 'home' (type depot)")
    # A supertype may narrow to the slot's type: surface ?to in a depot slot is allowed.
    check_domain(parse_domain(DOMAIN.replace("(clear ?to)", "(clear ?to) (home ?to)")))


@pytest.mark.parametrize("old, new, message", [
    ("(home ?d - depot))", "(home ?d - depot) (clear ?x))", "duplicate predicate 'clear'"),
    ("(:action go", "(:action move", "duplicate action 'move'"),
    ("(?c - crate ?from ?to - surface)", "(?c - crate ?c ?to - surface)",
     "duplicate parameter of action 'move' '?c'"),
    ("(:constants dock - depot)", "(:constants dock - depot dock)", "duplicate constant 'dock'"),
    ("(dist ?a ?b - area) - number)", "(dist ?a ?b - area) (dist))", "duplicate function 'dist'"),
    ("(forall (?c - crate)", "(forall (?c ?c - crate)", "duplicate variable of 'forall' '?c'"),
])
def test_duplicate_definitions(old, new, message):
    err = domain_error(DOMAIN.replace(old, new, 1))
    assert message in err.message and "first declared at" in err.message


def test_cost_function_checks():
    err = domain_error(DOMAIN.replace("(dist ?a ?b)))", "(dist ?a)))"))
    assert "wrong number of arguments for function 'dist'" in err.message
    err = domain_error(DOMAIN.replace("(dist ?a ?b)))", "(dst ?a ?b)))"))
    assert err.message == "unknown function 'dst' (did you mean 'dist'?)"
    err = domain_error(DOMAIN.replace("(increase (total-cost) 1)", "(increase (total-cost) -1)"))
    assert err.message == "negative action cost -1"
    err = domain_error(DOMAIN.replace("(increase (total-cost) 1)",
                                      "(increase (total-cost) (total-cost))"))
    assert "a cost cannot be '(total-cost)' itself" in err.message


def test_predicate_used_as_a_type_is_refused_as_unsupported():
    text = DOMAIN.replace("(exists (?s - surface) (on ?c ?s))", "(exists (?s - clear) (on ?c ?s))")
    err = domain_error(text, PDDLUnsupportedError)
    assert err.message.startswith("'clear' is a predicate, not a type")
    assert "write '?s - surface' and add '(clear ?s)'" in err.message
    assert err.location.line == 17 and token_at(text, err) == "clear"


def test_undeclared_requirement_is_a_warning_only(caplog):
    text = DOMAIN.replace(":typing :adl :action-costs", ":typing :action-costs")
    with caplog.at_level("WARNING"):
        check_domain(parse_domain(text))
    assert ":universal-preconditions" in caplog.text and ":conditional-effects" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING"):
        check_domain(parse_domain(DOMAIN))
    assert caplog.text == ""


# ----------------------------------------------------------------------------- problem errors


def test_problem_naming_another_domain():
    err = problem_error(PROBLEM.replace("(:domain store)", "(:domain storage)"))
    assert err.message == "problem 'p1' is for domain 'storage', but the domain given is 'store'"
    assert at(err) == (1, 31)


def test_unknown_object_in_init_and_goal():
    err = problem_error(PROBLEM.replace("(clear a2)", "(clear a3)"))
    assert err.message == "unknown object or constant 'a3' (declared: a1, a2, b1, c1, dock)"
    assert at(err) == (3, 50)
    err = problem_error(PROBLEM.replace("(on b1 a2)", "(on b1 zz)"))
    assert "unknown object or constant 'zz'" in err.message
    assert at(err) == (5, 22)


def test_object_type_mismatch_in_init():
    err = problem_error(PROBLEM.replace("(in c1 a1)", "(in c1 c1)"))
    assert err.message == ("type mismatch: 'c1' is of type crate but argument 2 of 'in' "
                           "must be of type area")
    err = problem_error(PROBLEM.replace("(home dock)", "(home a1)"))
    assert "'a1' is of type area but argument 1 of 'home' must be of type depot" in err.message


def test_unknown_type_and_duplicate_object():
    err = problem_error(PROBLEM.replace("b1 - box", "b1 - boxx"))
    assert err.message == "unknown type 'boxx' (did you mean 'box'?)"
    err = problem_error(PROBLEM.replace("c1 - crate", "c1 a1 - crate"))
    assert "duplicate object 'a1'" in err.message


def test_object_clashing_with_a_constant():
    err = problem_error(PROBLEM.replace("c1 - crate", "c1 dock - crate"))
    assert "object 'dock' is also a domain constant of type depot" in err.message
    # Re-declaring a constant with the same type is harmless.
    check_problem(parse_problem(PROBLEM.replace("b1 - box", "b1 - box dock - depot")),
                  parse_domain(DOMAIN))


def test_function_values_in_init():
    err = problem_error(PROBLEM.replace("(= (dist a2 a1) 3)",
                                        "(= (dist a2 a1) 3) (= (dist a1 a2) 4)"))
    assert "set to 3 at 4:11 and to 4 here" in err.message
    err = problem_error(PROBLEM.replace("(= (dist a2 a1) 3)", "(= (dist a2) 3)"))
    assert "wrong number of arguments for function 'dist'" in err.message


def test_goal_with_free_variable():
    err = problem_error(PROBLEM.replace("(in b1 dock)", "(in b1 ?x)"))
    assert "free variable '?x'" in err.message and "(in scope: none)" in err.message


def test_quantified_goal_passes():
    check_problem(parse_problem(PROBLEM.replace(
        "(in b1 dock)", "(forall (?c - crate) (exists (?a - area) (in ?c ?a)))")),
        parse_domain(DOMAIN))
