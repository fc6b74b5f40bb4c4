"""Normalisation: the lifted facts grounding needs, computed once from a domain and problem.

* `TypeTable`: the objects (domain constants, then problem objects) of every type, following
  the type hierarchy (a type declared with several parents belongs under each) and `either`.
* `flatten_effects`: an effect tree becomes a flat list of `EffectEntry` (forall variables,
  an optional condition, one literal), the shape Fast Downward's normaliser produces.
* `NormalAction`: per schema, its effect entries, its cost terms, and the *core* of its
  precondition: the positive atoms and the (in)equalities that are direct conjuncts, which the
  grounder joins over; whatever else the precondition says (negations, `or`, `imply`, quantifiers)
  is evaluated per ground action, with quantifiers expanded over typed objects and the result
  turned into a disjunction of conjunctions (DNF; each disjunct becomes one operator).
* Action costs: `(increase (total-cost) N)` with a number or a static function term looked up in
  the problem's `:init`; used when the problem has `(:metric minimize (total-cost))`, otherwise
  every action costs 1 (unit cost), as Fast Downward does.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from afp_pddl.errors import Location, PDDLError, PDDLUnsupportedError
from afp_pddl.pddl.ast import (
    Action,
    AddEffect,
    And,
    AndEffect,
    Atom,
    Condition,
    Constant,
    DelEffect,
    Domain,
    Effect,
    Equals,
    ForAllEffect,
    FunctionAssign,
    FunctionTerm,
    IncreaseCost,
    Not,
    Problem,
    Term,
    TypedName,
    Variable,
    WhenEffect,
)


class TypeTable:
    """Objects per type for one domain + problem (domain constants first, then objects)."""

    def __init__(self, domain: Domain, problem: Problem):
        parents: dict[str, set[str]] = {"object": set()}
        for decl in domain.types:
            parents.setdefault(decl.name, set()).update(p for p in decl.parents if p != decl.name)
            for p in decl.parents:
                parents.setdefault(p, set())
        self.parents = parents
        self.objects: list[str] = []
        self.object_types: dict[str, tuple[str, ...]] = {}
        self._by_type: dict[str, list[str]] = {t: [] for t in parents}
        ancestors: dict[tuple[str, ...], list[list[str]]] = {}  # types -> their object lists
        by_type = self._by_type
        for obj in tuple(domain.constants) + tuple(problem.objects):
            name = obj.name
            if name in self.object_types:
                continue
            self.objects.append(name)
            self.object_types[name] = obj.types
            lists = ancestors.get(obj.types)
            if lists is None:  # objects mostly share a few types: walk each hierarchy once
                lists = ancestors[obj.types] = [by_type.setdefault(t, [])
                                                for t in self._ancestors(obj.types)]
            for lst in lists:
                lst.append(name)
        self._by_type["object"] = list(self.objects)
        self._sets = {t: frozenset(v) for t, v in self._by_type.items()}

    def _ancestors(self, types: tuple[str, ...]) -> set[str]:
        seen: set[str] = set()
        stack = list(types)
        while stack:
            t = stack.pop()
            if t in seen:
                continue
            seen.add(t)
            stack.extend(self.parents.get(t, ()))
        return seen

    def objects_of(self, types: tuple[str, ...], loc: Location | None = None) -> list[str]:
        """The objects of any of ``types`` (several types: ``either``), in declaration order."""
        if len(types) == 1:
            t = types[0]
            if t not in self._by_type:
                raise PDDLError(f"unknown type '{t}'", loc)
            return self._by_type[t]
        members = self.members(types, loc)
        return [o for o in self.objects if o in members]

    def members(self, types: tuple[str, ...], loc: Location | None = None) -> frozenset[str]:
        """The set of objects of any of ``types``."""
        out: frozenset[str] = frozenset()
        for t in types:
            if t not in self._sets:
                raise PDDLError(f"unknown type '{t}'", loc)
            out = out | self._sets[t] if len(types) > 1 else self._sets[t]
        return out


@dataclass(frozen=True)
class EffectEntry:
    """One literal of an effect: ``(forall params (when condition [not] atom))`` flattened."""

    params: tuple[TypedName, ...]
    condition: Condition | None
    atom: Atom
    add: bool


def flatten_effects(effect: Effect | None) -> tuple[list[EffectEntry], list[IncreaseCost]]:
    """The literals of an effect tree and its unconditional cost increases."""
    entries: list[EffectEntry] = []
    costs: list[IncreaseCost] = []

    def walk(e: Effect, params: tuple[TypedName, ...], conds: tuple[Condition, ...]) -> None:
        if isinstance(e, AndEffect):
            for part in e.parts:
                walk(part, params, conds)
        elif isinstance(e, (AddEffect, DelEffect)):
            cond = None if not conds else conds[0] if len(conds) == 1 else And(conds)
            entries.append(EffectEntry(params, cond, e.atom, isinstance(e, AddEffect)))
        elif isinstance(e, ForAllEffect):
            walk(e.effect, params + tuple(e.params), conds)
        elif isinstance(e, WhenEffect):
            walk(e.effect, params, conds + (e.condition,))
        elif isinstance(e, IncreaseCost):
            if params or conds:
                raise PDDLUnsupportedError(
                    "a cost increase inside 'forall' or 'when' (conditional action costs) is not "
                    "supported", e.loc)
            costs.append(e)
        else:  # pragma: no cover - the parser builds only the classes above
            raise PDDLUnsupportedError(f"unsupported effect {type(e).__name__}",
                                       getattr(e, "loc", None))

    if effect is not None:
        walk(effect, (), ())
    return entries, costs


def conjuncts(cond: Condition | None) -> list[Condition]:
    """The top-level conjuncts of a condition (nested ``and`` flattened)."""
    if cond is None:
        return []
    if isinstance(cond, And):
        out: list[Condition] = []
        for part in cond.parts:
            out.extend(conjuncts(part))
        return out
    return [cond]


@dataclass
class NormalAction:
    """An action schema prepared for grounding (see the module docstring)."""

    action: Action
    params: tuple[TypedName, ...]
    core_atoms: list[Atom]
    equalities: list[tuple[Term, Term, bool]]
    """``(left, right, must_be_equal)`` from top-level ``(= a b)`` / ``(not (= a b))``."""
    rest: list[Condition]
    """Top-level conjuncts other than core atoms and (in)equalities."""
    simple_negatives: list[Atom]
    """Top-level ``(not atom)`` conjuncts (part of ``rest`` only when not simple)."""
    effects: list[EffectEntry]
    costs: list[IncreaseCost] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.action.name

    @property
    def is_simple(self) -> bool:
        """True if the precondition is a conjunction of literals and (in)equalities only."""
        return not self.rest


def normalize_action(action: Action) -> NormalAction:
    """Split an action's precondition into core atoms, (in)equalities and the rest."""
    core: list[Atom] = []
    eqs: list[tuple[Term, Term, bool]] = []
    negs: list[Atom] = []
    rest: list[Condition] = []
    for c in conjuncts(action.precondition):
        if isinstance(c, Atom):
            core.append(c)
        elif isinstance(c, Equals):
            eqs.append((c.left, c.right, True))
        elif isinstance(c, Not) and isinstance(c.condition, Equals):
            eqs.append((c.condition.left, c.condition.right, False))
        elif isinstance(c, Not) and isinstance(c.condition, Atom):
            negs.append(c.condition)
        elif isinstance(c, Not) and isinstance(c.condition, Not):
            inner = conjuncts(c.condition.condition)
            rest.extend(inner)
        else:
            rest.append(c)
    entries, costs = flatten_effects(action.effect)
    return NormalAction(action, tuple(action.params), core, eqs, rest, negs, entries, costs)


