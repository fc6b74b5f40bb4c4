"""Semantic checks of parsed domains and problems, each error located at the offending token.

`check_domain(domain)` and `check_problem(problem, domain)` raise the first `PDDLError` found:
unknown type, predicate, function, constant/object or variable; wrong arity; duplicate
definitions; type mismatches of constants/objects (and of variables whose type can never fit)
in atoms, respecting the type hierarchy and `either`; cycles in the type hierarchy; a problem
naming another domain; a variable not bound by the action parameters or a quantifier.

Quantifying over a unary predicate as if it were a type (the IPC-2000 ADL style of miconic's
`orig-domain.pddl`, `(exists (?p - conflict_A) ...)`) is refused with `PDDLUnsupportedError`
that shows the standard way to write it. Features used without their requirement (for example
`forall` without `:universal-preconditions`, as in some IPC files) are accepted with a logged
warning.
"""

from __future__ import annotations

import difflib
import logging
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from afp_pddl.errors import Location, PDDLError, PDDLUnsupportedError
from afp_pddl.pddl.ast import (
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
    Exists,
    ForAll,
    ForAllEffect,
    FunctionAssign,
    FunctionTerm,
    Imply,
    IncreaseCost,
    Not,
    Or,
    Problem,
    Term,
    Truth,
    TypedName,
    Variable,
    WhenEffect,
)
from afp_pddl.pddl.parser import parse_domain_file, parse_problem_file

log = logging.getLogger(__name__)

_REQUIREMENT_IMPLIES = {
    ":adl": (":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions",
             ":equality", ":existential-preconditions", ":universal-preconditions",
             ":quantified-preconditions", ":conditional-effects"),
    ":quantified-preconditions": (":existential-preconditions", ":universal-preconditions"),
}


# ----------------------------------------------------------------------------- type hierarchy


@dataclass(frozen=True)
class TypeHierarchy:
    """The declared types of a domain with their ancestors (each type's own name included).

    `object` is the root; every type descends from it. A type may have several parents.
    """

    ancestors: Mapping[str, frozenset[str]]

    def __contains__(self, name: str) -> bool:
        return name in self.ancestors

    def is_subtype(self, t: str, u: str) -> bool:
        """True when every object of type t is also of type u."""
        return u in self.ancestors.get(t, ())

    def fits(self, types: Iterable[str], slot: Iterable[str]) -> bool:
        """True when an object of (any of) `types` is of (any of) the `slot` types."""
        slot = tuple(slot)
        return any(self.is_subtype(t, s) for t in types for s in slot)

    def overlaps(self, types: Iterable[str], slot: Iterable[str]) -> bool:
        """True when some object could have one of `types` and one of `slot` at once."""
        slot = tuple(slot)
        return any(self.is_subtype(t, s) or self.is_subtype(s, t) or self._common(t, s)
                   for t in types for s in slot)

    def _common(self, t: str, s: str) -> bool:
        return any(t in anc and s in anc for anc in self.ancestors.values())


def type_hierarchy(domain: Domain) -> TypeHierarchy:
    """The domain's types with their ancestors; raises PDDLError on a cycle.

    A parent type that is not declared itself is taken as a subtype of `object`.
    """
    parents: dict[str, tuple[str, ...]] = {"object": ()}
    locs: dict[str, Location] = {}
    for decl in domain.types:
        parents[decl.name] = decl.parents
        locs[decl.name] = decl.loc
    for decl in domain.types:
        if decl.name == "object" and decl.parents:
            raise PDDLError("the root type 'object' cannot have a parent type", decl.loc)
        for p in decl.parents:
            if p not in parents:
                # A parent that is not declared itself is read as an implicit subtype of
                # object: hand-written domains often leave the top of the hierarchy out.
                log.debug("%s: type '%s' is used as a parent but not declared; it is taken as "
                          "a subtype of object", decl.loc, p)
                parents[p] = ("object",)
                locs[p] = decl.loc
    ancestors: dict[str, frozenset[str]] = {}
    for name, direct in parents.items():
        # Depth-first walk up the parents; seeing the start again is a cycle.
        seen = {name}
        stack = list(direct)
        while stack:
            p = stack.pop()
            if p == name:
                raise PDDLError(f"type '{name}' is its own ancestor (cycle in :types)",
                                locs.get(name, domain.loc))
            if p not in seen:
                seen.add(p)
                stack.extend(parents[p])
        seen.add("object")
        ancestors[name] = frozenset(seen)
    return TypeHierarchy(ancestors)


