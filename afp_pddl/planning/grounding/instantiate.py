"""Ground candidates of the schemas that are not STRIPS-like: precondition DNF and effects.

Each ground candidate's full precondition (negations, ``or``, ``imply``, quantifiers expanded
over typed objects, static atoms and equalities evaluated) becomes a DNF over fluent literals.
A candidate is *enabled* once one disjunct's positive atoms are reached (negative literals are
relaxed away); then its add effects (conditional ones once their condition is reachable) become
reached facts.
"""

from __future__ import annotations

import itertools
from collections.abc import Collection
from dataclasses import dataclass, field

from afp_pddl.pddl.ast import And
from afp_pddl.planning.grounding.conditions import TRUE, ConditionGrounder, Conj, product
from afp_pddl.planning.grounding.schemas import Schema
from afp_pddl.planning.normalize import cost_value, term_value

Fact = tuple[str, ...]


@dataclass(eq=False, slots=True)
class Candidate:
    """A ground action found reachable (or waiting to be)."""

    schema: Schema
    args: tuple[str, ...]
    pre: list
    add: Collection
    delete: Collection
    cond: list[tuple[list[Conj], set, set]]
    cost: float
    enabled: bool = False
    fired: list[bool] = field(default_factory=list)


def action_cost(sch: Schema, binding: tuple[str, ...], values: dict) -> float:
    """The cost of the schema's action under ``binding`` (its increases of total-cost)."""
    env = {p.name: o for p, o in zip(sch.normal.params, binding, strict=False)}
    return sum(cost_value(c, env, values) for c in sch.normal.costs)


def instantiate(sch: Schema, binding: tuple[str, ...], conds: ConditionGrounder, values: dict
                ) -> Candidate | None:
    """The candidate of ``sch`` under ``binding``; None when its precondition is false."""
    na = sch.normal
    env = {p.name: o for p, o in zip(na.params, binding, strict=False)}
    fluents, static = conds.fluents, conds.static
    pos = set()
    for a in na.core_atoms:
        if a.predicate in fluents:
            pos.add((a.predicate,) + tuple(term_value(t, env) for t in a.args))
    neg = set()
    for a in na.simple_negatives:
        fact = (a.predicate,) + tuple(term_value(t, env) for t in a.args)
        if a.predicate in fluents:
            neg.add(fact)
        elif fact in static:
            return None
    if pos & neg:
        return None
    base: list[Conj] = [(frozenset(pos), frozenset(neg))]
    if na.rest:
        rest = conds.dnf(And(tuple(na.rest)), env, True, na.action.loc)
        base = product(base, rest, na.action.loc)
        if not base:
            return None
    add, delete, cond_list = _effects(sch, env, conds)
    cost = sch.fixed_cost if sch.fixed_cost is not None else action_cost(sch, binding, values)
    args = binding[:len(na.action.params)]
    return Candidate(sch, args, base, add, delete, cond_list, cost,
                     fired=[False] * len(cond_list))


def _effects(sch: Schema, env: dict[str, str], conds: ConditionGrounder
             ) -> tuple[dict, dict, list[tuple[list[Conj], dict, dict]]]:
    """The unconditional adds and deletes under ``env``, and the conditional effects grouped
    by their condition's DNF: (condition, adds, deletes)."""
    add: dict = {}  # dicts, not sets: their order, and so the grounding, is reproducible
    delete: dict = {}
    grouped: dict[tuple, tuple[list[Conj], dict, dict]] = {}
    types = conds.types
    for e in sch.normal.effects:
        if not e.params and e.condition is None:
            fact = (e.atom.predicate,) + tuple(term_value(t, env) for t in e.atom.args)
            (add if e.add else delete)[fact] = None
            continue
        names = [p.name for p in e.params]
        domains = [types.objects_of(p.types, p.type_loc or p.loc) for p in e.params]
        for combo in itertools.product(*domains):
            env2 = dict(env)
            env2.update(zip(names, combo, strict=False))
            fact = (e.atom.predicate,) + tuple(term_value(t, env2) for t in e.atom.args)
            cdnf = TRUE if e.condition is None else conds.dnf(e.condition, env2, True, e.atom.loc)
            if not cdnf:
                continue
            if cdnf == TRUE:
                (add if e.add else delete)[fact] = None
                continue
            key = tuple(cdnf)
            entry = grouped.get(key)
            if entry is None:
                entry = grouped[key] = (cdnf, {}, {})
            (entry[1] if e.add else entry[2])[fact] = None
    return add, delete, list(grouped.values())


def try_fire(cand: Candidate, reached: set[Fact], new: dict[Fact, None]) -> None:
    """Enable ``cand`` once a disjunct of its precondition is reached, and fire its
    conditional effects whose condition is reached: their adds not yet reached become new."""
    if not cand.enabled:
        if not any(reached.issuperset(p) for p, _ in cand.pre):
            return
        cand.enabled = True
        for f in cand.add:
            if f not in reached:
                new[f] = None
    for i, (cdnf, add, _d) in enumerate(cand.cond):
        if cand.fired[i]:
            continue
        if any(reached.issuperset(p) for p, _ in cdnf):
            cand.fired[i] = True
            for f in add:
                if f not in reached:
                    new[f] = None
