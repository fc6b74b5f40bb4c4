"""Write AST nodes back as valid PDDL text: `parse_domain(print_domain(d)) == d` (and likewise for
problems) for every AST the parser produces.

The output is indented for reading; long conjunctions break over lines. `Truth` (only built by
passes, never by the parser) prints as `(and)`, which parses back as `And(())`. An action whose
precondition or effect is None prints without that section, as PDDL allows; VAL's parser
insists on both, so code that builds actions for VAL should give `And(())`/`AndEffect(())`.
"""

from __future__ import annotations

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
    Truth,
    TypedName,
    Variable,
    WhenEffect,
)

_WIDTH = 90  # a compound condition longer than this on one line is broken over several


def print_domain(domain: Domain) -> str:
    """The domain as PDDL text."""
    out = [f"(define (domain {domain.name})"]
    if domain.requirements:
        out.append(f"  (:requirements {' '.join(domain.requirements)})")
    if domain.types:
        # One `name - parent` per parent: a type declared with two parents reads back as one
        # TypeDecl with both (the parser merges them).
        items = [(decl.name, (p,)) for decl in domain.types for p in decl.parents or ("object",)]
        out.append(_section(":types", _typed_groups(items, force_types=False)))
    if domain.constants:
        out.append(_section(":constants", _typed_groups(
            [(n.name, n.types) for n in domain.constants], False)))
    if domain.predicates:
        out.append("  (:predicates")
        for p in domain.predicates:
            out.append(f"    ({' '.join([p.name, typed_list(p.params)]).rstrip()})")
        out[-1] += ")"
    if domain.functions:
        out.append("  (:functions")
        for f in domain.functions:
            out.append(f"    ({' '.join([f.name, typed_list(f.params)]).rstrip()}) - {f.type}")
        out[-1] += ")"
    for action in domain.actions:
        out.append(print_action(action))
    out.append(")")
    return "\n".join(out) + "\n"


def print_action(action: Action) -> str:
    """One `(:action ...)` block, indented by two spaces."""
    lines = [f"  (:action {action.name}", f"    :parameters ({typed_list(action.params)})"]
    if action.precondition is not None:
        lines.append(f"    :precondition {print_condition(action.precondition, 6)}")
    if action.effect is not None:
        lines.append(f"    :effect {print_effect(action.effect, 6)}")
    lines[-1] += ")"
    return "\n".join(lines)


def print_problem(problem: Problem) -> str:
    """The problem as PDDL text."""
    out = [f"(define (problem {problem.name})", f"  (:domain {problem.domain_name})"]
    if problem.requirements:
        out.append(f"  (:requirements {' '.join(problem.requirements)})")
    if problem.objects:
        out.append(_section(":objects", _typed_groups(
            [(n.name, n.types) for n in problem.objects], False)))
    out.append("  (:init")
    for fact in problem.init:
        if isinstance(fact, FunctionAssign):
            out.append(f"    (= {_function_term(fact.function)} {_number(fact.value)})")
        else:
            out.append(f"    {_atom(fact)}")
    out[-1] += ")"
    out.append(f"  (:goal {print_condition(problem.goal, 4)})")
    if problem.metric is not None:
        m = problem.metric
        out.append(f"  (:metric {m.direction} {_function_term(m.expression)})")
    out.append(")")
    return "\n".join(out) + "\n"


def typed_list(names: tuple[TypedName, ...] | list[TypedName]) -> str:
    """`?a ?b - t ?c - (either u v)`; names only when nothing has a type other than object."""
    return " ".join(_typed_groups([(n.name, n.types) for n in names], force_types=False))


def _section(head: str, groups: list[str]) -> str:
    """`  (:head group ...)` on one line when short, else one group per line."""
    one = f"  ({head} {' '.join(groups)})"
    if len(one) <= _WIDTH:
        return one
    return f"  ({head}\n" + "\n".join("    " + g for g in groups) + ")"


def _typed_groups(items: list[tuple[str, tuple[str, ...]]], force_types: bool) -> list[str]:
    """Names grouped by type: `["a b - t", "c - u"]`; no types when all are plain object."""
    if not items:
        return []
    if not force_types and all(types == ("object",) for _, types in items):
        return [" ".join(name for name, _ in items)]
    parts: list[str] = []
    group: list[str] = []
    current = items[0][1]
    for name, types in items:
        if types != current:
            parts.append(f"{' '.join(group)} - {_type(current)}")
            group = []
            current = types
        group.append(name)
    parts.append(f"{' '.join(group)} - {_type(current)}")
    return parts


def _type(types: tuple[str, ...]) -> str:
    return types[0] if len(types) == 1 else f"(either {' '.join(types)})"


def _number(value: float) -> str:
    return str(value) if isinstance(value, int) else repr(float(value))


def _term(term: Variable | Constant) -> str:
    return term.name


def _atom(atom: Atom) -> str:
    if not atom.args:
        return f"({atom.predicate})"
    return f"({atom.predicate} {' '.join(a.name for a in atom.args)})"


def _function_term(f: FunctionTerm) -> str:
    if not f.args:
        return f"({f.name})"
    return f"({f.name} {' '.join(a.name for a in f.args)})"


def _block(head: str, children: list[str], indent: int) -> str:
    """`(head child ...)` on one line when short, else one child per line."""
    one = f"({head} {' '.join(children)})" if children else f"({head})"
    if len(one) + indent <= _WIDTH and "\n" not in one:
        return one
    pad = " " * (indent + 2)
    return f"({head}\n" + "\n".join(pad + c for c in children) + ")"


def print_condition(cond: Condition, indent: int = 0) -> str:
    """A condition as PDDL; `indent` is the column it starts at (for line breaking)."""
    sub = indent + 2
    match cond:
        case Atom():
            return _atom(cond)
        case Equals(left, right):
            return f"(= {_term(left)} {_term(right)})"
        case Not(inner):
            return f"(not {print_condition(inner, indent + 5)})"
        case And(parts):
            return _block("and", [print_condition(p, sub) for p in parts], indent)
        case Or(parts):
            return _block("or", [print_condition(p, sub) for p in parts], indent)
        case Imply(a, b):
            return _block("imply", [print_condition(a, sub), print_condition(b, sub)], indent)
        case Exists(params, body):
            return _block("exists", [f"({typed_list(params)})", print_condition(body, sub)],
                          indent)
        case ForAll(params, body):
            return _block("forall", [f"({typed_list(params)})", print_condition(body, sub)],
                          indent)
        case Truth():
            return "(and)"
    raise TypeError(f"not a condition: {cond!r}")


def print_effect(eff: Effect, indent: int = 0) -> str:
    """An effect as PDDL; `indent` is the column it starts at (for line breaking)."""
    sub = indent + 2
    match eff:
        case AddEffect(atom):
            return _atom(atom)
        case DelEffect(atom):
            return f"(not {_atom(atom)})"
        case AndEffect(parts):
            return _block("and", [print_effect(p, sub) for p in parts], indent)
        case ForAllEffect(params, inner):
            return _block("forall", [f"({typed_list(params)})", print_effect(inner, sub)],
                          indent)
        case WhenEffect(cond, inner):
            return _block("when", [print_condition(cond, sub), print_effect(inner, sub)], indent)
        case IncreaseCost(amount):
            value = _function_term(amount) if isinstance(amount, FunctionTerm) else \
                _number(amount)
            return f"(increase (total-cost) {value})"
    raise TypeError(f"not an effect: {eff!r}")
