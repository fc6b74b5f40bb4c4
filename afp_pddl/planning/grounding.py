"""Grounding by relaxed reachability: lifted domain + problem -> compact `Task`.

Pipeline (each step in its own function):

1. `normalize` prepares each action schema (core atoms of the precondition, effect literals,
   cost terms) and the objects per type.
2. Relaxed reachability, semi-naive: the first round joins every schema's core atoms over the
   initial facts (static facts included); later rounds join only with at least one atom matched
   against the facts new in the last round. Static unary atoms (the type predicates of untyped
   domains) and ground static atoms are decided before any join. A join binds one atom at a
   time, most selective first and connected to what is already bound, breadth-first over
   partial bindings, through hash indexes on the bound argument positions that keep only tuples
   of the right types; so no product over all objects is ever built (parameters that occur in
   no core atom are enumerated over their type last). A join with an atom whose relation is
   still empty is skipped before it is planned. Join plans are made when first needed, from
   the relation sizes at the start; their steps depend only on the schema's shape and the
   atom order, and are memoised across problems (`clear_caches` forgets them). STRIPS-like
   schemas are instantiated a batch of bindings at a time, column-wise with the loops in C
   (`afp_pddl.planning.strips_compiler`; no code is generated or compiled): during the fixpoint only
   their add effects are marked reached, and `_build_task` builds the operators' masks
   straight from the fact tuples. For the other schemas each ground
   candidate's full precondition (negations, `or`, `imply`, quantifiers expanded over typed
   objects, static atoms and equalities evaluated) becomes a DNF over fluent literals. A
   candidate is *enabled* once one disjunct's positive atoms are reached (negative literals
   are relaxed away); then its add effects (conditional ones once their condition is
   reachable) become reached facts. Repeat until no new fact appears.
3. `_build_task`: fluent facts reached become integers 0..n-1 (sorted; every container whose
   order matters is a list or dict, so the task does not depend on string hashing), each
   enabled candidate becomes one `Operator` per DNF disjunct whose atoms are all reachable,
   with static facts gone, deletes of unreachable facts dropped, add-after-delete semantics
   applied, and operators without any effect dropped (as Fast Downward's translator does, e.g.
   gripper's ``(move rooma rooma)``). Tasks over more than `EAGER_MASKS` facts keep sorted fact
   tuples and build the bitmasks when first searched.

Not done (Fast Downward does both, hence its smaller counts on blocks, depot, logistics,
rovers): removing operators whose preconditions are mutex by invariant synthesis, and removing
operators irrelevant to the goal (`prune_irrelevant` does that, on request).

Disjunctions are handled by splitting into several operators (DNF; an error past `MAX_DNF`
disjuncts), conditional effects are kept as `CondEffect`s (a disjunctive effect condition gives
one `CondEffect` per disjunct).
"""

from __future__ import annotations

import gc
import itertools
import logging
import time
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import compress, product, starmap
from operator import attrgetter, concat, itemgetter

from afp_pddl.errors import Location, PDDLError, PDDLUnsupportedError
from afp_pddl.pddl.ast import (
    And,
    Atom,
    Condition,
    Constant,
    Domain,
    Equals,
    Exists,
    ForAll,
    FunctionTerm,
    Imply,
    Not,
    Or,
    Problem,
    Truth,
    Variable,
)
from afp_pddl.planning.normalize import (
    NormalAction,
    TypeTable,
    cost_value,
    function_values,
    normalize_action,
    term_value,
    uses_action_costs,
)
from afp_pddl.planning.strips_compiler import StripsSchema
from afp_pddl.planning.task import CondEffect, Operator, Task, bits

log = logging.getLogger(__name__)

MAX_DNF = 4096
"""Most disjuncts one ground precondition may expand to before grounding gives up."""

Fact = tuple[str, ...]
Conj = tuple[frozenset, frozenset]
_EMPTY: frozenset = frozenset()
_TRUE: list[Conj] = [(_EMPTY, _EMPTY)]


@dataclass
class GroundingStats:
    """What grounding did (for the benchmark and ``--verbose``)."""

    schemas: int = 0
    candidates: int = 0
    operators: int = 0
    facts: int = 0
    rounds: int = 0
    time: float = 0.0


# ----------------------------------------------------------------------------- relations


