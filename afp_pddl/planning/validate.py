"""A symbolic plan validator that replays a plan under the *lifted* PDDL semantics.

It does not trust the grounder: for each step it binds the action schema's parameters to the
step's objects (checking arity and types), evaluates the schema's precondition on the current
state (quantifiers over typed objects, equality, negation, `or`, `imply`), computes the effects
(conditional effects read the old state; deletes first, then adds) and the cost increase, and
at the end evaluates the goal. The first failure is reported as data (`ValidationResult`):
which step, and which part of the precondition is unsatisfied, or which goal atoms are left.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

from afp_pddl.errors import Location
from afp_pddl.pddl.ast import (
    Action,
    And,
    Atom,
    Condition,
    Constant,
    Domain,
    Equals,
    Exists,
    ForAll,
    Imply,
    Not,
    Or,
    Problem,
    Term,
    Truth,
    Variable,
)
from afp_pddl.pddl.plan_io import PlanStep
from afp_pddl.pddl.printer import print_condition
from afp_pddl.planning.normalize import (
    TypeTable,
    cost_value,
    flatten_effects,
    function_values,
    uses_action_costs,
)

Fact = tuple[str, ...]


@dataclass
class ValidationResult:
    """The verdict on a plan; ``failed_step`` is 1-based (None: all steps applied)."""

    valid: bool
    steps_applied: int
    cost: float
    failed_step: int | None = None
    step_label: str | None = None
    step_loc: Location | None = None
    reason: str = ""
    unsatisfied_goals: list[str] = field(default_factory=list)
    state: frozenset[tuple[str, ...]] = frozenset()
    """The ground atoms true after the last applied step (static ones included)."""

    def message(self) -> str:
        """A sentence for a user: why the plan is (in)valid."""
        if self.valid:
            return f"plan valid: {self.steps_applied} steps, cost {_num(self.cost)}"
        if self.failed_step is not None:
            where = f"{self.step_loc}: " if self.step_loc and self.step_loc.line else ""
            return f"{where}step {self.failed_step} {self.step_label}: {self.reason}"
        return (f"plan invalid: after {self.steps_applied} steps the goal is not satisfied: "
                + (", ".join(self.unsatisfied_goals) or self.reason))


class _Evaluator:
    def __init__(self, domain: Domain, problem: Problem):
        self.types = TypeTable(domain, problem)

    def holds(self, c: Condition, env: dict[str, str], state: set[Fact]) -> bool:
        if isinstance(c, Atom):
            return (c.predicate,) + tuple(_val(t, env) for t in c.args) in state
        if isinstance(c, Equals):
            return _val(c.left, env) == _val(c.right, env)
        if isinstance(c, Not):
            return not self.holds(c.condition, env, state)
        if isinstance(c, And):
            return all(self.holds(p, env, state) for p in c.parts)
        if isinstance(c, Or):
            return any(self.holds(p, env, state) for p in c.parts)
        if isinstance(c, Imply):
            return not self.holds(c.antecedent, env, state) or self.holds(c.consequent, env,
                                                                          state)
        if isinstance(c, (ForAll, Exists)):
            test = all if isinstance(c, ForAll) else any
            return test(self.holds(c.body, e, state) for e in self.bindings(c.params, env))
        if isinstance(c, Truth):
            return True
        raise TypeError(f"not a condition: {c!r}")

    def bindings(self, params, env):
        names = [p.name for p in params]
        domains = [self.types.objects_of(p.types, p.loc) for p in params]
        for combo in itertools.product(*domains):
            e = dict(env)
            e.update(zip(names, combo, strict=False))
            yield e

    def why_false(self, c: Condition, env: dict[str, str], state: set[Fact]) -> str:
        """A short explanation of why ``c`` is false (``c`` must be false under ``env``)."""
        if isinstance(c, Atom):
            return f"{_show(c, env)} is false"
        if isinstance(c, Not) and isinstance(c.condition, Atom):
            return f"{_show(c.condition, env)} is true"
        if isinstance(c, Equals):
            return f"{_show(c, env)} is false"
        if isinstance(c, Not) and isinstance(c.condition, Equals):
            return f"{_show(c.condition, env)} is true"
        if isinstance(c, And):
            for p in c.parts:
                if not self.holds(p, env, state):
                    return self.why_false(p, env, state)
        if isinstance(c, ForAll):
            for e in self.bindings(c.params, env):
                if not self.holds(c.body, e, state):
                    bound = ", ".join(f"{p.name} = {e[p.name]}" for p in c.params)
                    return f"{self.why_false(c.body, e, state)} (for {bound})"
        if isinstance(c, Imply):
            return (f"{_show(c.antecedent, env)} holds but "
                    f"{self.why_false(c.consequent, env, state)}")
        if isinstance(c, Not) and isinstance(c.condition, (Or, Exists)):
            inner = c.condition
            if isinstance(inner, Or):
                for p in inner.parts:
                    if self.holds(p, env, state):
                        return f"{_show(p, env)} holds but must not"
            else:
                for e in self.bindings(inner.params, env):
                    if self.holds(inner.body, e, state):
                        return f"{_show(inner.body, e)} holds but must not"
        return f"{_show(c, env)} is false"


def validate_plan(domain: Domain, problem: Problem, steps: Sequence[PlanStep]
                  ) -> ValidationResult:
    """Replay ``steps`` from the problem's initial state; see `ValidationResult`."""
    ev = _Evaluator(domain, problem)
    actions: dict[str, Action] = {a.name: a for a in domain.actions}
    use_costs = uses_action_costs(problem)
    values = function_values(problem)
    state: set[Fact] = {(a.predicate,) + tuple(t.name for t in a.args)
                        for a in problem.init if isinstance(a, Atom)}
    cost: float = 0
    for i, step in enumerate(steps, 1):
        reason = _step_problem(step, actions, ev)
        if reason is not None:
            return ValidationResult(False, i - 1, cost, i, step.label, step.loc, reason,
                                    state=frozenset(state))
        action = actions[step.name]
        env = dict(zip((p.name for p in action.params), step.args, strict=False))
        if action.precondition is not None and not ev.holds(action.precondition, env, state):
            why = ev.why_false(action.precondition, env, state)
            return ValidationResult(False, i - 1, cost, i, step.label, step.loc,
                                    "precondition not satisfied: " + why, state=frozenset(state))
        entries, costs = flatten_effects(action.effect)
        adds: set[Fact] = set()
        dels: set[Fact] = set()
        for e in entries:
            for env2 in ev.bindings(e.params, env) if e.params else (env,):
                if e.condition is not None and not ev.holds(e.condition, env2, state):
                    continue
                fact = (e.atom.predicate,) + tuple(_val(t, env2) for t in e.atom.args)
                (adds if e.add else dels).add(fact)
        state = (state - dels) | adds
        cost += sum(cost_value(c, env, values) for c in costs) if use_costs else 1
    if not ev.holds(problem.goal, {}, state):
        goals = _goal_literals(problem.goal)
        unsat = []
        if goals is not None:
            for lit in goals:
                if not ev.holds(lit, {}, state):
                    unsat.append(_show(lit, {}))
        reason = "" if unsat else ev.why_false(problem.goal, {}, state)
        return ValidationResult(False, len(steps), cost, None, None, None, reason, unsat,
                                frozenset(state))
    return ValidationResult(True, len(steps), cost, state=frozenset(state))


