"""A pick/place problem of the ADL domain rewritten for its STRIPS version.

The bundled domain (`domains/pick-place/domain.pddl`) places a box only where
`(forall (?o - box) (not (at ?o ?p)))` holds; its STRIPS version
(`domains/pick-place-strips/domain.pddl`) says the same with a `(clear ?p)` fact that pick adds
and place deletes. A problem of the ADL domain becomes one of the STRIPS domain by naming the
other domain and adding `(clear p)` for every pose that no box stands at in the initial state;
objects, the other initial facts and the goal stay as they are, so the plans of the two are the
same lines. `strips_problem` makes that problem from a parsed one; `strips_problem_text` prints
it. The bundled STRIPS problems were written this way, and the benchmark script rewrites the
other problems of the benchmark set with it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from afp_pddl.errors import InputError, Location
from afp_pddl.pddl.ast import Atom, Constant, Domain, Problem
from afp_pddl.pddl.checks import objects_by_type
from afp_pddl.pddl.printer import print_problem

STRIPS_DOMAIN = Path(__file__).resolve().parents[2] / "domains" / "pick-place-strips"
"""The folder of the STRIPS domain, its bridge and the bundled problems rewritten for it."""


@dataclasses.dataclass(frozen=True)
class StripsNames:
    """The names the rewrite uses: the STRIPS domain, its `clear` predicate, and the ADL
    domain's located predicate and pose type."""

    domain: str = "pick-place-strips"
    clear: str = "clear"
    located: str = "at"
    pose_type: str = "pose"


def strips_problem(problem: Problem, domain: Domain, names: StripsNames = StripsNames()
                   ) -> Problem:
    """`problem` (of the ADL domain `domain`) as a problem of the STRIPS domain."""
    by_type = objects_by_type(problem, domain)
    if names.pose_type not in by_type:
        raise InputError(f"the domain {domain.name!r} has no type {names.pose_type!r}: expected "
                         "the pick/place domain of domains/pick-place", Location(problem.loc.file))
    occupied: set[str] = set()
    for fact in problem.init:
        if isinstance(fact, Atom) and fact.predicate == names.clear:
            raise InputError(f"the problem already has ({names.clear} ...) facts: it is not a "
                             "problem of the ADL domain", fact.loc)
        if isinstance(fact, Atom) and fact.predicate == names.located:
            occupied.update(a.name for a in fact.args if isinstance(a, Constant))
    clear = tuple(Atom(names.clear, (Constant(p),)) for p in by_type[names.pose_type]
                  if p not in occupied)
    return dataclasses.replace(problem, domain_name=names.domain, requirements=(),
                               init=problem.init + clear)


def strips_problem_text(problem: Problem, domain: Domain, names: StripsNames = StripsNames(),
                        header: str = "") -> str:
    """The PDDL text of `strips_problem`, after `header` (comment lines, each with `;`)."""
    return header + print_problem(strips_problem(problem, domain, names))