class _Relation:
    """The known tuples of one predicate with lazily built hash indexes on argument positions
    (keyed by the value itself for one position, by a tuple of values for several). An index may
    also keep only the tuples whose objects at some positions lie in given sets (the types of
    the variables bound there), so that a join never walks past tuples of the wrong type."""

    __slots__ = ("facts", "indexes", "members")

    def __init__(self) -> None:
        self.facts: list[tuple[str, ...]] = []
        self.members: set[tuple[str, ...]] = set()
        self.indexes: dict[tuple, tuple[dict, tuple[int, ...], tuple]] = {}

    def add(self, args: tuple[str, ...]) -> bool:
        if args in self.members:
            return False
        self.members.add(args)
        self.facts.append(args)
        for index, key, filters in self.indexes.values():
            for p, allowed in filters:
                if args[p] not in allowed:
                    break
            else:
                k = key(args)
                lst = index.get(k)
                if lst is None:
                    index[k] = [args]
                else:
                    lst.append(args)
        return True

    def index(self, positions: tuple[int, ...], filters: tuple = ()) -> dict:
        """The index on ``positions`` of the tuples passing ``filters`` ((position, allowed
        object set) pairs); built on first use, then kept up to date by `add`."""
        ikey = (positions, tuple([(p, id(allowed)) for p, allowed in filters]))
        entry = self.indexes.get(ikey)
        if entry is None:
            facts = self.facts
            if len(filters) == 1:
                p, allowed = filters[0]
                facts = [a for a in facts if a[p] in allowed]
            elif filters:
                facts = [a for a in facts if all(a[p] in s for p, s in filters)]
            key = itemgetter(*positions)  # the value at one position, a tuple for several
            idx: dict = {}
            for a, k in zip(facts, map(key, facts)):
                lst = idx.get(k)
                if lst is None:
                    idx[k] = [a]
                else:
                    lst.append(a)
            entry = self.indexes[ikey] = (idx, key, filters)
        return entry[0]


# ----------------------------------------------------------------------------- join plans


@dataclass(slots=True)
class _Step:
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
class _Plan:
    steps: list[_Step]
    unbound: list[int]
    """Variables in no join atom, enumerated over their objects after the steps."""
    final_filters: tuple
    permutation: tuple[int, ...]
    """Variable v of the schema is at ``partial[permutation[v]]``."""


_DELTA, _LOOKUP, _FILTERED, _SCAN = "delta", "lookup", "filtered", "scan"
"""How a join step finds its candidate tuples (see `_Grounder._ready_step`)."""


def _key_function(sources: tuple[tuple[bool, object], ...]) -> Callable:
    """partial binding -> index key (a value for one position, a tuple for several)."""
    if all(from_part for from_part, _ in sources):
        return itemgetter(*(i for _, i in sources))
    if len(sources) == 1:
        const = sources[0][1]
        return lambda part: const
    return lambda part: tuple(part[x] if from_part else x for from_part, x in sources)


def _filters_ok(nb: tuple, filters) -> bool:
    for left, right, equal, lv, rv in filters:
        a = nb[left] if lv else left
        b = nb[right] if rv else right
        if (a == b) != equal:
            return False
    return True


def _accept(nb: tuple, args: tuple, st: _Step, checks: tuple) -> bool:
    for pos, i in st.repeats:
        if args[pos] != nb[i]:
            return False
    for i, allowed in checks:
        if nb[i] not in allowed:
            return False
    return not st.filters or _filters_ok(nb, st.filters)


@lru_cache(maxsize=4096)
def _plan_steps(shape: tuple, order: tuple[int, ...], delta_first: bool) -> _Plan:
    """The steps joining the atoms of ``shape`` (see `_Grounder._shape`) in ``order`` (the
    first one matched against the delta facts if ``delta_first``) over a growing partial
    binding. Type checks name variables (resolved to object sets per problem by `_join`), so
    the plan holds plain values only and is shared by every problem of a domain."""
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
        for pos, v in zip(extract, newly):
            if not typed[v] or (ai, pos) in fits:
                continue  # untyped, or every static tuple already fits the variable's type
            if is_delta:
                checks.append((where[v], v))
            else:
                index_filters.append((pos, v))
        filters, pending = _ready_filters(pending, where) if pending else ((), pending)
        steps.append(_Step(pred, is_delta, tuple(key_pos), tuple(key_src), tuple(extract),
                           tuple(repeats), tuple(checks), filters, tuple(index_filters)))
    unbound = [v for v in range(n_vars) if v not in where]
    for v in unbound:
        where[v] = len(layout)
        layout.append(v)
    final = _ready_filters(pending, where)[0] if pending else ()
    return _Plan(steps, unbound, final, tuple(where[v] for v in range(n_vars)))


def _ready_filters(filters: list, where: dict[int, int]) -> tuple[tuple, list]:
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


# ----------------------------------------------------------------------------- schemas


@dataclass
class _Schema:
    """A normalised action schema with its join plans and instantiation."""

    index: int
    normal: NormalAction
    var_index: dict[str, int]
    var_types: list[frozenset | None]
    seen: set[tuple[str, ...]] = field(default_factory=set)
    joins: dict[int | None, tuple[_Plan, list[tuple]]] = field(default_factory=dict)
    """Join plan per delta atom index (None: the full join of the first round), made when
    first needed, with its steps made ready for this problem as they are first run."""
    strips: StripsSchema | None = None
    """Batch instantiation when the schema is STRIPS-like (see `strips_compiler`)."""
    fixed_cost: float | None = None
    join_atoms: list[Atom] = field(default_factory=list)
    """Core atoms left for the join (static unary and ground ones are decided up front)."""
    join_relations: tuple = ()
    """The relations of the join atoms (a join with one of them empty finds nothing)."""
    never: bool = False
    """True when a static ground precondition atom is false: no ground action at all."""
    templates: dict[int, tuple[Atom, tuple]] = field(default_factory=dict)
    """`_Grounder._template` by ``id(atom)`` (with the atom, which keeps the id valid)."""
    shape: tuple | None = None
    """What its join plans depend on besides the atom order (see `_Grounder._shape`)."""
    atom_info: tuple = ()


