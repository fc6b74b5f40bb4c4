"""Instantiates STRIPS-like action schemas a whole batch of bindings at a time, column-wise.

For a schema whose precondition is a conjunction of literals and whose effects are
unconditional literals, grounding one binding means building a handful of fact tuples and, for
the task, OR-ing their bits. A walk over the AST per binding costs several Python calls per
fact; generating and ``compile()``-ing a Python function per schema avoids that but costs about
0.2 ms per schema on a cold start (more than grounding a small problem). Instead, a
`StripsSchema` holds the schema's fact templates and works on a batch of bindings (tuples of
object names, one per parameter) *column-wise*, with the loops inside C (``zip``, ``map`` over
`operator` functions, ``itertools.compress``)::

    cols = list(zip(*bindings))                     # one tuple of objects per parameter
    facts = list(zip(repeat('at', n), cols[1]))     # template ('at', ?1) for every binding
    bits = list(map(one.__getitem__, facts))        # their bitmasks
    pre = list(map(or_, bits_a, bits_b))            # OR-ed per binding

so nothing is compiled and the cost per binding is a few C-level steps per fact. A template
over one variable is looked up once per distinct object, then by the object's name (bindings
repeat each object many times, and a str caches its hash where a fact tuple does not). Both
methods give exactly what a per-binding loop would (same bindings kept, same facts marked new
in the same order, same operators in the same order; ``tests/test_grounding.py`` checks this
against such a loop on random schemas):

* `StripsSchema.emit` (during relaxed reachability) keeps the bindings whose action can apply
  (no static negative precondition true, no fact both required and forbidden) and marks their
  add effects not yet reached as new;
* `StripsSchema.build` (into the task) makes one `Operator` per binding that has an effect,
  with bitmasks (or, for huge tasks, sorted fact-index tuples, see
  `afp_pddl.planning.task.Operator`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from itertools import chain, compress, count, filterfalse, repeat
from operator import and_, eq, invert, not_, or_

Template = tuple[str, tuple[tuple[bool, object], ...]]
"""A ground-fact template: predicate and, per argument, (is_var, var index | constant name)."""

Binding = tuple[str, ...]


def _facts(t: Template, cols: Sequence[tuple], n: int) -> list[tuple[str, ...]]:
    """The facts of template ``t`` for every binding, given the bindings' columns."""
    pred, args = t
    if not args:
        return [(pred,)] * n
    return list(zip(repeat(pred, n), *[cols[a] if is_var else repeat(a, n)
                                       for is_var, a in args], strict=False))


def _fact(t: Template, b: Binding) -> tuple[str, ...]:
    """The fact of template ``t`` for binding ``b``."""
    return (t[0],) + tuple([b[a] if is_var else a for is_var, a in t[1]])


def _fact_iter(t: Template, cols: Sequence[tuple], n: int) -> Iterable[tuple[str, ...]]:
    """`_facts` as an iterator (when the facts are only looked up, not kept)."""
    pred, args = t
    if not args:
        return repeat((pred,), n)
    return zip(repeat(pred, n), *[cols[a] if is_var else repeat(a, n) for is_var, a in args],
               strict=False)


_SMALL = 4
"""Batches of at most this many bindings are emitted and built one binding at a time."""

_MUST = object()
"""`_looked_up`'s default for facts that must be in the table (a KeyError otherwise)."""

_Spec = tuple[str, tuple[tuple[bool, object], ...], int | None]
"""A template laid out for lookups: predicate, arguments, and its one variable (None when it
has none or several)."""


def _spec(t: Template) -> _Spec:
    var = {a for is_var, a in t[1] if is_var}
    return t[0], t[1], var.pop() if len(var) == 1 else None


