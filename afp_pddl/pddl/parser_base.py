"""The parser's shared ground: token helpers, names and numbers, typed lists, `define` headers.

`BaseParser` is one pass over a token list (``i`` is the index of the next token); the
expression, domain and problem parsers build on it (see `afp_pddl.pddl.parser`). Every failure
raises `PDDLError` at the offending token, saying what was expected.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import fields

from afp_pddl.errors import PDDLError, PDDLUnsupportedError
from afp_pddl.pddl.ast import (
    AddEffect,
    And,
    AndEffect,
    Atom,
    Constant,
    DelEffect,
    Not,
    PredicateDecl,
    Term,
    TypedName,
    Variable,
)
from afp_pddl.pddl.lexer import Tokens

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
"""The PDDL keywords. Each is a keyword only where the grammar expects one (right after the '('
of a condition, an effect or a type, or in the file header); anywhere a name is expected it is
a name, so an object, a type or a predicate may be called `or` (as in IPC blocks problems)."""

CONNECTIVES = frozenset({"and", "or", "not", "imply", "exists", "forall", "when"})
NUMERIC_EFFECTS = frozenset({"increase", "decrease", "assign", "scale-up", "scale-down"})
"""Heads that open a condition or an effect: each is followed by '(' or ')'. Followed by a name
or a variable instead, the word is the predicate of an atom, `(and x)`; so a predicate with one
of these names needs at least one parameter."""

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


def parse_number(token: str) -> int | float | None:
    """`token` as an int or a float when it is a PDDL number, else None (also for a float too
    large to represent, such as 1e999, which would print back as 'inf')."""
    if _INT.match(token):
        return int(token)
    if _FLOAT.match(token):
        value = float(token)
        return value if math.isfinite(value) else None
    return None



class BaseParser:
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

    # ------------------------------------------------------------------ file structure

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

    def is_name(self, tok: str) -> bool:
        """Whether tok is a valid name; valid ones are remembered in ``names`` (files repeat
        names: test ``tok in self.names`` first)."""
        if _NAME.match(tok):
            self.names.add(tok)
            return True
        return False

    def atom_head(self, hi: int) -> bool:
        """Whether the word at token hi, just after a '(', names the predicate of an atom: a
        keyword only where the grammar allows that keyword, else a name (see RESERVED)."""
        t = self.t
        head = t[hi]
        if head in CONNECTIVES or head in NUMERIC_EFFECTS:
            nxt = t[hi + 1]
            return bool(_NAME.match(nxt) or _VARIABLE.match(nxt))
        if head == "preference":  # (preference NAME (...))
            return t[hi + 2] != "("
        return head in self.names or self.is_name(head)

    def is_variable(self, tok: str) -> bool:
        """Whether tok is a valid ?variable; valid ones are remembered in ``variables``."""
        if _VARIABLE.match(tok):
            self.variables.add(tok)
            return True
        return False