@dataclass(eq=False, slots=True)
class _Candidate:
    """A ground action found reachable (or waiting to be)."""

    schema: _Schema
    args: tuple[str, ...]
    pre: list
    add: Collection
    delete: Collection
    cond: list[tuple[list[Conj], set, set]]
    cost: float
    enabled: bool = False
    fired: list[bool] = field(default_factory=list)


class _Grounder:
    def __init__(self, domain: Domain, problem: Problem):
        self.domain = domain
        self.problem = problem
        self.types = TypeTable(domain, problem)
        normals = [normalize_action(a) for a in domain.actions]
        # the predicates some effect changes (as `fluent_predicates`, from the normal forms)
        self.fluents = {e.atom.predicate for na in normals for e in na.effects}
        self.use_costs = uses_action_costs(problem)
        self.values = function_values(problem)
        self.relations: dict[str, _Relation] = {}
        self.static: set[Fact] = set()
        self.reached: set[Fact] = set()
        self.new: dict[Fact, None] = {}
        self.candidates: list[_Candidate] = []
        self.strips: list[tuple[_Schema, list[tuple[str, ...]], list[tuple]]] = []
        """STRIPS-like ground actions, enabled: batches (schema, bindings, their columns) in
        emission order."""
        self.pending: list[_Candidate] = []
        self.stats = GroundingStats()
        self._fits_memo: dict[tuple, tuple[bool, frozenset]] = {}
        self._sizes: dict[str, int] = {}
        """Relation sizes when the joins are first planned (see `_prepare`)."""
        fluents, relations = self.fluents, self.relations
        for item in problem.init:
            if isinstance(item, Atom):
                pred = item.predicate
                args = tuple([t.name for t in item.args])
                rel = relations.get(pred) or self._rel(pred)
                if args in rel.members:
                    continue  # a repeated init atom
                rel.members.add(args)  # `rel.add` without index upkeep: none is built yet
                rel.facts.append(args)
                (self.reached if pred in fluents else self.static).add((pred,) + args)
        self.init_fluents = frozenset(self.reached)
        """The fluent facts of the initial state."""
        self.schemas = [self._schema(i, na) for i, na in enumerate(normals)]
        self.stats.schemas = len(self.schemas)
        self._prepare()

    def _rel(self, predicate: str) -> _Relation:
        rel = self.relations.get(predicate)
        if rel is None:
            rel = self.relations[predicate] = _Relation()
        return rel

    def _schema(self, i: int, na: NormalAction) -> _Schema:
        var_index = {}
        var_types: list[frozenset | None] = []
        for p in na.params:
            var_index[p.name] = len(var_types)
            objs = self.types.objects_of(p.types, p.type_loc or p.loc)
            var_types.append(None if len(objs) == len(self.types.objects)
                             else self.types.members(p.types))
        sch = _Schema(i, na, var_index, var_types)
        # Static atoms without variables are decided now; static unary atoms on a variable
        # (untyped domains' type predicates such as (truck ?t)) become object sets.
        join_atoms = []
        for a in na.core_atoms:
            if a.predicate in self.fluents:
                join_atoms.append(a)
                continue
            rel = self._rel(a.predicate)
            if all(isinstance(t, Constant) for t in a.args):
                if tuple(t.name for t in a.args) not in rel.members:
                    sch.never = True
                continue
            if len(a.args) == 1:
                v = self._var(sch, a.args[0])
                allowed = frozenset(x[0] for x in rel.facts)
                var_types[v] = allowed if var_types[v] is None else var_types[v] & allowed
                continue
            join_atoms.append(a)
        sch.join_atoms = join_atoms
        if self.use_costs:
            if all(not isinstance(c.amount, FunctionTerm) for c in na.costs):
                sch.fixed_cost = sum(cost_value(c, {}, self.values) for c in na.costs)
        else:
            sch.fixed_cost = 1
        return sch

    def _prepare(self) -> None:
        """Take the relation sizes that order the joins, and lay out the STRIPS
        instantiations. The join plans (full, and one per fluent atom for the delta rounds)
        are made when first needed (many delta plans never are), from these sizes: so a plan
        does not depend on when it is made."""
        for sch in self.schemas:
            sch.join_relations = tuple(dict.fromkeys(self._rel(a.predicate)
                                                     for a in sch.join_atoms))
        self._sizes = {p: len(rel.facts) for p, rel in self.relations.items()}
        for sch in self.schemas:
            if sch.normal.is_simple and all(not e.params and e.condition is None
                                            for e in sch.normal.effects):
                sch.strips = self._strips_schema(sch)

    def _objects(self, allowed: frozenset | None) -> list[str]:
        """The objects in ``allowed`` (all when None), in declaration order."""
        if allowed is None:
            return self.types.objects
        return [o for o in self.types.objects if o in allowed]

    def _template(self, sch: _Schema, atom: Atom):
        """``atom`` as (predicate, per argument (True, variable) or (False, constant)),
        memoised per atom (the join and the STRIPS layout both need it)."""
        key = id(atom)
        hit = sch.templates.get(key)
        if hit is not None and hit[0] is atom:
            return hit[1]
        args = []
        for t in atom.args:
            if isinstance(t, Variable):
                args.append((True, self._var(sch, t)))
            else:
                args.append((False, t.name))
        template = (atom.predicate, tuple(args))
        sch.templates[key] = (atom, template)
        return template

    def _strips_schema(self, sch: _Schema) -> StripsSchema:
        na = sch.normal
        fl = self.fluents
        pos = tuple(self._template(sch, a) for a in na.core_atoms if a.predicate in fl)
        neg = tuple(self._template(sch, a) for a in na.simple_negatives if a.predicate in fl)
        sneg = tuple(self._template(sch, a) for a in na.simple_negatives if a.predicate not in fl)
        add = tuple(self._template(sch, e.atom) for e in na.effects if e.add)
        dele = tuple(self._template(sch, e.atom) for e in na.effects if not e.add)
        return StripsSchema(pos, neg, sneg, add, dele, len(sch.var_types))

    # -- join plans ---------------------------------------------------------------------------
    def _plan(self, sch: _Schema, delta_atom: int | None) -> _Plan:
        """Order the join atoms (the delta atom first, then greedily the most selective one
        connected to what is bound), then lay them out as steps (`_plan_steps`, memoised:
        the steps depend only on the schema's shape and that order, not on the problem)."""
        shape = self._shape(sch)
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
        return _plan_steps(shape, tuple(order), delta_atom is not None)

    def _shape(self, sch: _Schema) -> tuple:
        """What the steps of a join plan of ``sch`` depend on besides the atom order, as plain
        values: per join atom its predicate and arguments ((True, variable) | (False,
        constant)) and whether it is fluent; per variable whether its type restricts it; the
        (atom, argument position) pairs of static atoms whose tuples all have the type of the
        variable there (no check needed); the (in)equalities; the number of variables. Also
        fills ``sch.atom_info`` for ordering: (atom, its variables, per argument its variable
        or None, relation size weight)."""
        if sch.shape is not None:
            return sch.shape
        atoms = tuple([self._template(sch, a) for a in sch.join_atoms])
        fluents = self.fluents
        fluent = tuple([a.predicate in fluents for a in sch.join_atoms])
        vt = sch.var_types
        fits = []
        info = []
        for ai, (a, (pred, args)) in enumerate(zip(sch.join_atoms, atoms)):
            size = self._sizes[pred]
            arg_vars = tuple([x if v else None for v, x in args])
            if fluent[ai]:
                size = max(size, 1) * 4  # fluent relations grow; statics do not
            info.append((ai, frozenset(arg_vars) - {None}, arg_vars, size))
            if fluent[ai]:
                continue
            for pos, (is_var, v) in enumerate(args):
                if is_var and vt[v] is not None and self._fits(a, pos, vt[v]):
                    fits.append((ai, pos))
        eqs = tuple((self._term(sch, left), self._term(sch, right), equal)
                    for left, right, equal in sch.normal.equalities)
        sch.atom_info = tuple(info)
        sch.shape = (atoms, fluent, tuple(t is not None for t in vt), frozenset(fits), eqs,
                     len(vt))
        return sch.shape

    def _term(self, sch: _Schema, t) -> tuple[bool, object]:
        return (True, self._var(sch, t)) if isinstance(t, Variable) else (False, t.name)

    def _fits(self, atom: Atom, pos: int, allowed: frozenset) -> bool:
        """True if every object at argument ``pos`` of the static ``atom``'s tuples is in
        ``allowed`` (memoised per predicate, position and object set)."""
        key = (atom.predicate, pos, id(allowed))
        hit = self._fits_memo.get(key)
        if hit is None:
            values = {f[pos] for f in self._rel(atom.predicate).facts if len(f) > pos}
            hit = self._fits_memo[key] = (values <= allowed, allowed)
        return hit[0]

    def _var(self, sch: _Schema, t: Variable) -> int:
        try:
            return sch.var_index[t.name]
        except KeyError:
            raise PDDLError(f"free variable '{t.name}' in the precondition of action "
                            f"'{sch.normal.name}'", t.loc) from None

    def _ready_step(self, sch: _Schema, st: _Step) -> tuple:
        """What running join step ``st`` needs in this problem, worked out once: (kind,
        number of extracted positions, the one extracted position, a getter for several,
        whether candidates need no per-tuple test, the type checks as (partial position,
        object set), and per kind: for `_DELTA` the wanted constants (or None) and the type
        checks on argument positions; for `_LOOKUP` the relation index and the partial ->
        key function; for `_FILTERED` the type-filtered index whose lists are the
        candidates; for `_SCAN` the relation's fact list)."""
        vt = sch.var_types
        ex = st.extract
        n_ex = len(ex)
        checks = tuple((i, vt[v]) for i, v in st.checks)
        ifilters = tuple((p, vt[v]) for p, v in st.index_filters)
        plain = not (st.repeats or st.checks or st.filters)
        rel = self.relations[st.predicate]
        if st.delta:
            # The delta step comes first: partial position i is argument ex[i], so its type
            # checks filter the delta tuples up front.
            want = tuple(src for _, src in st.key_sources) if st.key_positions else None
            kind, data = _DELTA, (want, tuple((ex[i], allowed) for i, allowed in checks))
            checks = ()
            plain = not (st.repeats or st.filters)
        elif st.key_positions:
            kind, data = _LOOKUP, (rel.index(st.key_positions, ifilters),
                                   _key_function(st.key_sources))
        elif ifilters:
            kind, data = _FILTERED, rel.index((0,), ifilters)
        else:
            kind, data = _SCAN, rel.facts
        return (kind, n_ex, ex[0] if n_ex == 1 else None,
                itemgetter(*ex) if n_ex > 1 else None, plain, checks, data)

    def _join(self, sch: _Schema, delta_atom: int | None, delta: dict[str, list]) -> None:
        """Run one join plan breadth-first over partial bindings; emit the new bindings."""
        if sch.never:
            return
        for rel in sch.join_relations:
            if not rel.facts:
                return  # some atom matches nothing (yet): no need to plan or run the join
        entry = sch.joins.get(delta_atom)
        if entry is None:
            entry = sch.joins[delta_atom] = (self._plan(sch, delta_atom), [])
        plan, ready = entry
        parts: list[tuple] = [()]
        for k, st in enumerate(plan.steps):
            if not parts:
                return
            if k == len(ready):  # first run of this step in this problem
                ready.append(self._ready_step(sch, st))
            kind, n_ex, p0, getter, plain, checks, data = ready[k]
            if kind is _DELTA:
                cands = delta.get(st.predicate, ())
                want, delta_checks = data
                if want is not None:
                    cands = [a for a in cands if tuple(a[q] for q in st.key_positions) == want]
                for q, allowed in delta_checks:
                    cands = [a for a in cands if a[q] in allowed]
                lookup = None
            elif kind is _LOOKUP:
                idx, lookup = data
            elif kind is _FILTERED:
                cands = [a for lst in data.values() for a in lst]
                lookup = None
            else:
                cands = data
                lookup = None
            if lookup is None and not cands:
                return  # nothing matches this atom (e.g. a nullary fact not reached yet)
            if plain and lookup is None:  # the same candidates for every partial: a product
                if n_ex == 0:
                    continue  # a ground atom that holds: every partial goes on
                ext = [(a[p0],) for a in cands] if n_ex == 1 else list(map(getter, cands))
                parts = ext if parts == [()] else list(starmap(concat, product(parts, ext)))
                continue
            nxt: list[tuple] = []
            app = nxt.append
            for part in parts:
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
            parts = nxt
        if plan.unbound:
            objs = [self._objects(sch.var_types[v]) for v in plan.unbound]
            parts = [part + combo for part in parts for combo in itertools.product(*objs)]
        if plan.final_filters:
            parts = [p for p in parts if _filters_ok(p, plan.final_filters)]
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
        if delta_atom is None:
            # The first round's full join (once per schema) matches initial facts only; every
            # later binding instantiates some atom to a fact new in its round, so it differs
            # from all of these: they need not be remembered.
            found = parts
        else:
            seen = sch.seen
            found = [b for b in parts if b not in seen]
            seen.update(found)
        if found:
            self._emit(sch, found)

    # -- ground candidates ------------------------------------------------------------------
    def _emit(self, sch: _Schema, bindings: list[tuple[str, ...]]) -> None:
        self.stats.candidates += len(bindings)
        if sch.strips is not None:
            kept, cols = sch.strips.emit(bindings, self.static, self.reached, self.new)
            if kept:
                self.strips.append((sch, kept, cols))
            return
        for b in bindings:
            cand = self._instantiate(sch, b)
            if cand is None:
                continue
            self.candidates.append(cand)
            self._try_fire(cand)
            if not cand.enabled or not all(cand.fired):
                self.pending.append(cand)

    def _cost(self, sch: _Schema, binding: tuple[str, ...]) -> float:
        env = {p.name: o for p, o in zip(sch.normal.params, binding)}
        return sum(cost_value(c, env, self.values) for c in sch.normal.costs)

    def _instantiate(self, sch: _Schema, binding: tuple[str, ...]) -> _Candidate | None:
        na = sch.normal
        env = {p.name: o for p, o in zip(na.params, binding)}
        fluents, static = self.fluents, self.static
        pos = set()
        for a in na.core_atoms:
            if a.predicate in fluents:
                pos.add((a.predicate,) + tuple(term_value(t, env) for t in a.args))
        neg = set()
        for a in na.simple_negatives:
            fact = (a.predicate,) + tuple(term_value(t, env) for t in a.args)
            if a.predicate in fluents:
                neg.add(fact)
            elif fact in static:
                return None
        if pos & neg:
            return None
        base: list[Conj] = [(frozenset(pos), frozenset(neg))]
        if na.rest:
            rest = self._dnf(And(tuple(na.rest)), env, True, na.action.loc)
            base = _product(base, rest, na.action.loc)
            if not base:
                return None
        add: dict = {}  # dicts, not sets: their order, and so the grounding, is reproducible
        delete: dict = {}
        conds: dict[tuple, tuple[list[Conj], set, set]] = {}
        for e in na.effects:
            if not e.params and e.condition is None:
                fact = (e.atom.predicate,) + tuple(term_value(t, env) for t in e.atom.args)
                (add if e.add else delete)[fact] = None
                continue
            names = [p.name for p in e.params]
            domains = [self.types.objects_of(p.types, p.type_loc or p.loc) for p in e.params]
            for combo in itertools.product(*domains):
                env2 = dict(env)
                env2.update(zip(names, combo))
                fact = (e.atom.predicate,) + tuple(term_value(t, env2) for t in e.atom.args)
                if e.condition is None:
                    cdnf = _TRUE
                else:
                    cdnf = self._dnf(e.condition, env2, True, e.atom.loc)
                if not cdnf:
                    continue
                if cdnf == _TRUE:
                    (add if e.add else delete)[fact] = None
                    continue
                key = tuple(cdnf)
                entry = conds.get(key)
                if entry is None:
                    entry = conds[key] = (cdnf, {}, {})
                (entry[1] if e.add else entry[2])[fact] = None
        cost = sch.fixed_cost if sch.fixed_cost is not None else self._cost(sch, binding)
        args = binding[:len(na.action.params)]
        cond_list = list(conds.values())
        return _Candidate(sch, args, base, add, delete, cond_list, cost,
                          fired=[False] * len(cond_list))

    def _try_fire(self, cand: _Candidate) -> None:
        reached, new = self.reached, self.new
        if not cand.enabled:
            if not any(reached.issuperset(p) for p, _ in cand.pre):
                return
            cand.enabled = True
            for f in cand.add:
                if f not in reached:
                    new[f] = None
        for i, (cdnf, add, _d) in enumerate(cand.cond):
            if cand.fired[i]:
                continue
            if any(reached.issuperset(p) for p, _ in cdnf):
                cand.fired[i] = True
                for f in add:
                    if f not in reached:
                        new[f] = None

    # -- ground conditions ------------------------------------------------------------------
    def _dnf(self, c: Condition, env: dict[str, str], positive: bool, loc: Location | None
             ) -> list[Conj]:
        """``c`` (or its negation) under ``env`` as a list of conjunctions of fluent literals,
        static atoms and equalities already decided; [] is false, [(∅, ∅)] is true."""
        if isinstance(c, Atom):
            fact = (c.predicate,) + tuple(term_value(t, env) for t in c.args)
            if c.predicate not in self.fluents:
                return _TRUE if (fact in self.static) == positive else []
            return [(frozenset((fact,)), _EMPTY)] if positive else [(_EMPTY, frozenset((fact,)))]
        if isinstance(c, Equals):
            same = term_value(c.left, env) == term_value(c.right, env)
            return _TRUE if same == positive else []
        if isinstance(c, Not):
            return self._dnf(c.condition, env, not positive, loc)
        if isinstance(c, Truth):
            return _TRUE if positive else []
        if isinstance(c, (And, Or)):
            return self._combine([lambda p=p: self._dnf(p, env, positive, loc) for p in c.parts],
                                 isinstance(c, And) == positive, loc)
        if isinstance(c, Imply):
            parts = [lambda: self._dnf(c.antecedent, env, not positive, loc),
                     lambda: self._dnf(c.consequent, env, positive, loc)]
            return self._combine(parts, not positive, loc)
        if isinstance(c, (ForAll, Exists)):
            names = [p.name for p in c.params]
            domains = [self.types.objects_of(p.types, p.type_loc or p.loc) for p in c.params]

            def body(combo: tuple[str, ...]):
                env2 = dict(env)
                env2.update(zip(names, combo))
                return self._dnf(c.body, env2, positive, loc)
            parts = [lambda combo=combo: body(combo) for combo in itertools.product(*domains)]
            return self._combine(parts, isinstance(c, ForAll) == positive, loc)
        raise PDDLUnsupportedError(f"unsupported condition {type(c).__name__}",
                                   getattr(c, "loc", loc))

    @staticmethod
    def _combine(parts, conjunction: bool, loc: Location | None) -> list[Conj]:
        if conjunction:
            pos: set = set()
            neg: set = set()
            multi = []
            for part in parts:
                d = part()
                if not d:
                    return []
                if len(d) == 1:  # one conjunction: just collect its literals (linear time)
                    pos.update(d[0][0])
                    neg.update(d[0][1])
                else:
                    multi.append(d)
            if not pos.isdisjoint(neg):
                return []
            result = [(frozenset(pos), frozenset(neg))] if (pos or neg) else _TRUE
            for d in multi:
                result = _product(result, d, loc)
                if not result:
                    return []
            return result
        out: dict[Conj, None] = {}
        for part in parts:
            d = part()
            for conj in d:
                if not conj[0] and not conj[1]:
                    return _TRUE
                out[conj] = None
            if len(out) > MAX_DNF:
                raise PDDLUnsupportedError(
                    f"a condition expands to more than {MAX_DNF} disjuncts when grounded", loc)
        return list(out)

    # -- fixpoint -----------------------------------------------------------------------------
    def run(self) -> None:
        for sch in self.schemas:
            self._join(sch, None, {})
        while self.new:
            self.stats.rounds += 1
            delta: dict[str, list] = {}
            for fact in self.new:
                if fact in self.reached:
                    continue
                self.reached.add(fact)
                if self._rel(fact[0]).add(fact[1:]):
                    delta.setdefault(fact[0], []).append(fact[1:])
            self.new = {}
            still = []
            for cand in self.pending:
                self._try_fire(cand)
                if not cand.enabled or not all(cand.fired):
                    still.append(cand)
            self.pending = still
            for sch in self.schemas:
                for i, atom in enumerate(sch.join_atoms):
                    if atom.predicate in delta:
                        self._join(sch, i, delta)


