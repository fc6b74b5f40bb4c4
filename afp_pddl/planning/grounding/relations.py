"""The facts grounding knows: one `Relation` of tuples per predicate, and the reachability model.

`FactBase` starts from the problem's initial atoms (static and fluent) and grows as relaxed
reachability marks facts reached; the joins read it through the relations' hash indexes.
"""

from __future__ import annotations

from operator import itemgetter

from afp_pddl.pddl.ast import Atom, Problem

Fact = tuple[str, ...]


class Relation:
    """The known tuples of one predicate with lazily built hash indexes on argument positions
    (keyed by the value itself for one position, by a tuple of values for several). An index may
    also keep only the tuples whose objects at some positions lie in given sets (the types of
    the variables bound there), so that a join never walks past tuples of the wrong type."""

    __slots__ = ("facts", "indexes", "members")

    def __init__(self) -> None:
        self.facts: list[tuple[str, ...]] = []
        self.members: set[tuple[str, ...]] = set()
        self.indexes: dict[tuple, tuple[dict, tuple[int, ...], tuple]] = {}

    def add(self, args: tuple[str, ...]) -> bool:
        if args in self.members:
            return False
        self.members.add(args)
        self.facts.append(args)
        for index, key, filters in self.indexes.values():
            for p, allowed in filters:
                if args[p] not in allowed:
                    break
            else:
                k = key(args)
                lst = index.get(k)
                if lst is None:
                    index[k] = [args]
                else:
                    lst.append(args)
        return True

    def index(self, positions: tuple[int, ...], filters: tuple = ()) -> dict:
        """The index on ``positions`` of the tuples passing ``filters`` ((position, allowed
        object set) pairs); built on first use, then kept up to date by `add`."""
        ikey = (positions, tuple([(p, id(allowed)) for p, allowed in filters]))
        entry = self.indexes.get(ikey)
        if entry is None:
            facts = self.facts
            if len(filters) == 1:
                p, allowed = filters[0]
                facts = [a for a in facts if a[p] in allowed]
            elif filters:
                facts = [a for a in facts if all(a[p] in s for p, s in filters)]
            key = itemgetter(*positions)  # the value at one position, a tuple for several
            idx: dict = {}
            for a, k in zip(facts, map(key, facts), strict=False):
                lst = idx.get(k)
                if lst is None:
                    idx[k] = [a]
                else:
                    lst.append(a)
            entry = self.indexes[ikey] = (idx, key, filters)
        return entry[0]


class FactBase:
    """The relations of all predicates, the static facts, the fluent facts reached so far and
    those found new in the current round (a dict: its order, and so the grounding, is
    reproducible)."""

    def __init__(self, fluents: set[str]):
        self.fluents = fluents
        self.relations: dict[str, Relation] = {}
        self.static: set[Fact] = set()
        self.reached: set[Fact] = set()
        self.new: dict[Fact, None] = {}
        self.init_fluents: frozenset[Fact] = frozenset()
        """The fluent facts of the initial state."""

    def rel(self, predicate: str) -> Relation:
        rel = self.relations.get(predicate)
        if rel is None:
            rel = self.relations[predicate] = Relation()
        return rel


def initial_facts(problem: Problem, fluents: set[str]) -> FactBase:
    """The fact base of ``problem``'s initial state: its atoms of the ``fluents`` predicates
    are reached, the others static (repeated atoms count once)."""
    base = FactBase(fluents)
    relations, reached, static = base.relations, base.reached, base.static
    for item in problem.init:
        if isinstance(item, Atom):
            pred = item.predicate
            args = tuple([t.name for t in item.args])
            rel = relations.get(pred) or base.rel(pred)
            if args in rel.members:
                continue  # a repeated init atom
            rel.members.add(args)  # `rel.add` without index upkeep: none is built yet
            rel.facts.append(args)
            (reached if pred in fluents else static).add((pred,) + args)
    base.init_fluents = frozenset(reached)
    return base