def objects_by_type(problem: Problem, domain: Domain) -> dict[str, tuple[str, ...]]:
    """Every declared type -> the names of the constants and objects of that type (subtypes
    included), in declaration order. An object typed `(either a b)` counts for a and b."""
    hierarchy = type_hierarchy(domain)
    result: dict[str, list[str]] = {t: [] for t in hierarchy.ancestors}
    seen: set[str] = set()
    for obj in (*domain.constants, *problem.objects):
        if obj.name in seen:
            continue
        seen.add(obj.name)
        types: set[str] = set()
        for t in obj.types:
            types |= hierarchy.ancestors.get(t, {t, "object"})
        for t in types:
            result.setdefault(t, []).append(obj.name)
    return {t: tuple(names) for t, names in result.items()}


# ----------------------------------------------------------------------------- public checks


def check_domain(domain: Domain) -> TypeHierarchy:
    """Check a domain; returns its type hierarchy, raises the first PDDLError found."""
    hierarchy = type_hierarchy(domain)
    _Checker(domain, hierarchy).run_domain()
    return hierarchy


def check_problem(problem: Problem, domain: Domain) -> None:
    """Check a problem against its domain (the domain is checked first)."""
    hierarchy = check_domain(domain)
    _Checker(domain, hierarchy).run_problem(problem)


def load(domain_path: str | Path, problem_path: str | Path) -> tuple[Domain, Problem]:
    """Parse and check a domain file and a problem file (raises a located PDDLError)."""
    domain = parse_domain_file(domain_path)
    problem = parse_problem_file(problem_path)
    check_problem(problem, domain)
    return domain, problem


# ----------------------------------------------------------------------------- implementation


def _suggest(name: str, known: Iterable[str], what: str = "") -> str:
    """` (did you mean 'x'?)` or ` (declared: a, b, c)` for an unknown name."""
    known = sorted(known)
    close = difflib.get_close_matches(name, known, n=1)
    if close:
        return f" (did you mean '{close[0]}'?)"
    if not known:
        return f" (no {what}s are declared)" if what else ""
    shown = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
    return f" (declared: {shown})"


def _where(loc: Location) -> str:
    return f"{loc.line}:{loc.col}" if loc.line is not None else str(loc)


def _type_words(types: tuple[str, ...]) -> str:
    return types[0] if len(types) == 1 else f"(either {' '.join(types)})"