def _product(a: list[Conj], b: list[Conj], loc: Location | None) -> list[Conj]:
    if a is _TRUE or a == _TRUE:
        return b
    out: dict[Conj, None] = {}
    for p1, n1 in a:
        for p2, n2 in b:
            p = p1 | p2
            n = n1 | n2
            if p & n:
                continue
            out[(p, n)] = None
        if len(out) > MAX_DNF:
            raise PDDLUnsupportedError(
                f"a condition expands to more than {MAX_DNF} disjuncts when grounded", loc)
    return list(out)


# ----------------------------------------------------------------------------- the task


EAGER_MASKS = 8192
"""Tasks with at most this many facts get their operator bitmasks at once; larger ones when
first searched (see `afp_pddl.planning.task.Operator`)."""


def _build_task(g: _Grounder) -> Task:
    facts = tuple(sorted(g.reached))
    index = {f: i for i, f in enumerate(facts)}
    eager = len(facts) <= EAGER_MASKS
    if eager:
        bit = {f: 1 << i for f, i in index.items()}
        get = bit.get
    else:
        bit = None

        def get(f, default=None):
            i = index.get(f)
            return default if i is None else 1 << i

    def mask(fs) -> int:
        m = 0
        for f in fs:
            m |= get(f, 0)
        return m

    def conj_masks(dnf) -> list[tuple[int, int]]:
        out = []
        for conj in dnf:
            m = 0
            for f in conj[0]:
                b = get(f)
                if b is None:
                    break
                m |= b
            else:
                out.append((m, mask(conj[1])))
        return out

    ops: list[Operator] = []
    if g.strips:  # STRIPS-like: one conjunction whose positive facts were all reached
        one = bit if eager else index
        for sch, bindings, cols in g.strips:
            sch.strips.build(bindings, cols, one, ops, Operator, sch.normal.name,
                             sch.fixed_cost, lambda b, sch=sch: g._cost(sch, b), eager)
    for cand in g.candidates:
        if not cand.enabled:
            continue
        add_all = mask(cand.add)
        del_all = mask(cand.delete)
        conds = [(conj_masks(cdnf), mask(a), mask(d)) for cdnf, a, d in cand.cond]
        name = cand.schema.normal.name
        for pre, neg in conj_masks(cand.pre):
            add, delete = add_all, del_all
            cond_effects = []
            for cms, cadd, cdel in conds:
                for cpre, cneg in cms:
                    if cpre & neg or cneg & pre:
                        continue  # contradicts the precondition: never fires
                    cpre &= ~pre
                    cneg &= ~neg
                    if not cpre and not cneg:
                        add |= cadd
                        delete |= cdel
                    else:
                        cond_effects.append(CondEffect(cpre, cneg, cadd, cdel & ~cadd))
            delete &= ~add
            if not cond_effects and not (add & ~pre) and not (delete & ~neg):
                continue  # no effect at all
            ops.append(Operator(len(ops), name, cand.args, pre, neg, add, delete,
                                tuple(cond_effects), cand.cost))
    goal_dnf = g._dnf(g.problem.goal, {}, True, g.problem.loc)
    goals = tuple(conj_masks(goal_dnf))
    init = mask(g.init_fluents)
    return Task(g.problem.name, facts, init, goals, tuple(ops), has_costs=g.use_costs)


