"""Printer: valid PDDL out, the same AST back in, readable layout."""

from __future__ import annotations

from afp_pddl.pddl import parse_domain, parse_problem, print_domain, print_problem
from afp_pddl.pddl.ast import (
    Action,
    AddEffect,
    And,
    AndEffect,
    Atom,
    Constant,
    Domain,
    FunctionAssign,
    FunctionTerm,
    IncreaseCost,
    Not,
    Problem,
    Truth,
    TypeDecl,
    TypedName,
    Variable,
)
from afp_pddl.pddl.printer import print_condition, print_effect, typed_list

ADL = """(define (domain Mixed)
  (:requirements :adl :action-costs)
  (:types object a b - object c - (either a b))
  (:constants k1 k2 - a k3)
  (:predicates (p ?x - (either a b) ?y) (q) (r ?x - c))
  (:functions (total-cost) - number (w ?x - a) - number)
  (:action act
    :parameters (?x - a ?y)
    :precondition (and (p ?x ?y) (not (q)) (or (= ?x k1) (imply (q) (r ?y)))
                       (exists (?z - c) (r ?z)) (forall (?z) (not (p ?z ?z))))
    :effect (and (forall (?z - c) (when (r ?z) (and (not (r ?z)) (q))))
                 (increase (total-cost) (w ?x)) (increase (total-cost) 0.25)))
  (:action noop))
"""


def test_adl_domain_round_trips_and_printing_is_a_fixed_point():
    domain = parse_domain(ADL)
    text = print_domain(domain)
    assert parse_domain(text) == domain
    assert print_domain(parse_domain(text)) == text


def test_type_declarations_keep_the_root_multiple_parents_and_either():
    domain = parse_domain(ADL)
    assert domain.types == (TypeDecl("object", ()), TypeDecl("a"), TypeDecl("b"),
                            TypeDecl("c", ("a", "b")))
    text = print_domain(domain)
    assert "(:types object a b - object c - a c - b)" in text


def test_typed_lists_group_by_type_and_leave_untyped_lists_bare():
    assert typed_list((TypedName("?x", ("a",)), TypedName("?y", ("a",)),
                       TypedName("?z", ("b", "c")))) == "?x ?y - a ?z - (either b c)"
    assert typed_list((TypedName("?x"), TypedName("?y"))) == "?x ?y"
    # An untyped name before a typed one must say object, or it would take the later type.
    mixed = (TypedName("k", ("object",)), TypedName("m", ("a",)))
    assert typed_list(mixed) == "k - object m - a"


def test_conditions_and_effects_print_as_pddl():
    x = Variable("?x")
    assert print_condition(And((Atom("p", (x,)), Not(Atom("q", ()))))) == "(and (p ?x) (not (q)))"
    assert print_condition(Truth()) == "(and)"
    assert print_effect(AndEffect(())) == "(and)"
    assert print_effect(IncreaseCost(3)) == "(increase (total-cost) 3)"
    assert print_effect(IncreaseCost(1e-05)) == "(increase (total-cost) 1e-05)"
    assert print_effect(IncreaseCost(FunctionTerm("d", (x, Constant("k"))))) == \
        "(increase (total-cost) (d ?x k))"


def test_long_conjunctions_break_over_lines():
    atoms = tuple(Atom("pred-with-long-name", (Variable(f"?v{i}"),)) for i in range(8))
    text = print_condition(And(atoms))
    assert text.count("\n") == 8
    assert parse_domain(print_domain(Domain(
        "d", (), (), (), (), (), (Action("a", (), And(atoms), None),)))).actions[0].precondition \
        == And(atoms)


def test_problem_round_trip_with_numbers_and_metric():
    text = """(define (problem p) (:domain mixed)
      (:objects o1 o2 - a o3)
      (:init (q) (p o1 o3) (= (w o1) 4) (= (w o2) 2.5) (= (total-cost) 0))
      (:goal (and (q) (not (p o1 o1))))
      (:metric minimize (total-cost)))"""
    problem = parse_problem(text)
    printed = print_problem(problem)
    assert parse_problem(printed) == problem
    assert "    (= (w o2) 2.5)" in printed
    assert "(:metric minimize (total-cost))" in printed


def test_problem_built_by_code_prints_valid_pddl():
    problem = Problem("gen", "mixed", (":strips",), (TypedName("o", ("a",)),),
                      (Atom("q", ()), FunctionAssign(FunctionTerm("w", (Constant("o"),)), 7)),
                      Truth())
    printed = print_problem(problem)
    again = parse_problem(printed)
    assert again.goal == And(())  # Truth prints as (and)
    assert again.init == problem.init and again.objects == problem.objects
    assert print_effect(AddEffect(Atom("q", ()))) == "(q)"
