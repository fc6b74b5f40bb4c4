"""Recursive-descent parser for PDDL domains and problems -> `afp_pddl.pddl.ast` nodes.

It covers STRIPS, typing (hierarchies, `either`), negative and disjunctive preconditions,
equality, quantified preconditions, conditional effects (ADL) and action costs
(`(increase (total-cost) N)` with a number or a static function term, `(:functions ...)`,
`(= (f a b) 6)` in `:init`, `(:metric minimize (total-cost))`). Everything else PDDL has
(durative actions, numeric fluents, derived predicates, timed initial literals, preferences,
constraints, other numeric effects) raises `PDDLUnsupportedError` naming the construct and where it
is. Every other problem raises `PDDLError` at the offending token, saying what was expected; no
other exception escapes for any input.

The parser is purely syntactic: names are not resolved here (see `checks`), and requirements are
not enforced (real IPC files use quantifiers without declaring them).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path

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
    Exists,
    ForAll,
    ForAllEffect,
    FunctionAssign,
    FunctionDecl,
    FunctionTerm,
    Imply,
    IncreaseCost,
    Metric,
    Not,
    Or,
    PredicateDecl,
    Problem,
    Term,
    TypeDecl,
    TypedName,
    Variable,
    WhenEffect,
)
from afp_pddl.pddl.lexer import Tokens, read_text, tokenize

SUPPORTED_REQUIREMENTS = (
    ":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality",
    ":existential-preconditions", ":universal-preconditions", ":quantified-preconditions",
    ":conditional-effects", ":adl", ":action-costs",
)

UNSUPPORTED_REQUIREMENTS = {
    ":durative-actions": "durative actions",
    ":duration-inequalities": "duration inequalities",
    ":continuous-effects": "continuous effects",
    ":fluents": "numeric fluents",
    ":numeric-fluents": "numeric fluents",
    ":object-fluents": "object fluents",
    ":derived-predicates": "derived predicates",
    ":timed-initial-literals": "timed initial literals",
    ":preferences": "preferences",
    ":constraints": "constraints",
    ":time": "continuous time",
    ":open-world": "open-world semantics",
    ":true-negation": "true negation",
    ":ucpop": "UCPOP (:adl plus derived predicates and safety constraints)",
    ":domain-axioms": "domain axioms",
    ":safety-constraints": "safety constraints",
    ":expression-evaluation": "expression evaluation",
    ":action-expansions": "action expansions",
    ":foreach-expansions": "foreach expansions",
    ":dag-expansions": "DAG expansions",
    ":subgoals-through-axioms": "subgoals through axioms",
    ":numbers": "numbers",
}

_NAME = re.compile(r"[a-z][a-z0-9_\-]*\Z")
_VARIABLE = re.compile(r"\?[a-z][a-z0-9_\-]*\Z")
_INT = re.compile(r"-?\d+\Z")
_FLOAT = re.compile(r"-?(?:\d+\.\d*|\.\d+|\d+)(?:e[+-]?\d+)?\Z")

RESERVED = frozenset({
    "and", "or", "not", "imply", "exists", "forall", "when", "either", "increase", "decrease",
    "assign", "scale-up", "scale-down", "preference", "define", "domain", "problem",
})
"""Words that cannot name a predicate, type, action or object (the printer could not write them)."""

_EOF = ""  # sentinel after the last token; never a real token


def _builder(cls: type) -> Callable:
    """A function building a ``cls`` node from all its field values, in field order.

    It gives the very object ``cls(...)`` would (no node class has a ``__post_init__``), about
    twice as fast: a frozen dataclass's ``__init__`` sets every field through
    ``object.__setattr__``, while this sets the slots directly. Parsing builds one node per
    name token, so this is a good part of the parse time.
    """
    if hasattr(cls, "__post_init__") or "__slots__" not in vars(cls):
        raise TypeError(f"{cls.__name__}: only slotted node classes without __post_init__")
    sets = tuple(cls.__dict__[f.name].__set__ for f in fields(cls))
    new = object.__new__
    if len(sets) == 2:
        s0, s1 = sets

        def build2(a, b):
            o = new(cls)
            s0(o, a)
            s1(o, b)
            return o
        return build2
    if len(sets) == 3:
        s0, s1, s2 = sets

        def build3(a, b, c):
            o = new(cls)
            s0(o, a)
            s1(o, b)
            s2(o, c)
            return o
        return build3
    if len(sets) == 4:
        s0, s1, s2, s3 = sets

        def build4(a, b, c, d):
            o = new(cls)
            s0(o, a)
            s1(o, b)
            s2(o, c)
            s3(o, d)
            return o
        return build4
    return cls


_variable = _builder(Variable)
_constant = _builder(Constant)
_atom = _builder(Atom)
_typed_name = _builder(TypedName)
_and = _builder(And)
_not = _builder(Not)
_add_effect = _builder(AddEffect)
_del_effect = _builder(DelEffect)
_and_effect = _builder(AndEffect)
_predicate_decl = _builder(PredicateDecl)

MAX_DEPTH = 200
"""Deepest nesting of conditions and effects accepted (keeps the parser off Python's recursion
limit, so absurd input is a PDDLError and never a RecursionError)."""


def parse_domain(text: str | bytes, file: str | None = None) -> Domain:
    """Parse the text of a domain file; `file` only labels error locations."""
    return _Parser(tokenize(text, file)).domain()


def parse_problem(text: str | bytes, file: str | None = None) -> Problem:
    """Parse the text of a problem file; `file` only labels error locations."""
    return _Parser(tokenize(text, file)).problem()


def parse_domain_file(path: str | Path) -> Domain:
    """Read and parse a domain file (unreadable, binary or non-UTF-8 files raise PDDLError)."""
    return parse_domain(read_text(path), str(path))


def parse_problem_file(path: str | Path) -> Problem:
    """Read and parse a problem file (unreadable, binary or non-UTF-8 files raise PDDLError)."""
    return parse_problem(read_text(path), str(path))


def parse_number(token: str) -> int | float | None:
    """`token` as an int or a float when it is a PDDL number, else None (also for a float too
    large to represent, such as 1e999, which would print back as 'inf')."""
    if _INT.match(token):
        return int(token)
    if _FLOAT.match(token):
        value = float(token)
        return value if math.isfinite(value) else None
    return None


class _Parser:
    """One pass over a token list; `i` is the index of the next token."""

    def __init__(self, tokens: Tokens):
        self.tokens = tokens
        self.t = tokens.text + [_EOF]
        self.i = 0
        self.depth = 0  # nesting of condition()/effect() calls
        self.names: set[str] = set()  # tokens already known to be valid names
        self.variables: set[str] = set()  # tokens already known to be valid ?variables
        self.loc = tokens.locator()

    # ------------------------------------------------------------------ low-level helpers

    def where(self, i: int) -> str:
        """`line:col` of token i, for messages that refer to another place."""
        loc = self.loc(i)
        return f"{loc.line}:{loc.col}"

    def found(self, i: int) -> str:
        """What token i is, for "found ..." in messages: `'(:action'` rather than just `'('`."""
        t = self.t
        tok = t[i]
        if tok == _EOF:
            return "end of file"
        if tok == "(" and t[i + 1] not in ("(", ")", _EOF):
            return f"'({t[i + 1]}'"
        return f"'{tok}'"

    def fail(self, message: str, i: int | None = None) -> None:
        raise PDDLError(message, self.loc(self.i if i is None else i))

    def unsupported(self, message: str, i: int) -> None:
        raise PDDLUnsupportedError(message, self.loc(i))

    def opener(self, o: int) -> str:
        """How to name the list opened at token o in messages, e.g. "(:action move"."""
        t = self.t
        head = t[o + 1] if o + 1 < len(t) else _EOF
        if head in ("(", ")", _EOF):
            return "("
        text = "(" + head
        if head in (":action", "domain", "problem") and t[o + 2] not in ("(", ")", _EOF):
            text += " " + t[o + 2]
        return text

    def open(self, what: str) -> int:
        """Consume '(' and return its index; else fail saying `what` was expected."""
        i = self.i
        if self.t[i] != "(":
            self.fail(f"expected {what}, found {self.found(i)}")
        self.i = i + 1
        return i

    def close(self, o: int) -> None:
        """Consume the ')' that closes the list opened at token o."""
        i = self.i
        if self.t[i] != ")":
            self.fail(
                f"expected ')' to close '{self.opener(o)}' opened at {self.where(o)}, "
                f"found {self.found(i)}"
            )
        self.i = i + 1

    def word(self, expected: str, what: str) -> int:
        i = self.i
        if self.t[i] != expected:
            self.fail(f"expected '{expected}' {what}, found {self.found(i)}")
        self.i = i + 1
        return i

    def name(self, what: str) -> tuple[str, int]:
        """Consume a name (not a variable, keyword, number or reserved word)."""
        i = self.i
        tok = self.t[i]
        if tok not in self.names and not self.is_name(tok):
            self.fail(f"expected {what} (a name), found {self.found(i)}")
        self.i = i + 1
        return tok, i

    def term(self) -> Term:
        i = self.i
        tok = self.t[i]
        if tok in self.variables or self.is_variable(tok):
            self.i = i + 1
            return _variable(tok, self.loc(i))
        if tok in self.names or self.is_name(tok):
            self.i = i + 1
            return _constant(tok, self.loc(i))
        if tok == "(":
            self.unsupported("function terms as arguments (object fluents) are not supported", i)
        if parse_number(tok) is not None:
            self.unsupported(f"numeric term {tok} (numeric fluents are not supported)", i)
        self.fail(f"expected a term (a ?variable or an object name), found {self.found(i)}")
        raise AssertionError  # unreachable

    def number(self, what: str) -> int | float:
        i = self.i
        value = parse_number(self.t[i])
        if value is None:
            self.fail(f"expected {what} (a number), found {self.found(i)}")
        self.i = i + 1
        return value

    def end_of_input(self, what: str) -> None:
        if self.t[self.i] != _EOF:
            self.fail(f"unexpected {self.found(self.i)} after the end of the {what}")

    # ------------------------------------------------------------------ typed lists

    def type_spec(self) -> tuple[tuple[str, ...], int]:
        """A type after '-': a name or `(either t1 t2 ...)`; returns the types and their token."""
        i = self.i
        if self.t[i] == "(":
            self.i += 1
            self.word("either", "after '(' in a type")
            types: list[str] = []
            while self.t[self.i] != ")":
                types.append(self.name("a type name in '(either ...)'")[0])
            if not types:
                self.fail("'(either)' needs at least one type")
            self.close(i)
            return tuple(dict.fromkeys(types)), i
        return (self.name("a type after '-'")[0],), i

    def typed_list(self, variables: bool, what: str) -> list[TypedName]:
        """`a b - t c - (either u v) d` up to (not including) ')': names or ?variables."""
        result: list[TypedName] = []
        pending: list[int] = []  # token indices of the names waiting for their type
        known, valid = (self.variables, self.is_variable) if variables else \
            (self.names, self.is_name)
        t = self.t
        loc = self.loc
        i = self.i
        while True:
            tok = t[i]
            if tok == ")":
                break
            if tok == "-":
                if not pending:
                    self.i = i
                    self.fail(f"'-' must follow the {what}s it gives a type to")
                self.i = i + 1
                types, ti = self.type_spec()
                tloc = loc(ti)
                result.extend([_typed_name(t[j], types, loc(j), tloc) for j in pending])
                pending = []
                i = self.i
            elif tok in known or valid(tok):
                pending.append(i)
                i += 1
            else:
                self.i = i
                article = "an" if what[0] in "aeiou" else "a"
                self.fail(f"expected {article} {what}, '-' or ')', found {self.found(i)}")
        self.i = i
        for j in pending:
            lj = loc(j)
            result.append(_typed_name(t[j], ("object",), lj, lj))
        return result

    def parameters(self, what: str) -> tuple[TypedName, ...]:
        """`(?x ?y - t)`: a parenthesised typed list of variables."""
        o = self.open(f"'(' to start the {what}")
        params = self.typed_list(True, "?variable")
        self.close(o)
        return tuple(params)

    # ------------------------------------------------------------------ domain

    def define(self, kind: str) -> tuple[int, str, int]:
        """`(define (KIND NAME)`: returns the index of the outer '(', the name and its token."""
        o = self.open(f"'(define ({kind} NAME) ...)'")
        self.word("define", "after '('")
        o2 = self.open(f"'({kind} NAME)' after 'define'")
        head = self.t[self.i]
        if head != kind and head in ("domain", "problem"):
            self.fail(f"this is a {head} file, expected a {kind}")
        self.word(kind, "after '(define ('")
        name, ni = self.name(f"the {kind} name")
        self.close(o2)
        return o, name, ni

    def section(self, kind: str, seen: dict[str, int], outer: int) -> tuple[int, str]:
        """Consume '(' and a section keyword; returns the '(' index and the keyword.

        `outer` is the '(' of the define, for the message when input ends too early.
        """
        if self.t[self.i] == _EOF:
            self.close(outer)
        o = self.open(f"'(' to start a {kind} section or ')' to end the {kind}")
        key = self.t[self.i]
        if not key.startswith(":"):
            self.fail(f"expected a {kind} section keyword such as ':predicates', "
                      f"found {self.found(self.i)}")
        if key in seen and key != ":action":
            self.fail(f"duplicate '{key}' section (the first is at {self.where(seen[key])})")
        seen[key] = o
        self.i += 1
        return o, key

    def domain(self) -> Domain:
        o, name, ni = self.define("domain")
        requirements: tuple[str, ...] = ()
        types: dict[str, list] = {}
        type_locs: dict[str, Location] = {}
        constants: list[TypedName] = []
        predicates: list[PredicateDecl] = []
        functions: list[FunctionDecl] = []
        actions: list[Action] = []
        seen: dict[str, int] = {}
        t = self.t
        while t[self.i] != ")":
            so, key = self.section("domain", seen, o)
            if key == ":requirements":
                requirements = self.requirements()
            elif key == ":types":
                for tn in self.typed_list(False, "type name"):
                    if tn.name == "object" and tn.types == ("object",):
                        continue  # declaring the root adds nothing; it is always there
                    lst = types.setdefault(tn.name, [])
                    type_locs.setdefault(tn.name, tn.loc)
                    lst.extend(p for p in tn.types if p not in lst)
            elif key == ":constants":
                constants = self.typed_list(False, "constant name")
            elif key == ":predicates":
                predicates = self.predicates(so)
            elif key == ":functions":
                functions = self.functions(so)
            elif key == ":action":
                actions.append(self.action(so))
                continue  # action() consumed the closing ')'
            elif key == ":durative-action":
                self.unsupported("durative actions (:durative-action) are not supported", so + 1)
            elif key == ":derived":
                self.unsupported("derived predicates (:derived) are not supported", so + 1)
            elif key == ":constraints":
                self.unsupported("constraints (:constraints) are not supported", so + 1)
            elif key in (":process", ":event"):
                self.unsupported(f"PDDL+ {key[1:]}es ({key}) are not supported", so + 1)
            else:
                self.fail(f"unknown domain section '{key}' (expected :requirements, :types, "
                          f":constants, :predicates, :functions or :action)", so + 1)
            self.close(so)
        self.close(o)
        self.end_of_input("domain")
        type_decls = tuple(TypeDecl(n, tuple(p), type_locs[n]) for n, p in types.items())
        return Domain(name, requirements, type_decls, tuple(constants), tuple(predicates),
                      tuple(functions), tuple(actions), self.loc(ni))

    def requirements(self) -> tuple[str, ...]:
        reqs: list[str] = []
        while self.t[self.i] != ")":
            i = self.i
            tok = self.t[i]
            if tok in UNSUPPORTED_REQUIREMENTS:
                self.unsupported(f"requirement '{tok}' ({UNSUPPORTED_REQUIREMENTS[tok]}) "
                                 f"is not supported", i)
            if tok not in SUPPORTED_REQUIREMENTS:
                if tok.startswith(":"):
                    self.fail(f"unknown requirement '{tok}' (supported: "
                              f"{' '.join(SUPPORTED_REQUIREMENTS)})", i)
                self.fail(f"expected a requirement such as ':strips' or ')', found "
                          f"{self.found(i)}", i)
            if tok not in reqs:
                reqs.append(tok)
            self.i = i + 1
        return tuple(reqs)

    def section_ended(self, so: int) -> None:
        """Fail with "expected ')' to close '(:predicates'" when the next section starts already."""
        t = self.t
        i = self.i
        if t[i] == _EOF or (t[i] == "(" and t[i + 1].startswith(":")):
            self.close(so)

    def predicates(self, so: int) -> list[PredicateDecl]:
        result: list[PredicateDecl] = []
        while self.t[self.i] != ")":
            self.section_ended(so)
            o = self.open("'(' to start a predicate declaration '(name ?x ...)' or ')'")
            name, ni = self.name("a predicate name")
            params = self.typed_list(True, "?variable")
            self.close(o)
            result.append(_predicate_decl(name, tuple(params), self.loc(ni)))
        return result

    def functions(self, so: int) -> list[FunctionDecl]:
        result: list[FunctionDecl] = []
        pending: list[tuple[str, tuple[TypedName, ...], int]] = []
        while self.t[self.i] != ")":
            self.section_ended(so)
            if self.t[self.i] == "-":
                if not pending:
                    self.fail("'-' must follow the functions it gives a type to")
                self.i += 1
                ti = self.i
                if self.t[ti] != "number":
                    if self.t[ti] == "(" or _NAME.match(self.t[ti]):
                        self.unsupported(f"function type {self.found(ti)} (object fluents) is "
                                         f"not supported; functions must be of type number", ti)
                    self.fail(f"expected 'number' after '-', found {self.found(ti)}")
                self.i += 1
                result.extend(FunctionDecl(n, p, "number", self.loc(j)) for n, p, j in pending)
                pending = []
                continue
            o = self.open("'(' to start a function declaration '(name ?x ...)', '-' or ')'")
            name, ni = self.name("a function name")
            params = self.typed_list(True, "?variable")
            self.close(o)
            pending.append((name, tuple(params), ni))
        result.extend(FunctionDecl(n, p, "number", self.loc(j)) for n, p, j in pending)
        return result

    def action(self, o: int) -> Action:
        name, ni = self.name("the action name")
        params: tuple[TypedName, ...] = ()
        pre: Condition | None = None
        eff: Effect | None = None
        seen: dict[str, int] = {}
        t = self.t
        while t[self.i] != ")":
            ki = self.i
            key = t[ki]
            if key in seen:
                self.fail(f"duplicate '{key}' in action '{name}' (the first is at "
                          f"{self.where(seen[key])})")
            if key == ":parameters":
                self.i += 1
                params = self.parameters("parameter list of action '" + name + "'")
            elif key == ":precondition":
                self.i += 1
                pre = self.condition()
            elif key == ":effect":
                self.i += 1
                eff = self.effect()
            elif key in (":duration", ":condition"):
                self.unsupported(f"'{key}' belongs to durative actions, which are not supported",
                                 ki)
            else:
                self.fail(f"expected ':parameters', ':precondition', ':effect' or ')' to close "
                          f"'{self.opener(o)}' opened at {self.where(o)}, found {self.found(ki)}")
            seen[key] = ki
        self.close(o)
        return Action(name, params, pre, eff, self.loc(ni))

    # ------------------------------------------------------------------ conditions

    def too_deep(self) -> None:
        """Fail: conditions or effects nest deeper than MAX_DEPTH."""
        self.fail(f"conditions or effects nested more than {MAX_DEPTH} deep")

    def condition(self) -> Condition:
        """A goal description: literal, and/or/not/imply, exists/forall, `=`."""
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.too_deep()
        result = self._condition()
        self.depth -= 1
        return result

    def _condition(self) -> Condition:
        o = self.open("a condition '(...)'")
        t = self.t
        hi = self.i
        head = t[hi]
        if head in self.names and head != "at" and head != "over":
            return self.atom_rest(o)  # a predicate seen before (not a connective: reserved)
        if head == ")":
            self.i = hi + 1
            return _and((), self.loc(o))
        if head == "and" or head == "or":
            self.i = hi + 1
            parts = []
            while t[self.i] == "(":
                parts.append(self.condition())
            self.close(o)
            kind = _and if head == "and" else Or
            return kind(tuple(parts), self.loc(hi))
        if head == "not":
            self.i = hi + 1
            inner = self.condition()
            self.close(o)
            return _not(inner, self.loc(hi))
        if head == "imply":
            self.i = hi + 1
            a = self.condition()
            b = self.condition()
            self.close(o)
            return Imply(a, b, self.loc(hi))
        if head == "exists" or head == "forall":
            self.i = hi + 1
            params = self.parameters(f"variable list of '{head}'")
            body = self.condition()
            self.close(o)
            kind = Exists if head == "exists" else ForAll
            return kind(params, body, self.loc(hi))
        if head == "=":
            self.i = hi + 1
            nxt = t[self.i]
            if nxt == "(" or parse_number(nxt) is not None:
                self.unsupported("numeric comparison '(= ...)' of function values "
                                 "(numeric fluents) is not supported", hi)
            a = self.term()
            b = self.term()
            self.close(o)
            return Equals(a, b, self.loc(hi))
        if head in ("<", ">", "<=", ">="):
            self.unsupported(f"numeric comparison '({head} ...)' (numeric fluents) is not "
                             f"supported", hi)
        if head == "preference":
            self.unsupported("preferences are not supported", hi)
        if head in ("at", "over") and t[hi + 1] in ("start", "end", "all") and t[hi + 2] == "(":
            self.unsupported(f"temporal condition '({head} {t[hi + 1]} ...)' (durative "
                             f"actions) is not supported", hi)
        return self.atom_rest(o)

    def atom_rest(self, o: int) -> Atom:
        """The rest of `(pred term ...)` after its '(' at token o."""
        name, ni = self.name("a predicate name or a connective (and, or, not, ...)")
        args: list[Term] = []
        t = self.t
        while t[self.i] not in (")", "(", _EOF):
            args.append(self.term())
        self.close(o)
        return _atom(name, tuple(args), self.loc(ni))

    def atom(self, what: str) -> Atom:
        o = self.open(what)
        return self.atom_rest(o)

    # ------------------------------------------------------------------ effects

    def effect(self) -> Effect:
        """An effect: literal, and, forall, when, `(increase (total-cost) X)`."""
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.too_deep()
        result = self._effect()
        self.depth -= 1
        return result

    def _effect(self) -> Effect:
        o = self.open("an effect '(...)'")
        t = self.t
        hi = self.i
        head = t[hi]
        if head in self.names and head != "at" and head != "over":
            atom = self.atom_rest(o)  # a predicate seen before (not a keyword: reserved)
            return _add_effect(atom, atom.loc)
        if head == ")":
            self.i = hi + 1
            return _and_effect((), self.loc(o))
        if head == "and":
            self.i = hi + 1
            parts = []
            while t[self.i] == "(":
                parts.append(self.effect())
            self.close(o)
            return _and_effect(tuple(parts), self.loc(hi))
        if head == "not":
            self.i = hi + 1
            if t[self.i] == "(" and t[self.i + 1] in ("=", "not", "and", "or"):
                self.fail(f"expected an atom to delete after '(not', found '({t[self.i + 1]}'",
                          self.i + 1)
            atom = self.atom("an atom after '(not' in an effect")
            self.close(o)
            return _del_effect(atom, self.loc(hi))
        if head == "forall":
            self.i = hi + 1
            params = self.parameters("variable list of 'forall'")
            inner = self.effect()
            self.close(o)
            return ForAllEffect(params, inner, self.loc(hi))
        if head == "when":
            self.i = hi + 1
            cond = self.condition()
            inner = self.effect()
            self.close(o)
            return WhenEffect(cond, inner, self.loc(hi))
        if head == "increase":
            self.i = hi + 1
            fo = self.open("'(total-cost)' after 'increase'")
            fi = self.i
            if t[fi] != "total-cost" or t[fi + 1] != ")":
                if not _NAME.match(t[fi]):
                    self.fail(f"expected '(total-cost)' after 'increase', found "
                              f"{self.found(fi)}", fi)
                shown = t[fi] if t[fi + 1] == ")" else t[fi] + " ..."
                self.unsupported(f"numeric effect '(increase ({shown}) ...)': only "
                                 f"'(increase (total-cost) N)' is supported", fi)
            self.i = fi + 1
            self.close(fo)
            amount = self.cost_amount()
            self.close(o)
            return IncreaseCost(amount, self.loc(hi))
        if head in ("decrease", "assign", "scale-up", "scale-down"):
            self.unsupported(f"numeric effect '({head} ...)': only '(increase (total-cost) N)' "
                             f"is supported", hi)
        if head in ("at", "over") and t[hi + 1] in ("start", "end", "all") and t[hi + 2] == "(":
            self.unsupported(f"temporal effect '({head} {t[hi + 1]} ...)' (durative actions) "
                             f"is not supported", hi)
        if head in ("or", "imply", "exists", "="):
            self.fail(f"'{head}' is a condition, not an effect (use 'when' for a conditional "
                      f"effect)", hi)
        atom = self.atom_rest(o)
        return _add_effect(atom, atom.loc)

    def cost_amount(self) -> int | float | FunctionTerm:
        i = self.i
        tok = self.t[i]
        if tok == "(":
            self.i = i + 1
            head = self.t[self.i]
            if head in ("+", "-", "*", "/"):
                self.unsupported(f"arithmetic expression '({head} ...)' as a cost (only a "
                                 f"number or a static function term is supported)", self.i)
            name, ni = self.name("a function name")
            args: list[Term] = []
            while self.t[self.i] not in (")", "(", _EOF):
                args.append(self.term())
            self.close(i)
            return FunctionTerm(name, tuple(args), self.loc(ni))
        return self.number("a cost after '(increase (total-cost)'")

    # ------------------------------------------------------------------ problem

    def problem(self) -> Problem:
        o, name, ni = self.define("problem")
        do = self.open("'(:domain NAME)' after the problem name")
        self.word(":domain", "after '('")
        domain_name, di = self.name("the domain name")
        self.close(do)
        requirements: tuple[str, ...] = ()
        objects: list[TypedName] = []
        init: list[Atom | FunctionAssign] = []
        goal: Condition | None = None
        metric: Metric | None = None
        seen: dict[str, int] = {}
        t = self.t
        while t[self.i] != ")":
            so, key = self.section("problem", seen, o)
            if key == ":requirements":
                requirements = self.requirements()
            elif key == ":objects":
                objects = self.typed_list(False, "object name")
            elif key == ":init":
                init = self.init()
            elif key == ":goal":
                goal = self.condition()
            elif key == ":metric":
                metric = self.metric(so)
            elif key == ":constraints":
                self.unsupported("constraints (:constraints) are not supported", so + 1)
            elif key == ":length":
                self.unsupported("':length' (PDDL 1.2 plan length hints) is not supported",
                                 so + 1)
            else:
                self.fail(f"unknown problem section '{key}' (expected :requirements, :objects, "
                          f":init, :goal or :metric)", so + 1)
            self.close(so)
        self.close(o)
        self.end_of_input("problem")
        if goal is None:
            self.fail(f"problem '{name}' has no '(:goal ...)' section", ni)
        return Problem(name, domain_name, requirements, tuple(objects), tuple(init), goal,
                       metric, self.loc(ni), self.loc(di))

    def is_name(self, tok: str) -> bool:
        """Whether tok is a valid name; valid ones are remembered in ``names`` (files repeat
        names: test ``tok in self.names`` first)."""
        if _NAME.match(tok) and tok not in RESERVED:
            self.names.add(tok)
            return True
        return False

    def is_variable(self, tok: str) -> bool:
        """Whether tok is a valid ?variable; valid ones are remembered in ``variables``."""
        if _VARIABLE.match(tok):
            self.variables.add(tok)
            return True
        return False

    def init(self) -> list[Atom | FunctionAssign]:
        result: list[Atom | FunctionAssign] = []
        t = self.t
        loc = self.loc
        names, is_name = self.names, self.is_name
        while t[self.i] == "(":
            # Fast path for the common `(pred obj ...)`; anything else takes the general path.
            o = self.i
            head = t[o + 1]
            if head in names or is_name(head):
                j = o + 2
                args: list[Constant] = []
                tok = t[j]
                while tok in names or is_name(tok):
                    args.append(_constant(tok, loc(j)))
                    j += 1
                    tok = t[j]
                if tok == ")":
                    result.append(_atom(head, tuple(args), loc(o + 1)))
                    self.i = j + 1
                    continue
            hi = o + 1
            head = t[hi]
            if head == "=":
                self.i = hi + 1
                fo = self.open("'(function object ...)' after '(='")
                fname, fi = self.name("a function name")
                args = self.ground_args(fo)
                value = self.number("a function value")
                self.close(o)
                result.append(FunctionAssign(FunctionTerm(fname, args, self.loc(fi)), value,
                                             self.loc(hi)))
                continue
            if head == "not":
                self.fail("negative literal in ':init' (the initial state is closed-world: "
                          "leave false atoms out)", hi)
            if head == "at" and parse_number(t[hi + 1]) is not None:
                self.unsupported("timed initial literals '(at TIME ...)' are not supported", hi)
            self.i = hi
            name, ni = self.name("a predicate name in ':init'")
            result.append(_atom(name, self.ground_args(o), self.loc(ni)))
        if t[self.i] != ")":
            self.fail(f"expected an initial atom '(...)' or ')' to close '(:init', found "
                      f"{self.found(self.i)}")
        return result

    def ground_args(self, o: int) -> tuple[Constant, ...]:
        """Object names up to the ')' closing the list opened at o (consumed)."""
        args: list[Constant] = []
        t = self.t
        while True:
            i = self.i
            tok = t[i]
            if tok == ")":
                self.i = i + 1
                return tuple(args)
            if _NAME.match(tok) and tok not in RESERVED:
                args.append(_constant(tok, self.loc(i)))
                self.i = i + 1
            elif _VARIABLE.match(tok):
                self.fail(f"expected an object name, found variable '{tok}' (':init' is ground)")
            else:
                self.close(o)

    def metric(self, so: int) -> Metric:
        di = self.i
        direction = self.t[di]
        if direction == "maximize":
            self.unsupported("'(:metric maximize ...)' is not supported (only minimize "
                             "(total-cost))", di)
        if direction != "minimize":
            self.fail(f"expected 'minimize' after ':metric', found {self.found(di)}")
        self.i = di + 1
        ei = self.i
        if self.t[ei] != "(" or self.t[ei + 1] != "total-cost" or self.t[ei + 2] != ")":
            self.unsupported("metric expression: only '(:metric minimize (total-cost))' is "
                             "supported", ei)
        self.i = ei + 3
        return Metric("minimize", FunctionTerm("total-cost", (), self.loc(ei + 1)), self.loc(di))