def fluent_predicates(domain: Domain) -> set[str]:
    """Predicates that some action's effect changes; all others are static."""
    out: set[str] = set()
    for action in domain.actions:
        entries, _ = flatten_effects(action.effect)
        out.update(e.atom.predicate for e in entries)
    return out


def function_values(problem: Problem) -> dict[tuple[str, ...], int | float]:
    """``(function, arg, ...) -> value`` from the problem's ``(= (f a b) v)`` init entries."""
    out: dict[tuple[str, ...], int | float] = {}
    for item in problem.init:
        if isinstance(item, FunctionAssign):
            key = (item.function.name,) + tuple(_const_name(t) for t in item.function.args)
            out[key] = item.value
    return out


def uses_action_costs(problem: Problem) -> bool:
    """True if the problem minimises ``(total-cost)``: then increases give the action costs."""
    m = problem.metric
    if m is None:
        return False
    if m.direction != "minimize" or m.expression.name != "total-cost" or m.expression.args:
        raise PDDLUnsupportedError("only (:metric minimize (total-cost)) is supported", m.loc)
    return True


def term_value(term: Term, env: dict[str, str]) -> str:
    """The object a term stands for under ``env`` (variable name -> object)."""
    if isinstance(term, Variable):
        try:
            return env[term.name]
        except KeyError:
            raise PDDLError(f"free variable '{term.name}' (not bound by the action's parameters "
                            "or a quantifier)", term.loc) from None
    return term.name


def cost_value(inc: IncreaseCost, env: dict[str, str],
               values: dict[tuple[str, ...], int | float]) -> int | float:
    """The amount of one ``(increase (total-cost) X)`` under ``env``."""
    amount = inc.amount
    if isinstance(amount, FunctionTerm):
        key = (amount.name,) + tuple(term_value(t, env) for t in amount.args)
        if key not in values:
            raise PDDLError(f"no value for ({' '.join(key)}) in the problem's :init "
                            "(needed as an action cost)", amount.loc)
        amount = values[key]
    if amount < 0:
        raise PDDLError(f"negative action cost {amount}", inc.loc)
    return amount


def _const_name(t: Term) -> str:
    if isinstance(t, Constant):
        return t.name
    raise PDDLError(f"variable '{t.name}' in a ground init entry", t.loc)
