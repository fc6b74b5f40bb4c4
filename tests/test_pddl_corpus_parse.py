"""Every domain and problem of the vendored IPC corpus (benchmarks/pddl) parses, checks and
round-trips."""

from __future__ import annotations

from pathlib import Path

import pytest
from pddl_corpus import CORPUS

from afp_pddl.errors import PDDLUnsupportedError
from afp_pddl.pddl import (
    check_domain,
    check_problem,
    parse_domain,
    parse_domain_file,
    parse_problem,
    parse_problem_file,
    print_domain,
    print_problem,
)
from afp_pddl.pddl.ast import (
    And,
    Atom,
    ForAll,
    FunctionAssign,
    FunctionTerm,
    IncreaseCost,
    Variable,
)

DOMAINS = sorted(p for p in CORPUS.glob("*/*.pddl") if "domain" in p.name)
PROBLEMS = sorted(p for p in CORPUS.glob("*/*.pddl") if "domain" not in p.name)


def domain_of(problem: Path) -> Path:
    """`domain.pddl` beside the problem, or `pNN-domain.pddl` (elevators)."""
    own = problem.with_name(problem.stem + "-domain.pddl")
    return own if own.exists() else problem.with_name("domain.pddl")


def test_corpus_is_there():
    assert len(DOMAINS) >= 14 and len(PROBLEMS) >= 36


@pytest.mark.parametrize("path", DOMAINS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_domain_parses_and_round_trips(path: Path):
    domain = parse_domain_file(path)
    assert domain.actions
    text = print_domain(domain)
    assert parse_domain(text) == domain
    # Printing is a fixed point after one round.
    assert print_domain(parse_domain(text)) == text


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_problem_parses_checks_and_round_trips(path: Path):
    domain = parse_domain_file(domain_of(path))
    problem = parse_problem_file(path)
    check_problem(problem, domain)
    assert problem.init and problem.goal is not None
    assert parse_problem(print_problem(problem)) == problem


def test_orig_miconic_domain_is_refused_with_a_clear_error():
    """We decided not to support predicates used as types (IPC-2000 miconic orig-domain)."""
    path = CORPUS / "miconic-fulladl" / "orig-domain.pddl"
    domain = parse_domain_file(path)  # syntactically fine, so it parses and prints
    assert parse_domain(print_domain(domain)) == domain
    with pytest.raises(PDDLUnsupportedError, match="'conflict_a' is a predicate, not a type") as e:
        check_domain(domain)
    assert e.value.location.file == str(path)
    assert (e.value.location.line, e.value.location.col) == (51, 15)


def test_upper_case_problem_matches_lower_case_domain():
    problem = parse_problem_file(CORPUS / "blocks" / "probBLOCKS-4-1.pddl")
    assert problem.domain_name == "blocks"
    assert Atom("clear", ()) != problem.init[0]
    assert all(a.predicate.islower() for a in problem.init if isinstance(a, Atom))


def test_storage_type_declared_twice_has_two_parents():
    domain = parse_domain_file(CORPUS / "storage" / "domain.pddl")
    area = next(t for t in domain.types if t.name == "area")
    assert area.parents == ("object", "surface")
    pred = next(p for p in domain.predicates if p.name == "in")
    assert pred.params[0].types == ("storearea", "crate")


def test_logistics_duplicate_variable_names_in_a_signature_are_accepted():
    domain = parse_domain_file(CORPUS / "logistics00" / "domain.pddl")
    check_domain(domain)
    pred = next(p for p in domain.predicates if p.name == "in")
    assert [p.name for p in pred.params] == ["?obj", "?obj"]


def test_elevators_action_costs():
    domain = parse_domain_file(CORPUS / "elevators-opt08-strips" / "p01-domain.pddl")
    problem = parse_problem_file(CORPUS / "elevators-opt08-strips" / "p01.pddl")
    assert [f.name for f in domain.functions] == ["total-cost", "travel-slow", "travel-fast"]
    move = next(a for a in domain.actions if a.name == "move-up-slow")
    costs = [e for e in move.effect.parts if isinstance(e, IncreaseCost)]
    assert costs == [IncreaseCost(FunctionTerm("travel-slow", (Variable("?f1"), Variable("?f2"))))]
    assigns = [f for f in problem.init if isinstance(f, FunctionAssign)]
    assert assigns and all(isinstance(f.value, int) for f in assigns)
    assert problem.metric is not None and problem.metric.expression.name == "total-cost"


def test_trucks_forall_without_requirement_is_accepted_with_a_warning(caplog):
    domain = parse_domain_file(CORPUS / "trucks" / "domain.pddl")
    with caplog.at_level("WARNING"):
        check_domain(domain)
    assert ":universal-preconditions" in caplog.text
    load = next(a for a in domain.actions if a.name == "load")
    assert isinstance(load.precondition, And)
    assert any(isinstance(p, ForAll) for p in load.precondition.parts)
