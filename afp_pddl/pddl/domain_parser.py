"""Parsing domain files: header, requirements, types, constants, predicates, functions,
actions."""

from __future__ import annotations

from afp_pddl.errors import Location
from afp_pddl.pddl.ast import (
    Action,
    Condition,
    Domain,
    Effect,
    FunctionDecl,
    PredicateDecl,
    TypeDecl,
    TypedName,
)
from afp_pddl.pddl.expression_parser import ExpressionParser
from afp_pddl.pddl.parser_base import (
    _EOF,
    _NAME,
    RESERVED,
    _predicate_decl,
)


class DomainParser(ExpressionParser):
    """Parses one domain file's tokens (`domain`)."""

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
            if not params and name in RESERVED:
                self.fail(f"predicate '{name}' needs a parameter: '({name})' is read as the "
                          f"keyword '{name}'", ni)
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