def _looked_up(spec: _Spec, cols: Sequence[tuple], n: int, table: dict, default: object
               ) -> list:
    """Per binding, ``table``'s value for the fact of template ``spec`` (``default`` when it
    is missing, unless `_MUST`). A template over one variable whose values repeat (most do: a
    binding is a product of few objects per variable) is looked up once per object, then by
    the object's name, whose hash Python keeps (a fact tuple's hash is computed afresh at
    every lookup)."""
    pred, args, var = spec
    if var is not None and n > 8:
        col = cols[var]
        objs = dict.fromkeys(col)
        if 2 * len(objs) <= n:
            facts = zip(repeat(pred), *[objs if is_var else repeat(a) for is_var, a in args])
            if default is _MUST:
                values = map(table.__getitem__, facts)
            else:
                values = map(table.get, facts, repeat(default))
            return list(map(dict(zip(objs, values, strict=False)).__getitem__, col))
    if default is _MUST:
        return list(map(table.__getitem__, _fact_iter((pred, args), cols, n)))
    return list(map(table.get, _fact_iter((pred, args), cols, n), repeat(default)))


def _has_effect(pre: list | None, neg: list | None, add: list | None, delete: list | None,
                n: int) -> list:
    """Per binding, nonzero iff the operator adds a fact its precondition does not require
    or deletes one its precondition does not forbid (columns of masks; None: all 0)."""
    adds_new = add if add is None or pre is None else list(map(and_, add, map(invert, pre)))
    dels_new = (delete if delete is None or neg is None else
                list(map(and_, delete, map(invert, neg))))
    if adds_new is None or dels_new is None:
        keep = adds_new if dels_new is None else dels_new
        return keep if keep is not None else [0] * n
    return list(map(or_, adds_new, dels_new))


def _ored(columns: list[list[int]]) -> list[int] | None:
    """Per binding, the OR of the given columns (None: no column, i.e. 0 everywhere)."""
    if not columns:
        return None
    out = columns[0]
    for c in columns[1:]:
        out = list(map(or_, out, c))
    return out


def _can_coincide(a: Template, b: Template) -> bool:
    """Whether some binding may give templates ``a`` and ``b`` the same fact."""
    if a[0] != b[0] or len(a[1]) != len(b[1]):
        return False
    return all(va or vb or x == y for (va, x), (vb, y) in zip(a[1], b[1], strict=False))


