"""Parsing problem files: header, objects, the initial state, the goal, the metric."""

from __future__ import annotations

from afp_pddl.pddl.ast import (
    Atom,
    Condition,
    Constant,
    FunctionAssign,
    FunctionTerm,
    Metric,
    Problem,
    TypedName,
)
from afp_pddl.pddl.expression_parser import ExpressionParser
from afp_pddl.pddl.parser_base import (
    _NAME,
    _VARIABLE,
    _atom,
    _constant,
    parse_number,
)


class ProblemParser(ExpressionParser):
    """Parses one problem file's tokens (`problem`)."""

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
            if _NAME.match(tok):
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
