"""Ground conditions as disjunctive normal forms over fluent literals.

A ground condition becomes a list of conjunctions ``(positive facts, negative facts)``: static
atoms and equalities are decided on the spot, quantifiers are expanded over the objects of
their types, ``imply`` and negations are pushed inwards. ``[]`` is false and ``[(∅, ∅)]`` is
true. A condition whose DNF grows past `MAX_DNF` disjuncts is refused.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable

from afp_pddl.errors import Location, PDDLUnsupportedError
from afp_pddl.pddl.ast import (
    And,
    Atom,
    Condition,
    Equals,
    Exists,
    ForAll,
    Imply,
    Not,
    Or,
    Truth,
)
from afp_pddl.planning.normalize import TypeTable, term_value

MAX_DNF = 4096
"""Most disjuncts one ground precondition may expand to before grounding gives up."""

Fact = tuple[str, ...]
Conj = tuple[frozenset, frozenset]
EMPTY: frozenset = frozenset()
TRUE: list[Conj] = [(EMPTY, EMPTY)]


class ConditionGrounder:
    """Grounds conditions of one problem: knows its fluent predicates, static facts and
    objects."""

    def __init__(self, fluents: set[str], static: set[Fact], types: TypeTable):
        self.fluents = fluents
        self.static = static
        self.types = types

    def dnf(self, c: Condition, env: dict[str, str], positive: bool, loc: Location | None
            ) -> list[Conj]:
        """``c`` (or its negation) under ``env`` as a list of conjunctions of fluent literals,
        static atoms and equalities already decided; [] is false, [(∅, ∅)] is true."""
        if isinstance(c, Atom):
            fact = (c.predicate,) + tuple(term_value(t, env) for t in c.args)
            if c.predicate not in self.fluents:
                return TRUE if (fact in self.static) == positive else []
            return [(frozenset((fact,)), EMPTY)] if positive else [(EMPTY, frozenset((fact,)))]
        if isinstance(c, Equals):
            same = term_value(c.left, env) == term_value(c.right, env)
            return TRUE if same == positive else []
        if isinstance(c, Not):
            return self.dnf(c.condition, env, not positive, loc)
        if isinstance(c, Truth):
            return TRUE if positive else []
        if isinstance(c, (And, Or)):
            return combine([lambda p=p: self.dnf(p, env, positive, loc) for p in c.parts],
                           isinstance(c, And) == positive, loc)
        if isinstance(c, Imply):
            parts = [lambda: self.dnf(c.antecedent, env, not positive, loc),
                     lambda: self.dnf(c.consequent, env, positive, loc)]
            return combine(parts, not positive, loc)
        if isinstance(c, (ForAll, Exists)):
            names = [p.name for p in c.params]
            domains = [self.types.objects_of(p.types, p.type_loc or p.loc) for p in c.params]

            def body(combo: tuple[str, ...]):
                env2 = dict(env)
                env2.update(zip(names, combo, strict=False))
                return self.dnf(c.body, env2, positive, loc)
            parts = [lambda combo=combo: body(combo) for combo in itertools.product(*domains)]
            return combine(parts, isinstance(c, ForAll) == positive, loc)
        raise PDDLUnsupportedError(f"unsupported condition {type(c).__name__}",
                                   getattr(c, "loc", loc))


def combine(parts: Iterable[Callable[[], list[Conj]]], conjunction: bool,
            loc: Location | None) -> list[Conj]:
    """The conjunction (or disjunction) of the DNFs the ``parts`` compute; a conjunction stops
    at the first false part, a disjunction at the first true one."""
    if conjunction:
        pos: set = set()
        neg: set = set()
        multi = []
        for part in parts:
            d = part()
            if not d:
                return []
            if len(d) == 1:  # one conjunction: just collect its literals (linear time)
                pos.update(d[0][0])
                neg.update(d[0][1])
            else:
                multi.append(d)
        if not pos.isdisjoint(neg):
            return []
        result = [(frozenset(pos), frozenset(neg))] if (pos or neg) else TRUE
        for d in multi:
            result = product(result, d, loc)
            if not result:
                return []
        return result
    out: dict[Conj, None] = {}
    for part in parts:
        d = part()
        for conj in d:
            if not conj[0] and not conj[1]:
                return TRUE
            out[conj] = None
        if len(out) > MAX_DNF:
            raise PDDLUnsupportedError(
                f"a condition expands to more than {MAX_DNF} disjuncts when grounded", loc)
    return list(out)


def product(a: list[Conj], b: list[Conj], loc: Location | None) -> list[Conj]:
    """The conjunction of two DNFs (contradictory pairs dropped)."""
    if a is TRUE or a == TRUE:
        return b
    out: dict[Conj, None] = {}
    for p1, n1 in a:
        for p2, n2 in b:
            p = p1 | p2
            n = n1 | n2
            if p & n:
                continue
            out[(p, n)] = None
        if len(out) > MAX_DNF:
            raise PDDLUnsupportedError(
                f"a condition expands to more than {MAX_DNF} disjuncts when grounded", loc)
    return list(out)
