"""Compiles the instantiation of STRIPS-like action schemas into small Python functions.

For a schema whose precondition is a conjunction of literals and whose effects are
unconditional literals, grounding one binding means building a handful of fact tuples. A generic
walk over the AST costs several calls per fact; instead we write, per schema, two functions that
each loop over a batch of bindings (tuples of object names, one per parameter):

    def emit_3(bindings, static, reached, new, out):   # during relaxed reachability
        app = out.append
        for b in bindings:
            v0, v1, = b[0], b[1],
            if ('road', v1, v0,) in static: continue   # (not (road ?y ?x)), static
            app(b)                                       # a ground action: keep its binding
            f = ('at', v1,)                              # its add effects become reached
            if f not in reached: new[f] = None

    def build_3(bindings, one, get, ops, Op, name, cost, cost_of):   # into the task
        app = ops.append
        for b in bindings:
            v0, v1, = b[0], b[1],
            c = cost if cost is not None else cost_of(b)
            pre = one[('at', v0,)]                       # bitmask of the fluent preconditions
            neg = 0
            add = one[('at', v1,)]
            delete = (get(('at', v0,), 0)) & ~add
            if not (add & ~pre) and not (delete & ~neg): continue   # no effect at all
            app(Op(len(ops), name, b, pre, neg, add, delete, (), c))

(``build`` has a second form for huge tasks that keeps sorted fact-index tuples instead of
masks, see `afp_pddl.task.Operator`.) All emit functions of a problem are compiled in one
``compile()`` call, the build functions in another. The compiled functions are memoised by their
source text (`functools.lru_cache`, a bounded cache of pure results): the source depends only
on the domain's schemas, so grounding another problem of the same domain, or the same one again,
reuses them. Only ``repr()`` of plain strings from the PDDL input and integer indices reach the
source, so the text is always valid Python doing exactly this.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

Template = tuple[str, tuple[tuple[bool, object], ...]]
"""A ground-fact template: predicate and, per argument, (is_var, var index | constant name)."""


def _operand(x: object, is_var: bool) -> str:
    return f"v{x}" if is_var else repr(x)


def _fact(t: Template) -> str:
    pred, args = t
    return "(" + ", ".join([repr(pred)] + [_operand(a, v) for v, a in args]) + ",)"


def _unpack(templates: tuple[Template, ...], arity: int | None) -> list[str]:
    used = sorted({a for t in templates for v, a in t[1] if v})
    if not used:
        return []
    if arity is not None and used == list(range(arity)):  # the whole binding: plain unpacking
        return ["        " + ", ".join(f"v{v}" for v in used) + ", = b"]
    return ["        " + ", ".join(f"v{v}" for v in used) + ", = "
            + ", ".join(f"b[{v}]" for v in used) + ","]


@lru_cache(maxsize=1024)
def emit_source(name: str, pos: tuple[Template, ...], neg: tuple[Template, ...],
                static_neg: tuple[Template, ...], add: tuple[Template, ...],
                arity: int | None = None) -> str:
    """Python source of ``name(bindings, static, reached, new, out)``: appends to ``out`` the
    bindings whose action can apply (no static negative precondition true, no fluent both
    required and forbidden) and marks their add effects not in ``reached`` as ``new``.
    ``arity``: the length of every binding, if known (it allows plain unpacking). Memoised
    (hence tuples, not lists)."""
    out = [f"def {name}(bindings, static, reached, new, out):", "    app = out.append",
           "    for b in bindings:"]
    out += _unpack(pos + neg + static_neg + add, arity)
    for t in static_neg:
        out.append(f"        if {_fact(t)} in static: continue")
    if pos and neg:
        out.append("        if not {" + "".join(_fact(t) + ", " for t in pos) + "}.isdisjoint(("
                   + "".join(_fact(t) + ", " for t in neg) + ")): continue")
    out.append("        app(b)")
    for t in add:
        out.append(f"        f = {_fact(t)}")
        out.append("        if f not in reached: new[f] = None")
    return "\n".join(out) + "\n"


@lru_cache(maxsize=1024)
def build_source(name: str, pos: tuple[Template, ...], neg: tuple[Template, ...],
                 add: tuple[Template, ...], delete: tuple[Template, ...], masks: bool,
                 arity: int | None = None) -> str:
    """Python source of ``name(bindings, one, get, ops, Op, name, cost, cost_of)``: appends to
    ``ops`` one operator ``Op`` per binding that has an effect, numbered by its position, with
    cost ``cost`` (``cost_of(binding)`` when None). With ``masks``, ``one`` maps every reached
    fact to its bit and ``get`` is ``one.get``; without, ``one`` maps facts to their indices, and
    the operator gets sorted index tuples instead of bitmasks (``get`` is ``one.get`` then too).
    Facts never reached (negative preconditions, deletes) are dropped. Each distinct reached
    fact is looked up once (a delete is usually also a precondition). Memoised."""
    out = [f"def {name}(bindings, one, get, ops, Op, name, cost, cost_of):",
           "    app = ops.append", "    for b in bindings:"]
    out += _unpack(pos + neg + add + delete, arity)
    out.append("        c = cost if cost is not None else cost_of(b)")
    known: dict[Template, str] = {}  # templates of reached facts -> local holding bit / index
    for t in pos + add:
        if t not in known:
            known[t] = f"r{len(known)}"
            out.append(f"        {known[t]} = one[{_fact(t)}]")

    def reached(ts: tuple[Template, ...]) -> list[str]:
        return list(dict.fromkeys(known[t] for t in ts))

    def maybe(ts: tuple[Template, ...]) -> tuple[list[str], list[str]]:
        """(locals of reached facts, lookups of facts that may not have been reached)"""
        sure = list(dict.fromkeys(known[t] for t in ts if t in known))
        unsure = list(dict.fromkeys(_fact(t) for t in ts if t not in known))
        return sure, unsure

    if masks:
        def ored(ts: tuple[Template, ...]) -> str:
            sure, unsure = maybe(ts)
            terms = sure + [f"get({f}, 0)" for f in unsure]
            return "(" + " | ".join(terms) + ")" if terms else "0"
        out.append(f"        pre = {' | '.join(reached(pos)) or '0'}")
        out.append(f"        neg = {ored(neg)}")
        out.append(f"        add = {' | '.join(reached(add)) or '0'}")
        out.append(f"        delete = {ored(delete)} & ~add")
        out.append("        if not (add & ~pre) and not (delete & ~neg): continue")
        out.append("        app(Op(len(ops), name, b, pre, neg, add, delete, (), c))")
    else:
        def index_set(ts: tuple[Template, ...]) -> str:
            sure, unsure = maybe(ts)
            parts = []
            if sure:
                parts.append("{" + "".join(x + ", " for x in sure) + "}")
            if unsure:
                parts.append("{i for i in (" + "".join(f"get({f}), " for f in unsure)
                             + ") if i is not None}")
            return " | ".join(parts) if parts else "set()"
        out.append(f"        pre = {index_set(pos)}")
        out.append(f"        neg = {index_set(neg)}")
        out.append(f"        add = {index_set(add)}")
        out.append(f"        delete = ({index_set(delete)}) - add")
        out.append("        if add <= pre and delete <= neg: continue")
        out.append("        app(Op(len(ops), name, b, None, None, None, None, (), c, "
                   "tuple(sorted(pre)), tuple(sorted(neg)), tuple(sorted(add)), "
                   "tuple(sorted(delete))))")
    return "\n".join(out) + "\n"


def compile_functions(sources: list[str], filename: str = "<afp-pddl grounding>"
                      ) -> dict[str, Callable]:
    """Compile the sources in one go; returns the functions by name (a fresh dict; the
    functions themselves are shared with earlier calls on the same sources)."""
    return dict(_compiled(tuple(sources), filename))


@lru_cache(maxsize=256)
def _compiled(sources: tuple[str, ...], filename: str) -> tuple[tuple[str, Callable], ...]:
    namespace: dict[str, object] = {}
    exec(compile("\n".join(sources), filename, "exec"), namespace)  # noqa: S102 - see docstring
    return tuple((k, v) for k, v in namespace.items() if callable(v))


def clear_caches() -> None:
    """Forget the memoised sources and compiled functions."""
    _compiled.cache_clear()
    emit_source.cache_clear()
    build_source.cache_clear()
