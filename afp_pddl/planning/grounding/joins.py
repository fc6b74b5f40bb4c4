"""Running join plans: the bindings of a schema's parameters that match its core atoms.

A join runs its plan's steps breadth-first over partial bindings, through the relations' hash
indexes on the bound argument positions (indexes that keep only tuples of the right types), so
no product over all objects is ever built; parameters in no core atom are enumerated over
their type last. A join with an atom whose relation is still empty is skipped before it is
planned.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from itertools import product, starmap
from operator import concat, itemgetter

from afp_pddl.planning.deadline import NO_DEADLINE, Deadline
from afp_pddl.planning.grounding.join_plans import JoinPlanner, Plan, Step
from afp_pddl.planning.grounding.relations import Relation
from afp_pddl.planning.grounding.schemas import Schema
from afp_pddl.planning.normalize import TypeTable

_CHUNK = 4096
"""The deadline is checked every `_CHUNK` partial or full bindings."""

DELTA, LOOKUP, FILTERED, SCAN = "delta", "lookup", "filtered", "scan"
"""How a join step finds its candidate tuples (see `ready_step`)."""


def _key_function(sources: tuple[tuple[bool, object], ...]) -> Callable:
    """partial binding -> index key (a value for one position, a tuple for several)."""
    if all(from_part for from_part, _ in sources):
        return itemgetter(*(i for _, i in sources))
    if len(sources) == 1:
        const = sources[0][1]
        return lambda part: const
    return lambda part: tuple(part[x] if from_part else x for from_part, x in sources)


def filters_ok(nb: tuple, filters) -> bool:
    """True if the partial binding ``nb`` passes the ready (in)equality ``filters``."""
    for left, right, equal, lv, rv in filters:
        a = nb[left] if lv else left
        b = nb[right] if rv else right
        if (a == b) != equal:
            return False
    return True


def _accept(nb: tuple, args: tuple, st: Step, checks: tuple) -> bool:
    for pos, i in st.repeats:
        if args[pos] != nb[i]:
            return False
    for i, allowed in checks:
        if nb[i] not in allowed:
            return False
    return not st.filters or filters_ok(nb, st.filters)


def ready_step(sch: Schema, st: Step, relations: dict[str, Relation]) -> tuple:
    """What running join step ``st`` needs in this problem, worked out once: (kind,
    number of extracted positions, the one extracted position, a getter for several,
    whether candidates need no per-tuple test, the type checks as (partial position,
    object set), and per kind: for `DELTA` the wanted constants (or None) and the type
    checks on argument positions; for `LOOKUP` the relation index and the partial ->
    key function; for `FILTERED` the type-filtered index whose lists are the
    candidates; for `SCAN` the relation's fact list)."""
    vt = sch.var_types
    ex = st.extract
    n_ex = len(ex)
    checks = tuple((i, vt[v]) for i, v in st.checks)
    ifilters = tuple((p, vt[v]) for p, v in st.index_filters)
    plain = not (st.repeats or st.checks or st.filters)
    rel = relations[st.predicate]
    if st.delta:
        # The delta step comes first: partial position i is argument ex[i], so its type
        # checks filter the delta tuples up front.
        want = tuple(src for _, src in st.key_sources) if st.key_positions else None
        kind, data = DELTA, (want, tuple((ex[i], allowed) for i, allowed in checks))
        checks = ()
        plain = not (st.repeats or st.filters)
    elif st.key_positions:
        kind, data = LOOKUP, (rel.index(st.key_positions, ifilters),
                              _key_function(st.key_sources))
    elif ifilters:
        kind, data = FILTERED, rel.index((0,), ifilters)
    else:
        kind, data = SCAN, rel.facts
    return (kind, n_ex, ex[0] if n_ex == 1 else None,
            itemgetter(*ex) if n_ex > 1 else None, plain, checks, data)


def join(sch: Schema, delta_atom: int | None, delta: dict[str, list], planner: JoinPlanner,
         types: TypeTable, deadline: Deadline = NO_DEADLINE) -> list[tuple[str, ...]]:
    """Run one join plan of ``sch`` (the full join for ``delta_atom`` None, else the one whose
    atom ``delta_atom`` matches the ``delta`` facts) and return the bindings not found before;
    raises `TimeLimitReached` once ``deadline`` has passed."""
    if sch.never:
        return []
    for rel in sch.join_relations:
        if not rel.facts:
            return []  # some atom matches nothing (yet): no need to plan or run the join
    entry = sch.joins.get(delta_atom)
    if entry is None:
        entry = sch.joins[delta_atom] = (planner.plan(sch, delta_atom), [])
    plan, ready = entry
    parts: list[tuple] = [()]
    for k, st in enumerate(plan.steps):
        if not parts:
            return []
        if k == len(ready):  # first run of this step in this problem
            ready.append(ready_step(sch, st, planner.facts.relations))
        parts = _extend(parts, st, ready[k], delta, deadline)
        if parts is None:
            return []
    return _complete(sch, plan, parts, delta_atom is None, types, deadline)


def _extend(parts: list[tuple], st: Step, prepared: tuple, delta: dict[str, list],
            deadline: Deadline) -> list[tuple] | None:
    """The partial bindings ``parts`` extended by the tuples matching step ``st`` (None when
    no tuple can match)."""
    kind, n_ex, p0, getter, plain, checks, data = prepared
    if kind is DELTA:
        cands = delta.get(st.predicate, ())
        want, delta_checks = data
        if want is not None:
            cands = [a for a in cands if tuple(a[q] for q in st.key_positions) == want]
        for q, allowed in delta_checks:
            cands = [a for a in cands if a[q] in allowed]
        lookup = None
    elif kind is LOOKUP:
        idx, lookup = data
    elif kind is FILTERED:
        cands = [a for lst in data.values() for a in lst]
        lookup = None
    else:
        cands = data
        lookup = None
    if lookup is None and not cands:
        return None  # nothing matches this atom (e.g. a nullary fact not reached yet)
    if plain and lookup is None:  # the same candidates for every partial: a product
        if n_ex == 0:
            return parts  # a ground atom that holds: every partial goes on
        ext = [(a[p0],) for a in cands] if n_ex == 1 else list(map(getter, cands))
        return ext if parts == [()] else list(starmap(concat, product(parts, ext)))
    nxt: list[tuple] = []
    app = nxt.append
    for i, part in enumerate(parts):
        if not i % _CHUNK:
            deadline.check()
        if lookup is not None:
            cands = idx.get(lookup(part))
            if not cands:
                continue
        if plain:
            if n_ex == 0:
                app(part)
            elif n_ex == 1:
                for a in cands:
                    app(part + (a[p0],))
            else:
                for a in cands:
                    app(part + getter(a))
            continue
        for a in cands:
            nb = part + ((a[p0],) if n_ex == 1 else getter(a) if n_ex else ())
            if _accept(nb, a, st, checks):
                app(nb)
    return nxt


def _complete(sch: Schema, plan: Plan, parts: list[tuple], first_round: bool,
              types: TypeTable, deadline: Deadline) -> list[tuple[str, ...]]:
    """Full bindings in parameter order from the partial bindings the steps left, without
    those found by earlier joins (`_CHUNK` bindings at a time, the deadline checked between
    chunks)."""
    combos = None
    if plan.unbound:
        objs = [_objects(types, sch.var_types[v]) for v in plan.unbound]
        combos = list(itertools.product(*objs))
    step = max(1, _CHUNK // max(len(combos), 1)) if combos is not None else _CHUNK
    found: list[tuple[str, ...]] = []
    for at in range(0, len(parts), step):
        deadline.check()
        found += _completed(sch, plan, parts[at:at + step], combos, first_round)
    return found


def _completed(sch: Schema, plan: Plan, parts: list[tuple], combos: list[tuple] | None,
               first_round: bool) -> list[tuple[str, ...]]:
    """`_complete` for one chunk of partial bindings (``combos``: the tuples of objects of
    the parameters in no core atom, None when there are none)."""
    if combos is not None:
        parts = [part + combo for part in parts for combo in combos]
    if plan.final_filters:
        parts = [p for p in parts if filters_ok(p, plan.final_filters)]
    perm = plan.permutation
    if perm != tuple(range(len(perm))):
        if len(perm) == 1:
            parts = [(part[perm[0]],) for part in parts]
        else:
            parts = list(map(itemgetter(*perm), parts))
    # One join yields no binding twice: each step extends distinct partials by distinct
    # tuples (two tuples that match the same partial differ at some extracted position,
    # since every other position is a key or a repeat of an extracted one), and every
    # variable ends up in the binding. Across joins a binding may be found again.
    if first_round:
        # The first round's full join (once per schema) matches initial facts only; every
        # later binding instantiates some atom to a fact new in its round, so it differs
        # from all of these: they need not be remembered.
        return parts
    seen = sch.seen
    found = [b for b in parts if b not in seen]
    seen.update(found)
    return found


def _objects(types: TypeTable, allowed: frozenset | None) -> list[str]:
    """The objects in ``allowed`` (all when None), in declaration order."""
    if allowed is None:
        return types.objects
    return [o for o in types.objects if o in allowed]