def _step_problem(step: PlanStep, actions: dict[str, Action], ev: _Evaluator) -> str | None:
    """Why a step cannot even be bound to its action schema (None when it can)."""
    action = actions.get(step.name)
    if action is None:
        return f"unknown action '{step.name}' (the domain has: {', '.join(sorted(actions))})"
    if len(step.args) != len(action.params):
        return (f"'{action.name}' takes {len(action.params)} arguments, "
                f"the step gives {len(step.args)}")
    for param, obj in zip(action.params, step.args, strict=True):
        if obj not in ev.types.object_types:
            return f"unknown object '{obj}'"
        if obj not in ev.types.members(param.types):
            return (f"object '{obj}' is not of type {' or '.join(param.types)} "
                    f"(parameter {param.name})")
    return None


def _goal_literals(goal: Condition) -> list[Condition] | None:
    """The literals of a goal that is a conjunction of literals, else None."""
    parts = list(goal.parts) if isinstance(goal, And) else [goal]
    out = []
    for p in parts:
        if isinstance(p, And):
            inner = _goal_literals(p)
            if inner is None:
                return None
            out.extend(inner)
        elif isinstance(p, (Atom, Equals)) or (isinstance(p, Not) and
                                               isinstance(p.condition, (Atom, Equals))):
            out.append(p)
        else:
            return None
    return out


def _val(t: Term, env: dict[str, str]) -> str:
    return env[t.name] if isinstance(t, Variable) else t.name


def _show(c: Condition, env: dict[str, str]) -> str:
    """``c`` printed as one-line PDDL with the variables of ``env`` replaced by objects."""
    return " ".join(print_condition(_substitute(c, env)).split())


def _substitute(c, env):
    if isinstance(c, Variable):
        return Constant(env[c.name]) if c.name in env else c
    if isinstance(c, Constant):
        return c
    if isinstance(c, Atom):
        return Atom(c.predicate, tuple(_substitute(t, env) for t in c.args))
    if isinstance(c, Equals):
        return Equals(_substitute(c.left, env), _substitute(c.right, env))
    if isinstance(c, Not):
        return Not(_substitute(c.condition, env))
    if isinstance(c, (And, Or)):
        return type(c)(tuple(_substitute(p, env) for p in c.parts))
    if isinstance(c, Imply):
        return Imply(_substitute(c.antecedent, env), _substitute(c.consequent, env))
    if isinstance(c, (ForAll, Exists)):
        inner = {k: v for k, v in env.items() if k not in {p.name for p in c.params}}
        return type(c)(c.params, _substitute(c.body, inner))
    return c


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else str(x)
