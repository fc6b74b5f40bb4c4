"""The PDDL abstract syntax tree: small frozen dataclasses, one per construct.

How to walk it (for normalisation, grounding, printing):

- A `Domain` holds `types` (`TypeDecl`), `constants` and every parameter list as `TypedName`,
  `predicates` (`PredicateDecl`), `functions` (`FunctionDecl`) and `actions` (`Action`).
  A `Problem` holds `objects` (`TypedName`), `init` (ground `Atom` and `FunctionAssign`), `goal`
  (a `Condition`) and an optional `Metric`.
- A `Condition` is one of `Truth`, `Atom`, `Equals`, `Not`, `And`, `Or`, `Imply`, `Exists`,
  `ForAll`; dispatch on the class (`match cond: case Atom(): ...` or `isinstance`).
  `Not` may wrap any condition, not only atoms (ADL); `And`/`Or` hold a tuple `parts`
  (possibly empty: `(and)` is true, `(or)` is false).
- An `Effect` is one of `AddEffect(atom)`, `DelEffect(atom)` (i.e. `(not atom)`), `AndEffect`,
  `ForAllEffect`, `WhenEffect`, `IncreaseCost`. Only `(increase (total-cost) X)` is a numeric
  effect we accept; X is an `int`/`float` or a `FunctionTerm` over static functions whose values
  the problem's `init` gives with `FunctionAssign`.
- A term is a `Variable` (`?x`, its `name` keeps the `?`) or a `Constant` (domain constant or
  problem object).
- A `TypedName` has `types`: one type normally, several for `(either t1 t2)`; an untyped name
  has `types == ("object",)`. A `TypeDecl` has `parents`: normally one, several when the same type
  is declared twice with different parents (storage's `area`) or `(either ...)` is its parent.
  The root `object` is implicit: the parser drops a declaration of `object` without a parent.
  A parent need not be declared itself (it is then a subtype of `object`, see
  `checks.type_hierarchy`).

All names (predicates, types, objects, variables, actions, keywords, requirements) are lower-case:
PDDL is case-insensitive and the lexer folds case. Requirements keep their colon (`":typing"`).

Every node has a `loc: Location` (file, line, column of the token that names it) that is
excluded from equality and hashing, so parse -> print -> parse compares equal and nodes are
usable as dictionary keys and set members. `loc` defaults to an unknown location, so passes that
build new nodes can leave it out.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from afp_pddl.errors import Location

NOWHERE = Location()
"""The default location of a node built by code rather than parsed from text."""


# ----------------------------------------------------------------------------- terms


@dataclass(frozen=True, slots=True)
class Variable:
    """A variable term such as `?x` (the name keeps its leading `?`)."""

    name: str
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Constant:
    """A constant term: a domain constant or a problem object, by name."""

    name: str
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


Term = Variable | Constant


@dataclass(frozen=True, slots=True)
class FunctionTerm:
    """A numeric function applied to terms, e.g. `(travel-slow ?f1 ?f2)` or `(total-cost)`."""

    name: str
    args: tuple[Term, ...] = ()
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


# ----------------------------------------------------------------------------- declarations


@dataclass(frozen=True, slots=True)
class TypedName:
    """A name with its type(s): a parameter `?x - block`, a constant or an object.

    `types` has one entry for a plain type, several for `(either a b)`; `("object",)` when
    untyped. `type_loc` is where the type was written (the name's location when untyped).
    """

    name: str
    types: tuple[str, ...] = ("object",)
    loc: Location = field(default=NOWHERE, compare=False, repr=False)
    type_loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class TypeDecl:
    """A declared type and its parent type(s); see the module docstring for `parents`."""

    name: str
    parents: tuple[str, ...] = ("object",)
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class PredicateDecl:
    """A predicate signature from `(:predicates ...)`.

    Parameter names may repeat (logistics' `(in ?obj ?obj)`); only the arity and the types matter.
    """

    name: str
    params: tuple[TypedName, ...]
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class FunctionDecl:
    """A function signature from `(:functions ...)`, e.g. `(travel-slow ?a ?b - count) - number`."""

    name: str
    params: tuple[TypedName, ...]
    type: str = "number"
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


# ----------------------------------------------------------------------------- conditions


@dataclass(frozen=True, slots=True)
class Truth:
    """The always-true condition (built by passes; the parser writes `(and)` as `And(())`)."""

    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Atom:
    """A predicate applied to terms, `(on ?x ?y)`; `loc` is the predicate name's token."""

    predicate: str
    args: tuple[Term, ...]
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Equals:
    """Equality of two terms, `(= ?x ?y)` (requirement `:equality`)."""

    left: Term
    right: Term
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Not:
    """Negation of any condition (negative/disjunctive preconditions, ADL)."""

    condition: Condition
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class And:
    """Conjunction; `parts == ()` is true."""

    parts: tuple[Condition, ...]
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Or:
    """Disjunction; `parts == ()` is false."""

    parts: tuple[Condition, ...]
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Imply:
    """Implication `(imply antecedent consequent)`."""

    antecedent: Condition
    consequent: Condition
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Exists:
    """Existential quantification over typed variables."""

    params: tuple[TypedName, ...]
    body: Condition
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class ForAll:
    """Universal quantification over typed variables (in a condition)."""

    params: tuple[TypedName, ...]
    body: Condition
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


Condition = Truth | Atom | Equals | Not | And | Or | Imply | Exists | ForAll


# ----------------------------------------------------------------------------- effects


@dataclass(frozen=True, slots=True)
class AddEffect:
    """Make an atom true."""

    atom: Atom
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class DelEffect:
    """Make an atom false, `(not atom)`."""

    atom: Atom
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class AndEffect:
    """Several effects at once."""

    parts: tuple[Effect, ...]
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class ForAllEffect:
    """`(forall (?x - t) effect)`: the effect for every binding of the variables."""

    params: tuple[TypedName, ...]
    effect: Effect
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class WhenEffect:
    """Conditional effect `(when condition effect)`; the condition is read in the old state."""

    condition: Condition
    effect: Effect
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class IncreaseCost:
    """`(increase (total-cost) amount)`, amount a number or a static `FunctionTerm`."""

    amount: int | float | FunctionTerm
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


Effect = AddEffect | DelEffect | AndEffect | ForAllEffect | WhenEffect | IncreaseCost


# ----------------------------------------------------------------------------- top level


@dataclass(frozen=True, slots=True)
class Action:
    """An action schema; `precondition`/`effect` are None when the section is absent."""

    name: str
    params: tuple[TypedName, ...]
    precondition: Condition | None
    effect: Effect | None
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Domain:
    """A parsed `(define (domain NAME) ...)`; `loc` is the domain name's token."""

    name: str
    requirements: tuple[str, ...]
    types: tuple[TypeDecl, ...]
    constants: tuple[TypedName, ...]
    predicates: tuple[PredicateDecl, ...]
    functions: tuple[FunctionDecl, ...]
    actions: tuple[Action, ...]
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class FunctionAssign:
    """An initial function value in `:init`, `(= (travel-slow n0 n1) 6)`."""

    function: FunctionTerm
    value: int | float
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Metric:
    """`(:metric minimize (total-cost))`: the only metric supported."""

    direction: str
    expression: FunctionTerm
    loc: Location = field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Problem:
    """A parsed `(define (problem NAME) (:domain D) ...)`.

    `init` holds ground `Atom`s (args are `Constant`s) and `FunctionAssign`s; `domain_loc` is
    where the domain name was written (for "problem names another domain").
    """

    name: str
    domain_name: str
    requirements: tuple[str, ...]
    objects: tuple[TypedName, ...]
    init: tuple[Atom | FunctionAssign, ...]
    goal: Condition
    metric: Metric | None = None
    loc: Location = field(default=NOWHERE, compare=False, repr=False)
    domain_loc: Location = field(default=NOWHERE, compare=False, repr=False)


__all__ = [
    "NOWHERE",
    "Action",
    "AddEffect",
    "And",
    "AndEffect",
    "Atom",
    "Condition",
    "Constant",
    "DelEffect",
    "Domain",
    "Effect",
    "Equals",
    "Exists",
    "ForAll",
    "ForAllEffect",
    "FunctionAssign",
    "FunctionDecl",
    "FunctionTerm",
    "Imply",
    "IncreaseCost",
    "Metric",
    "Not",
    "Or",
    "PredicateDecl",
    "Problem",
    "Term",
    "Truth",
    "TypeDecl",
    "TypedName",
    "Variable",
    "WhenEffect",
]
