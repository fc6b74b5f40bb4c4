"""Compiles the instantiation of STRIPS-like action schemas into small Python functions.

For a schema whose precondition is a conjunction of literals and whose effects are
unconditional literals, grounding one binding means building a handful of fact tuples. A generic
walk over the AST costs several calls per fact; instead we write, per schema, one function

    def inst_3(b, static):            # b: the binding tuple, static: set of static facts
        v0, v1, = b[0], b[1],
        if ('road', v1, v0,) in static: return None      # (not (road ?y ?x)), static
        return (('at', v0,), ), (), (('at', v1,), ), (('at', v0,), )

returning (positive fluent preconditions, negative fluent preconditions, adds, deletes), and
compile all of them in one ``compile()`` call per problem (a few lines per schema, so the compile
costs well under a millisecond). Only ``repr()`` of plain strings from the PDDL input and
integer indices reach the source, so the text is always valid Python doing exactly this.
"""

from __future__ import annotations

from collections.abc import Callable

Template = tuple[str, tuple[tuple[bool, object], ...]]
"""A ground-fact template: predicate and, per argument, (is_var, var index | constant name)."""


def _operand(x: object, is_var: bool) -> str:
    return f"v{x}" if is_var else repr(x)


def _fact(t: Template) -> str:
    pred, args = t
    return "(" + ", ".join([repr(pred)] + [_operand(a, v) for v, a in args]) + ",)"


def instantiate_source(name: str, pos: list[Template], neg: list[Template],
                       static_neg: list[Template], add: list[Template],
                       delete: list[Template]) -> str:
    """Python source of ``name(b, static) -> (pos, neg, add, delete) | None``."""
    vars_used = sorted({a for t in pos + neg + static_neg + add + delete for v, a in t[1] if v})
    out = [f"def {name}(b, static):"]
    if vars_used:
        out.append("    " + ", ".join(f"v{v}" for v in vars_used) + ", = "
                   + ", ".join(f"b[{v}]" for v in vars_used) + ",")
    for t in static_neg:
        out.append(f"    if {_fact(t)} in static: return None")

    def tup(ts: list[Template]) -> str:
        return "(" + "".join(_fact(t) + ", " for t in ts) + ")"
    out.append(f"    return {tup(pos)}, {tup(neg)}, {tup(add)}, {tup(delete)}")
    return "\n".join(out) + "\n"


def compile_functions(sources: list[str], filename: str = "<afp-pddl grounding>"
                      ) -> dict[str, Callable]:
    """Compile the sources in one go; returns the functions by name."""
    namespace: dict[str, object] = {}
    exec(compile("\n".join(sources), filename, "exec"), namespace)  # noqa: S102 - see docstring
    return {k: v for k, v in namespace.items() if callable(v)}