def prune_irrelevant(task: Task) -> Task:
    """A copy of ``task`` without the operators that cannot help reach the goal (operators
    whose index stays the same are shared with ``task``, not copied).

    Backward relevance: a fact is needed true if the goal or the precondition of a relevant
    operator asks for it, needed false if one asks for its negation, and both if it occurs in
    an effect condition of a relevant operator; an operator is relevant if it adds a fact needed
    true or deletes one needed false. Fixpoint over the operators; the rest are dropped and the
    survivors renumbered. Dropping an irrelevant step from any plan leaves a valid plan that is
    no more costly (its effects only make needed facts "more" right), so solvability and the
    optimal cost are unchanged. Pyperplan prunes the same way; Fast Downward prunes by
    causal-graph relevance of whole variables, which keeps more (e.g. all of trucks' time
    steps).
    """
    if task.operators and task.operators[0].pre is None:
        return _prune_irrelevant_sets(task)
    need_pos = need_neg = 0
    for pos, neg in task.goals:
        need_pos |= pos
        need_neg |= neg
    ops = task.operators
    # Operators with conditional effects also add and delete what those may add and delete.
    effects = {op.index: (op.add | _ored_masks(c.add for c in op.cond),
                          op.delete | _ored_masks(c.delete for c in op.cond))
               for op in compress(ops, map(attrgetter("cond"), ops))}
    relevant = [False] * len(ops)
    # Each pass keeps only the operators not (yet) found relevant. Passes run backwards:
    # grounding emits operators roughly in forward reachability order, so backwards most
    # chains of relevance are found in one pass. (The fixpoint is the same in any order.)
    remaining: Collection[Operator] = ops[::-1]
    while remaining:
        rest = []
        for op in remaining:
            if op.cond:
                add, delete = effects[op.index]
                if not (add & need_pos or delete & need_neg):
                    rest.append(op)
                    continue
                for c in op.cond:  # an effect condition matters both ways: true or false
                    need_pos |= c.pre | c.neg
                    need_neg |= c.pre | c.neg
            elif not (op.add & need_pos or op.delete & need_neg):
                rest.append(op)
                continue
            relevant[op.index] = True
            need_pos |= op.pre
            need_neg |= op.neg
        if len(rest) == len(remaining):
            break
        remaining = rest
    return Task(task.name, task.facts, task.init, task.goals, _renumbered(ops, relevant),
                has_costs=task.has_costs)


