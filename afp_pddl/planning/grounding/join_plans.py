"""Join plans: in which order the core atoms of a schema are matched, and how each step binds.

A join binds one atom at a time, most selective first and connected to what is already bound,
breadth-first over partial bindings (see `joins`). `JoinPlanner.plan` orders the atoms from the
relation sizes at the start of reachability (the delta atom of a semi-naive round first), so a
plan does not depend on when it is made; `plan_steps` lays the order out as `Step`s. The steps
depend only on the schema's shape and the atom order, not on the problem, and are memoised
across problems (`clear_plan_cache` forgets them).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from afp_pddl.pddl.ast import Atom
from afp_pddl.planning.grounding.relations import FactBase
from afp_pddl.planning.grounding.schemas import Schema, template, term


@dataclass(slots=True)
class Step:
    """One atom of a join plan over a partial binding (a tuple that grows step by step)."""

    predicate: str
    delta: bool
    key_positions: tuple[int, ...]
    key_sources: tuple[tuple[bool, object], ...]  # (from_partial, partial position | constant)
    extract: tuple[int, ...]  # atom argument positions appended to the partial binding
    repeats: tuple[tuple[int, int], ...]  # (argument position, partial position) must agree
    checks: tuple[tuple[int, int], ...]  # (partial position, variable: its type's objects)
    filters: tuple[tuple[object, object, bool, bool, bool], ...]
    index_filters: tuple[tuple[int, int], ...] = ()
    """Type checks done by the relation index itself (non-delta steps) instead of ``checks``:
    (argument position, variable whose type's objects are allowed there)."""


@dataclass(slots=True)
class Plan:
    steps: list[Step]
    unbound: list[int]
    """Variables in no join atom, enumerated over their objects after the steps."""
    final_filters: tuple
    permutation: tuple[int, ...]
    """Variable v of the schema is at ``partial[permutation[v]]``."""


@lru_cache(maxsize=4096)
def plan_steps(shape: tuple, order: tuple[int, ...], delta_first: bool) -> Plan:
    """The steps joining the atoms of ``shape`` (see `JoinPlanner.shape`) in ``order`` (the
    first one matched against the delta facts if ``delta_first``) over a growing partial
    binding. Type checks name variables (resolved to object sets per problem by
    `joins.ready_step`), so the plan holds plain values only and is shared by every problem of
    a domain."""
    atoms, _fluent, typed, fits, eqs, n_vars = shape
    layout: list[int] = []  # partial-binding position -> variable
    where: dict[int, int] = {}  # variable -> partial-binding position
    steps = []
    pending = list(eqs)
    for k, ai in enumerate(order):
        is_delta = delta_first and k == 0
        pred, args = atoms[ai]
        key_pos, key_src, extract, repeats = [], [], [], []
        newly: list[int] = []
        for pos, (is_var, v) in enumerate(args):
            if not is_var:
                key_pos.append(pos)
                key_src.append((False, v))
            elif v in where:
                key_pos.append(pos)
                key_src.append((True, where[v]))
            elif v in newly:
                repeats.append((pos, len(layout) + newly.index(v)))
            else:
                newly.append(v)
                extract.append(pos)
        for v in newly:
            where[v] = len(layout)
            layout.append(v)
        checks = []
        index_filters = []
        for pos, v in zip(extract, newly, strict=False):
            if not typed[v] or (ai, pos) in fits:
                continue  # untyped, or every static tuple already fits the variable's type
            if is_delta:
                checks.append((where[v], v))
            else:
                index_filters.append((pos, v))
        filters, pending = ready_filters(pending, where) if pending else ((), pending)
        steps.append(Step(pred, is_delta, tuple(key_pos), tuple(key_src), tuple(extract),
                           tuple(repeats), tuple(checks), filters, tuple(index_filters)))
    unbound = [v for v in range(n_vars) if v not in where]
    for v in unbound:
        where[v] = len(layout)
        layout.append(v)
    final = ready_filters(pending, where)[0] if pending else ()
    return Plan(steps, unbound, final, tuple(where[v] for v in range(n_vars)))


def ready_filters(filters: list, where: dict[int, int]) -> tuple[tuple, list]:
    """Split (in)equalities (((is_var, var | constant), (is_var, ...), equal)) into those
    decidable with the variables in ``where`` (as (left, right, equal, left_is_var,
    right_is_var) over partial positions) and the rest."""
    ready, rest = [], []
    for (lv, li), (rv, ri), equal in filters:
        if (not lv or li in where) and (not rv or ri in where):
            ready.append((where[li] if lv else li, where[ri] if rv else ri, equal, lv, rv))
        else:
            rest.append(((lv, li), (rv, ri), equal))
    return tuple(ready), rest


class JoinPlanner:
    """Makes the join plans of one problem's schemas (``sizes``: each predicate's relation
    size when reachability starts)."""

    def __init__(self, facts: FactBase):
        self.facts = facts
        self.sizes = {p: len(rel.facts) for p, rel in facts.relations.items()}
        self.fits_memo: dict[tuple, tuple[bool, frozenset]] = {}

    def plan(self, sch: Schema, delta_atom: int | None) -> Plan:
        """Order the join atoms (the delta atom first, then greedily the most selective one
        connected to what is bound), then lay them out as steps (`plan_steps`, memoised:
        the steps depend only on the schema's shape and that order, not on the problem)."""
        shape = self.shape(sch)
        bound: set[int] = set()
        infos = list(sch.atom_info)
        order: list[int] = []
        if delta_atom is not None:
            first = infos.pop(delta_atom)
            order.append(first[0])
            bound.update(first[1])
        while len(infos) > 1:
            # The smallest score: connected to what is bound (unless nothing is), then the
            # relation size shrunk by 8 per argument already bound, then the atom's index.
            best = best_score = None
            for info in infos:
                ai, variables, arg_vars, size = info
                n_bound = 0
                for v in arg_vars:
                    if v is None or v in bound:
                        n_bound += 1
                score = (not variables <= bound, bool(bound) and n_bound == 0,
                         size / (8.0 ** n_bound), ai)
                if best_score is None or score < best_score:
                    best, best_score = info, score
            infos.remove(best)
            order.append(best[0])
            bound.update(best[1])
        if infos:
            order.append(infos[0][0])
        return plan_steps(shape, tuple(order), delta_atom is not None)

    def shape(self, sch: Schema) -> tuple:
        """What the steps of a join plan of ``sch`` depend on besides the atom order, as plain
        values: per join atom its predicate and arguments ((True, variable) | (False,
        constant)) and whether it is fluent; per variable whether its type restricts it; the
        (atom, argument position) pairs of static atoms whose tuples all have the type of the
        variable there (no check needed); the (in)equalities; the number of variables. Also
        fills ``sch.atom_info`` for ordering: (atom, its variables, per argument its variable
        or None, relation size weight)."""
        if sch.shape is not None:
            return sch.shape
        atoms = tuple([template(sch, a) for a in sch.join_atoms])
        fluents = self.facts.fluents
        fluent = tuple([a.predicate in fluents for a in sch.join_atoms])
        vt = sch.var_types
        fits = []
        info = []
        for ai, (a, (pred, args)) in enumerate(zip(sch.join_atoms, atoms, strict=False)):
            size = self.sizes[pred]
            arg_vars = tuple([x if v else None for v, x in args])
            if fluent[ai]:
                size = max(size, 1) * 4  # fluent relations grow; statics do not
            info.append((ai, frozenset(arg_vars) - {None}, arg_vars, size))
            if fluent[ai]:
                continue
            for pos, (is_var, v) in enumerate(args):
                if is_var and vt[v] is not None and self._fits(a, pos, vt[v]):
                    fits.append((ai, pos))
        eqs = tuple((term(sch, left), term(sch, right), equal)
                    for left, right, equal in sch.normal.equalities)
        sch.atom_info = tuple(info)
        sch.shape = (atoms, fluent, tuple(t is not None for t in vt), frozenset(fits), eqs,
                     len(vt))
        return sch.shape

    def _fits(self, atom: Atom, pos: int, allowed: frozenset) -> bool:
        """True if every object at argument ``pos`` of the static ``atom``'s tuples is in
        ``allowed`` (memoised per predicate, position and object set)."""
        key = (atom.predicate, pos, id(allowed))
        hit = self.fits_memo.get(key)
        if hit is None:
            values = {f[pos] for f in self.facts.rel(atom.predicate).facts if len(f) > pos}
            hit = self.fits_memo[key] = (values <= allowed, allowed)
        return hit[0]


def clear_plan_cache() -> None:
    """Forget the join plans' steps memoised across problems."""
    plan_steps.cache_clear()