class StripsSchema:
    """The fact templates of one STRIPS-like schema (fluent positive and negative
    preconditions, static negative preconditions, add and delete effects; ``arity``: the
    length of every binding), laid out once for `emit` and `build`."""

    __slots__ = ("_add_one", "_always_effect", "_conflicts", "_del_may_add", "_groups",
                 "_lookups", "_must", "add", "arity", "delete", "neg", "pos", "static_neg")

    def __init__(self, pos: tuple[Template, ...], neg: tuple[Template, ...],
                 static_neg: tuple[Template, ...], add: tuple[Template, ...],
                 delete: tuple[Template, ...], arity: int):
        self.pos, self.neg, self.static_neg = pos, neg, static_neg
        self.add, self.delete, self.arity = add, delete, arity
        # True if every binding's operator has an effect: some add template can never give a
        # fact that a positive precondition requires (a reached fact has its own bit).
        self._always_effect = False
        for a in add:
            for p in pos:
                if a[0] == p[0] and _can_coincide(a, p):
                    break
            else:
                self._always_effect = True
                break
        # Whether some binding may both delete and add a fact (add-after-delete applies).
        self._del_may_add = any(d[0] == a[0] and _can_coincide(d, a) for d in delete
                                for a in add)
        # (positive, negative) precondition pairs that may be the same fact.
        self._conflicts = tuple((p, q) for p in pos for q in neg
                                if p[0] == q[0] and _can_coincide(p, q))
        # Distinct templates in lookup order: the reached ones (preconditions, adds) first,
        # ``_must`` of them; each group (pre, neg, add, delete) as sorted indices into it.
        where: dict[Template, int] = {}
        for t in pos + add:
            where.setdefault(t, len(where))
        self._must = len(where)
        for t in neg + delete:
            where.setdefault(t, len(where))
        self._lookups = tuple(map(_spec, where))
        self._groups = tuple(tuple(sorted({where[t] for t in ts}))
                             for ts in (pos, neg, add, delete))
        # `emit`'s one add effect with one variable, for deduplication by that variable.
        one = self._lookups[where[add[0]]] if len(add) == 1 else None
        self._add_one = one if one is not None and one[2] is not None else None

    def __repr__(self) -> str:
        return (f"StripsSchema(pos={self.pos}, neg={self.neg}, static_neg={self.static_neg}, "
                f"add={self.add}, delete={self.delete}, arity={self.arity})")

    def emit(self, bindings: list[Binding], static: set, reached: set, new: dict
             ) -> tuple[list[Binding], list[tuple]]:
        """The bindings whose action can apply (no static negative precondition holds, no
        fluent both required and forbidden), with their columns (one tuple of objects per
        parameter, for `build`); their add effects not in ``reached`` become keys of ``new``
        (in binding order, then effect order)."""
        n = len(bindings)
        if not n:
            return bindings, []
        if n <= _SMALL:
            return self._emit_few(bindings, static, reached, new)
        cols = list(zip(*bindings, strict=False)) if self.arity else []
        if self.static_neg or self._conflicts:
            keep: list | None = None
            for t in self.static_neg:
                ok = map(not_, map(static.__contains__, _facts(t, cols, n)))
                keep = list(ok) if keep is None else list(map(and_, keep, ok))
            for p, q in self._conflicts:
                ok = map(not_, map(eq, _facts(p, cols, n), _facts(q, cols, n)))
                keep = list(ok) if keep is None else list(map(and_, keep, ok))
            if not all(keep):
                bindings = list(compress(bindings, keep))
                n = len(bindings)
                if not n:
                    return bindings, []
                cols = list(zip(*bindings, strict=False)) if self.arity else []
        if self.add:
            self._mark_new(cols, n, reached, new)
        return bindings, cols

    def _emit_few(self, bindings: list[Binding], static: set, reached: set, new: dict
                  ) -> tuple[list[Binding], list[tuple]]:
        """`emit` for a few bindings, one binding at a time."""
        kept = []
        static_neg, conflicts = self.static_neg, self._conflicts
        for b in bindings:
            if static_neg and any(_fact(t, b) in static for t in static_neg):
                continue
            if conflicts and any(_fact(p, b) == _fact(q, b) for p, q in conflicts):
                continue
            kept.append(b)
            for pred, args in self.add:
                f = (pred,) + tuple([b[a] if is_var else a for is_var, a in args])
                if f not in reached:
                    new[f] = None
        return kept, (list(zip(*kept, strict=False)) if self.arity else [])

    def _mark_new(self, cols: list[tuple], n: int, reached: set, new: dict) -> None:
        """`emit`'s marking of the add effects not yet reached."""
        if self._add_one is not None:
            # One add effect over one variable: its distinct facts in order of first
            # appearance are those of the variable's distinct values (fewer tuples to build).
            pred, args, var = self._add_one
            objs = dict.fromkeys(cols[var])
            facts: Iterable = zip(repeat(pred), *[objs if is_var else repeat(a)
                                                  for is_var, a in args])
        elif len(self.add) == 1:
            facts = _fact_iter(self.add[0], cols, n)
        else:
            facts = chain.from_iterable(zip(*[_facts(t, cols, n) for t in self.add], strict=False))
        new.update(dict.fromkeys(filterfalse(reached.__contains__, facts)))

    def build(self, bindings: list[Binding], cols: list[tuple], one: dict, ops: list,
              op_type: Callable, name: str, cost: float | None,
              cost_of: Callable[[Binding], float], masks: bool) -> None:
        """Append to ``ops`` one ``op_type`` (`afp_pddl.planning.task.Operator`) per binding that
        has an effect, numbered by its position in ``ops``, with cost ``cost`` (``cost_of(binding)``
        when None); ``cols`` are the bindings' columns as `emit` gave them. With ``masks``, ``one``
        maps every reached fact to its bit; without, to its index, and the operators get sorted
        index tuples instead of bitmasks. Facts never reached (negative preconditions, deletes) are
        dropped."""
        n = len(bindings)
        if not n:
            return
        costs: Iterable = repeat(cost) if cost is not None else list(map(cost_of, bindings))
        # Each distinct template is looked up once; reached facts (preconditions, adds) must
        # be there, the others (negative preconditions, deletes) may be missing (0 bits, or
        # no index: None).
        missing = 0 if masks else None
        must = self._must
        if masks and n <= _SMALL:
            self._build_few(bindings, one, ops, op_type, name, costs)
            return
        values = [_looked_up(spec, cols, n, one, _MUST if k < must else missing)
                  for k, spec in enumerate(self._lookups)]
        if not masks:
            self._build_sets(bindings, *[[values[k] for k in g] for g in self._groups], ops,
                             op_type, name, costs)
            return
        ored: dict[tuple[int, ...], list | None] = {}  # preconditions and deletes often agree
        for g in self._groups:
            if g not in ored:
                ored[g] = _ored([values[k] for k in g])
        pre_m, neg_m, add_m, del_m = [ored[g] for g in self._groups]
        if del_m is not None and add_m is not None and self._del_may_add:
            del_m = list(map(and_, del_m, map(invert, add_m)))
        pre_c = pre_m if pre_m is not None else repeat(0)
        neg_c = neg_m if neg_m is not None else repeat(0)
        add_c = add_m if add_m is not None else repeat(0)
        del_c = del_m if del_m is not None else repeat(0)
        keep = None if self._always_effect else _has_effect(pre_m, neg_m, add_m, del_m, n)
        if keep is None or all(keep):
            ops.extend(map(op_type, count(len(ops)), repeat(name, n), bindings, pre_c, neg_c,
                           add_c, del_c, repeat(()), costs))
            return
        ops.extend(map(op_type, count(len(ops)), repeat(name), compress(bindings, keep),
                       compress(pre_c, keep), compress(neg_c, keep), compress(add_c, keep),
                       compress(del_c, keep), repeat(()), compress(costs, keep)))

    def _build_few(self, bindings: list[Binding], one: dict, ops: list, op_type: Callable,
                   name: str, costs: Iterable) -> None:
        """`build` with masks for a batch of a few bindings, one binding at a time (the
        column set-up costs more than it saves there; many delta joins find one or two)."""
        must = self._must
        pre_g, neg_g, add_g, del_g = self._groups
        may_add, always = self._del_may_add, self._always_effect
        for b, c in zip(bindings, costs, strict=False):
            bits = [one[(pred,) + tuple([b[a] if is_var else a for is_var, a in args])]
                    if k < must else
                    one.get((pred,) + tuple([b[a] if is_var else a for is_var, a in args]), 0)
                    for k, (pred, args, _) in enumerate(self._lookups)]
            pre = neg = add = delete = 0
            for k in pre_g:
                pre |= bits[k]
            for k in neg_g:
                neg |= bits[k]
            for k in add_g:
                add |= bits[k]
            for k in del_g:
                delete |= bits[k]
            if may_add:
                delete &= ~add
            if always or add & ~pre or delete & ~neg:
                ops.append(op_type(len(ops), name, b, pre, neg, add, delete, (), c))

    @staticmethod
    def _build_sets(bindings: list[Binding], pos: list, neg: list, add: list, delete: list,
                    ops: list, op_type: Callable, name: str, costs: Iterable) -> None:
        """`build` for huge tasks: sorted fact-index tuples instead of bitmasks (``neg`` and
        ``delete`` columns may hold None for facts never reached)."""
        app = ops.append
        empty = repeat(())
        rows = zip(bindings, costs,
                   zip(*pos, strict=False) if pos else empty,
                   zip(*neg, strict=False) if neg else empty,
                   zip(*add, strict=False) if add else empty,
                   zip(*delete, strict=False) if delete else empty, strict=False)
        for b, c, p, ng, a, d in rows:
            pre = set(p)
            negs = set(ng)
            negs.discard(None)
            adds = set(a)
            dels = set(d)
            dels.discard(None)
            dels -= adds
            if adds <= pre and dels <= negs:
                continue  # no effect at all
            app(op_type(len(ops), name, b, None, None, None, None, (), c, tuple(sorted(pre)),
                        tuple(sorted(negs)), tuple(sorted(adds)), tuple(sorted(dels))))


__all__ = ["StripsSchema", "Template"]