class _Checker:
    """Holds the domain's symbol tables while walking actions, init and goal."""

    def __init__(self, domain: Domain, hierarchy: TypeHierarchy):
        self.domain = domain
        self.types = hierarchy
        self.predicates = {p.name: p for p in domain.predicates}
        self.functions = {f.name: f for f in domain.functions}
        self.objects: dict[str, TypedName] = {c.name: c for c in domain.constants}
        self.used: set[str] = set()  # requirement-like features used, for the warning

    # ------------------------------------------------------------------ declarations

    def type_names(self, tn: TypedName) -> None:
        for t in tn.types:
            if t not in self.types:
                pred = self.predicates.get(t)
                if pred is not None and len(pred.params) == 1:
                    ptype = _type_words(pred.params[0].types)
                    raise PDDLUnsupportedError(
                        f"'{t}' is a predicate, not a type: quantifying over predicates used as "
                        f"types (IPC-2000 ADL style) is not supported; write "
                        f"'{tn.name} - {ptype}' and add '({t} {tn.name})' to the condition "
                        f"(as miconic-fulladl's domain.pddl does)", tn.type_loc)
                raise PDDLError(f"unknown type '{t}'{_suggest(t, self.types.ancestors, 'type')}",
                                tn.type_loc)
        if tn.types != ("object",):
            self.used.add(":typing")

    def duplicates(self, items: Iterable, what: str) -> None:
        first: dict[str, Location] = {}
        for item in items:
            if item.name in first:
                raise PDDLError(f"duplicate {what} '{item.name}' (first declared at "
                                f"{_where(first[item.name])})", item.loc)
            first[item.name] = item.loc

    def run_domain(self) -> None:
        d = self.domain
        self.duplicates(d.constants, "constant")
        for c in d.constants:
            self.type_names(c)
        self.duplicates(d.predicates, "predicate")
        for p in d.predicates:
            for param in p.params:
                self.type_names(param)
        self.duplicates(d.functions, "function")
        for f in d.functions:
            for param in f.params:
                self.type_names(param)
            if f.name == "total-cost" and f.params:
                raise PDDLError("'total-cost' takes no arguments", f.loc)
        self.duplicates(d.actions, "action")
        for action in d.actions:
            self.duplicates(action.params, f"parameter of action '{action.name}'")
            scope: dict[str, tuple[str, ...]] = {}
            for param in action.params:
                self.type_names(param)
                scope[param.name] = param.types
            if action.precondition is not None:
                self.condition(action.precondition, scope)
            if action.effect is not None:
                self.effect(action.effect, scope)
        self.warn_requirements()

    def warn_requirements(self) -> None:
        declared = set(self.domain.requirements) or {":strips"}
        for req in list(declared):
            declared.update(_REQUIREMENT_IMPLIES.get(req, ()))
        missing = sorted(self.used - declared)
        if missing:
            log.warning("%s: domain '%s' uses features of %s without declaring them in "
                        ":requirements (accepted)", self.domain.loc, self.domain.name,
                        " ".join(missing))

    # ------------------------------------------------------------------ conditions, effects

    def term(self, term: Term, scope: Mapping[str, tuple[str, ...]]) -> tuple[str, ...]:
        """The types of a term, after checking that it is bound or declared."""
        if isinstance(term, Variable):
            types = scope.get(term.name)
            if types is None:
                bound = ", ".join(sorted(scope)) or "none"
                raise PDDLError(f"free variable '{term.name}': not an action parameter nor "
                                f"bound by a quantifier (in scope: {bound})", term.loc)
            return types
        obj = self.objects.get(term.name)
        if obj is None:
            raise PDDLError(f"unknown object or constant '{term.name}'"
                            f"{_suggest(term.name, self.objects, 'object')}", term.loc)
        return obj.types

    def atom(self, atom: Atom, scope: Mapping[str, tuple[str, ...]]) -> None:
        pred = self.predicates.get(atom.predicate)
        if pred is None:
            raise PDDLError(f"unknown predicate '{atom.predicate}'"
                            f"{_suggest(atom.predicate, self.predicates, 'predicate')}",
                            atom.loc)
        if len(atom.args) != len(pred.params):
            raise PDDLError(f"wrong number of arguments for '{atom.predicate}': expected "
                            f"{len(pred.params)}, got {len(atom.args)} (declared at "
                            f"{_where(pred.loc)})", atom.loc)
        for k, (arg, param) in enumerate(zip(atom.args, pred.params, strict=True), 1):
            types = scope.get(arg.name) if type(arg) is Variable else None
            if types is None:
                types = self.term(arg, scope)
            slot = param.types
            if slot == ("object",) or types == slot:
                continue
            if isinstance(arg, Variable):
                if not self.types.overlaps(types, slot):
                    raise PDDLError(f"type mismatch: variable '{arg.name}' is of type "
                                    f"{_type_words(types)}, which can never be argument {k} "
                                    f"of '{atom.predicate}' (type {_type_words(slot)})", arg.loc)
            elif not self.types.fits(types, slot):
                raise PDDLError(f"type mismatch: '{arg.name}' is of type {_type_words(types)} "
                                f"but argument {k} of '{atom.predicate}' must be of type "
                                f"{_type_words(slot)}", arg.loc)

    def function_term(self, f: FunctionTerm, scope: Mapping[str, tuple[str, ...]]) -> None:
        decl = self.functions.get(f.name)
        if decl is None:
            raise PDDLError(f"unknown function '{f.name}'"
                            f"{_suggest(f.name, self.functions, 'function')}", f.loc)
        if len(f.args) != len(decl.params):
            raise PDDLError(f"wrong number of arguments for function '{f.name}': expected "
                            f"{len(decl.params)}, got {len(f.args)}", f.loc)
        for k, (arg, param) in enumerate(zip(f.args, decl.params, strict=True), 1):
            types = self.term(arg, scope)
            if isinstance(arg, Constant) and not self.types.fits(types, param.types):
                raise PDDLError(f"type mismatch: '{arg.name}' is of type {_type_words(types)} "
                                f"but argument {k} of function '{f.name}' must be of type "
                                f"{_type_words(param.types)}", arg.loc)

    def quantified(self, params: tuple[TypedName, ...], scope: Mapping[str, tuple[str, ...]],
                   what: str) -> dict[str, tuple[str, ...]]:
        self.duplicates(params, f"variable of '{what}'")
        inner = dict(scope)
        for p in params:
            self.type_names(p)
            inner[p.name] = p.types
        return inner

    def condition(self, cond: Condition, scope: Mapping[str, tuple[str, ...]]) -> None:
        match cond:
            case Atom():
                self.atom(cond, scope)
            case And(parts):
                for part in parts:
                    self.condition(part, scope)
            case Not(inner):
                self.used.add(":negative-preconditions" if isinstance(inner, Atom)
                              else ":disjunctive-preconditions")
                self.condition(inner, scope)
            case Or(parts):
                self.used.add(":disjunctive-preconditions")
                for part in parts:
                    self.condition(part, scope)
            case Imply(a, b):
                self.used.add(":disjunctive-preconditions")
                self.condition(a, scope)
                self.condition(b, scope)
            case Equals(left, right):
                self.used.add(":equality")
                self.term(left, scope)
                self.term(right, scope)
            case Exists(params, body):
                self.used.add(":existential-preconditions")
                self.condition(body, self.quantified(params, scope, "exists"))
            case ForAll(params, body):
                self.used.add(":universal-preconditions")
                self.condition(body, self.quantified(params, scope, "forall"))
            case Truth():
                pass

    def effect(self, eff: Effect, scope: Mapping[str, tuple[str, ...]]) -> None:
        match eff:
            case AddEffect(atom) | DelEffect(atom):
                self.atom(atom, scope)
            case AndEffect(parts):
                for part in parts:
                    self.effect(part, scope)
            case ForAllEffect(params, inner):
                self.used.add(":conditional-effects")
                self.effect(inner, self.quantified(params, scope, "forall"))
            case WhenEffect(cond, inner):
                self.used.add(":conditional-effects")
                self.condition(cond, scope)
                self.effect(inner, scope)
            case IncreaseCost(amount):
                self.used.add(":action-costs")
                if isinstance(amount, FunctionTerm):
                    if amount.name == "total-cost":
                        raise PDDLError("a cost cannot be '(total-cost)' itself: use a number "
                                        "or a static function", amount.loc)
                    self.function_term(amount, scope)
                elif amount < 0:
                    raise PDDLError(f"negative action cost {amount}", eff.loc)

    # ------------------------------------------------------------------ problem

    def run_problem(self, problem: Problem) -> None:
        if problem.domain_name != self.domain.name:
            raise PDDLError(f"problem '{problem.name}' is for domain '{problem.domain_name}', "
                            f"but the domain given is '{self.domain.name}'", problem.domain_loc)
        self.duplicates(problem.objects, "object")
        for obj in problem.objects:
            self.type_names(obj)
            const = self.objects.get(obj.name)
            if const is not None and const.types != obj.types:
                raise PDDLError(f"object '{obj.name}' is also a domain constant of type "
                                f"{_type_words(const.types)} (declared at {_where(const.loc)}), "
                                f"here of type {_type_words(obj.types)}", obj.loc)
            self.objects.setdefault(obj.name, obj)
        values: dict[FunctionTerm, FunctionAssign] = {}
        empty: dict[str, tuple[str, ...]] = {}
        predicates, objects, fits = self.predicates, self.objects, self.types.fits
        good: set[tuple[str, tuple[str, ...]]] = set()  # (object, slot types) that fit
        for fact in problem.init:
            if type(fact) is Atom:
                # Fast path for the common well-formed ground atom; anything else goes through
                # `atom`, which says what is wrong.
                pred = predicates.get(fact.predicate)
                if pred is not None and len(fact.args) == len(pred.params):
                    for arg, param in zip(fact.args, pred.params, strict=True):
                        slot = param.types
                        if type(arg) is not Constant:
                            break
                        if (arg.name, slot) in good:
                            continue
                        obj = objects.get(arg.name)
                        if obj is None or not (slot == ("object",) or obj.types == slot
                                               or fits(obj.types, slot)):
                            break
                        good.add((arg.name, slot))
                    else:
                        continue
                self.atom(fact, empty)
            elif isinstance(fact, FunctionAssign):
                self.function_term(fact.function, empty)
                old = values.get(fact.function)
                if old is not None and old.value != fact.value:
                    raise PDDLError(f"'{fact.function.name}' of the same arguments is set to "
                                    f"{old.value} at {_where(old.loc)} and to {fact.value} here",
                                    fact.loc)
                values[fact.function] = fact
            else:
                self.atom(fact, empty)
        self.condition(problem.goal, empty)
        if problem.metric is not None and "total-cost" not in self.functions:
            raise PDDLError("the metric uses '(total-cost)', which the domain does not declare "
                            "in (:functions ...)", problem.metric.expression.loc)