def _ored_masks(masks) -> int:
    out = 0
    for m in masks:
        out |= m
    return out


def _renumbered(ops: tuple[Operator, ...], keep: list[bool]) -> tuple[Operator, ...]:
    """The kept operators with indices 0..k-1. Those whose index does not change are shared
    with the input (all of them when nothing is dropped); the others are copies."""
    if all(keep):
        return ops
    out = []
    for op, k in zip(ops, keep):
        if not k:
            continue
        if op.index != len(out):
            op = Operator(len(out), op.name, op.args, op.pre, op.neg, op.add, op.delete,
                          op.cond, op.cost, op.pre_facts, op.neg_facts, op.add_facts,
                          op.del_facts)
        out.append(op)
    return ops if len(out) == len(ops) else tuple(out)


def _prune_irrelevant_sets(task: Task) -> Task:
    """`prune_irrelevant` over fact sets, for huge tasks whose bitmasks are still deferred."""
    def facts(op: Operator, attr: str) -> tuple[int, ...]:
        mask = getattr(op, attr)
        return getattr(op, _TUPLE_OF[attr]) if mask is None else tuple(bits(mask))
    need_pos: set[int] = set()
    need_neg: set[int] = set()
    for pos, neg in task.goals:
        need_pos.update(bits(pos))
        need_neg.update(bits(neg))
    adds, dels = [], []
    for op in task.operators:
        a, d = set(facts(op, "add")), set(facts(op, "delete"))
        for c in op.cond:
            a.update(bits(c.add))
            d.update(bits(c.delete))
        adds.append(a)
        dels.append(d)
    relevant = [False] * len(task.operators)
    changed = True
    while changed:
        changed = False
        for i, op in enumerate(task.operators):
            if relevant[i] or (need_pos.isdisjoint(adds[i]) and need_neg.isdisjoint(dels[i])):
                continue
            relevant[i] = changed = True
            need_pos.update(facts(op, "pre"))
            need_neg.update(facts(op, "neg"))
            for c in op.cond:
                both = set(bits(c.pre | c.neg))
                need_pos |= both
                need_neg |= both
    return Task(task.name, task.facts, task.init, task.goals,
                _renumbered(task.operators, relevant), has_costs=task.has_costs)


