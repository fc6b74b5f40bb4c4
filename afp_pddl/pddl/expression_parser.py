"""Parsing conditions (preconditions, goals, effect conditions) and effects.

Conditions and effects nest at most `MAX_DEPTH` deep, so absurd input is a `PDDLError` and
never a `RecursionError`.
"""

from __future__ import annotations

from afp_pddl.pddl.ast import (
    Atom,
    Condition,
    Effect,
    Equals,
    Exists,
    ForAll,
    ForAllEffect,
    FunctionTerm,
    Imply,
    IncreaseCost,
    Or,
    Term,
    WhenEffect,
)
from afp_pddl.pddl.parser_base import (
    _EOF,
    _NAME,
    CONNECTIVES,
    MAX_DEPTH,
    RESERVED,
    BaseParser,
    _add_effect,
    _and,
    _and_effect,
    _atom,
    _del_effect,
    _not,
    parse_number,
)

_SLOW_HEADS = RESERVED | {"at", "over"}
"""Heads that the fast path does not take as atoms: keywords, and `at`/`over` (temporal)."""


class ExpressionParser(BaseParser):
    """`BaseParser` plus conditions, atoms, effects and action costs."""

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
        if head in self.names and head not in _SLOW_HEADS \
                or head in RESERVED and self.atom_head(hi):
            return self.atom_rest(o)  # a predicate seen before, or a connective word as one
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
        if head in self.names and head not in _SLOW_HEADS \
                or head in RESERVED and self.atom_head(hi):
            atom = self.atom_rest(o)  # a predicate seen before, or a connective word as one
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
            if t[self.i] == "(" and (t[self.i + 1] == "=" or t[self.i + 1] in CONNECTIVES
                                     and not self.atom_head(self.i + 1)):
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