_TUPLE_OF = {"pre": "pre_facts", "neg": "neg_facts", "add": "add_facts", "delete": "del_facts"}


def ground(domain: Domain, problem: Problem, stats: GroundingStats | None = None) -> Task:
    """Ground ``problem`` of ``domain`` into a compact `Task` by relaxed reachability.

    Raises `PDDLError` for semantic problems found on the way (unknown type, missing function
    value) and `PDDLUnsupportedError` for a condition whose DNF grows past `MAX_DNF`.
    """
    start = time.perf_counter()
    gc_was_enabled = gc.isenabled()
    gc.disable()  # grounding allocates many small tuples and frees nothing: no cycles to find
    try:
        g = _Grounder(domain, problem)
        g.run()
        task = _build_task(g)
    finally:
        if gc_was_enabled:
            gc.enable()
    st = g.stats
    st.operators = len(task.operators)
    st.facts = len(task.facts)
    st.time = time.perf_counter() - start
    if stats is not None:
        for k, v in vars(st).items():
            setattr(stats, k, v)
    log.info("grounded %s: %d operators, %d facts, %d candidates, %d rounds, %.3f s",
             problem.name, st.operators, st.facts, st.candidates, st.rounds, st.time)
    return task


def clear_caches() -> None:
    """Forget the join plans memoised across problems (they depend only on a domain's
    schemas; a benchmark of cold starts calls this)."""
    _plan_steps.cache_clear()


__all__ = ["MAX_DNF", "GroundingStats", "clear_caches", "ground"]
