"""Grounding by relaxed reachability: lifted domain + problem -> compact `Task`.

Pipeline (each step in its own function):

1. `normalize` prepares each action schema (core atoms of the precondition, effect literals,
   cost terms) and the objects per type.
2. Relaxed reachability, semi-naive: the first round joins every schema's core atoms over the
   initial facts (static facts included); later rounds join only with at least one atom matched
   against the facts new in the last round. Joins bind one atom at a time, most selective first,
   through hash indexes on the bound argument positions, so no product over all objects is ever
   built (parameters that occur in no core atom are enumerated over their type last). Each
   ground candidate's full precondition (negations, `or`, `imply`, quantifiers expanded over
   typed objects, static atoms and equalities evaluated) becomes a DNF over fluent literals;
   it is *enabled* once one disjunct's positive atoms are reached (negative literals are
   relaxed away), and then its add effects (conditional ones once their condition is reachable)
   become reached facts. Repeat until no new fact appears.
3. `_build_task`: fluent facts reached become integers 0..n-1 (sorted, so the result does not
   depend on hashing), each enabled candidate becomes one `Operator` per DNF disjunct whose
   atoms are all reachable, with static facts gone, deletes of unreachable facts dropped, add-
   after-delete semantics applied, and operators without any effect dropped (as Fast Downward's
   translator does, e.g. gripper's ``(move rooma rooma)``).

Disjunctions are handled by splitting into several operators (DNF; an error past `MAX_DNF`
disjuncts), conditional effects are kept as `CondEffect`s (a disjunctive effect condition gives
one `CondEffect` per disjunct).
"""

from __future__ import annotations

import itertools
import logging
import time
from dataclasses import dataclass, field

from afp_pddl.errors import Location, PDDLError, PDDLUnsupportedError
from afp_pddl.normalize import (NormalAction, TypeTable, cost_value, fluent_predicates,
                                function_values, normalize_action, term_value,
                                uses_action_costs)
from afp_pddl.pddl.ast import (And, Atom, Condition, Constant, Domain, Equals, Exists, ForAll,
                               Imply, Not, Or, Problem, Truth, Variable)
from afp_pddl.task import CondEffect, Operator, Task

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
    """The known tuples of one predicate with lazily built hash indexes on argument positions."""

    __slots__ = ("facts", "members", "indexes")

    def __init__(self) -> None:
        self.facts: list[tuple[str, ...]] = []
        self.members: set[tuple[str, ...]] = set()
        self.indexes: dict[tuple[int, ...], dict[tuple[str, ...], list[tuple[str, ...]]]] = {}

    def add(self, args: tuple[str, ...]) -> bool:
        if args in self.members:
            return False
        self.members.add(args)
        self.facts.append(args)
        for positions, index in self.indexes.items():
            index.setdefault(tuple(args[p] for p in positions), []).append(args)
        return True

    def index(self, positions: tuple[int, ...]) -> dict[tuple[str, ...], list[tuple[str, ...]]]:
        idx = self.indexes.get(positions)
        if idx is None:
            idx = {}
            for args in self.facts:
                idx.setdefault(tuple(args[p] for p in positions), []).append(args)
            self.indexes[positions] = idx
        return idx


# ----------------------------------------------------------------------------- join plans


@dataclass
class _Step:
    """One atom of a join: look up (or scan) its relation, bind new variables, check."""

    predicate: str
    key_positions: tuple[int, ...]
    key_sources: tuple[tuple[bool, object], ...]  # (is_var, var index | constant)
    assign: tuple[tuple[int, int], ...]  # (arg position, var index) first bound here
    repeats: tuple[tuple[int, int], ...]  # (arg position, var index) bound earlier in this atom
    type_checks: tuple[tuple[int, frozenset | None], ...]
    filters: tuple[tuple[object, object, bool, bool, bool], ...]
    delta: bool = False


@dataclass
class _Schema:
    """A normalised action schema with what the join needs."""

    index: int
    normal: NormalAction
    var_index: dict[str, int]
    var_types: list[frozenset | None]
    var_objects: list[list[str]]
    seen: set[tuple[str, ...]] = field(default_factory=set)


@dataclass(eq=False)
class _Candidate:
    """A ground action found reachable (or waiting to be)."""

    schema: _Schema
    args: tuple[str, ...]
    pre: list[Conj]
    add: set
    delete: set
    cond: list[tuple[list[Conj], set, set]]
    cost: float
    enabled: bool = False
    fired: list[bool] = field(default_factory=list)


class _Grounder:
    def __init__(self, domain: Domain, problem: Problem):
        self.domain = domain
        self.problem = problem
        self.types = TypeTable(domain, problem)
        self.fluents = fluent_predicates(domain)
        self.use_costs = uses_action_costs(problem)
        self.values = function_values(problem)
        self.relations: dict[str, _Relation] = {}
        self.static: set[Fact] = set()
        self.reached: set[Fact] = set()
        self.new: dict[Fact, None] = {}
        self.candidates: list[_Candidate] = []
        self.pending: list[_Candidate] = []
        self.stats = GroundingStats()
        for item in problem.init:
            if isinstance(item, Atom):
                fact = (item.predicate,) + tuple(t.name for t in item.args)
                self._rel(item.predicate).add(fact[1:])
                if item.predicate in self.fluents:
                    self.reached.add(fact)
                else:
                    self.static.add(fact)
        self.schemas = [self._schema(i, normalize_action(a)) for i, a in
                        enumerate(domain.actions)]
        self.stats.schemas = len(self.schemas)

    def _rel(self, predicate: str) -> _Relation:
        rel = self.relations.get(predicate)
        if rel is None:
            rel = self.relations[predicate] = _Relation()
        return rel

    def _schema(self, i: int, na: NormalAction) -> _Schema:
        var_index = {}
        var_types: list[frozenset | None] = []
        var_objects = []
        for p in na.params:
            var_index[p.name] = len(var_types)
            objs = self.types.objects_of(p.types, p.type_loc or p.loc)
            var_objects.append(objs)
            var_types.append(None if len(objs) == len(self.types.objects)
                             else self.types.members(p.types))
        return _Schema(i, na, var_index, var_types, var_objects)

    # -- joins --------------------------------------------------------------------------------
    def _plan(self, sch: _Schema, delta_atom: int | None) -> tuple[list[_Step], list]:
        """Order the core atoms (delta atom first, then most selective) into join steps;
        also return the (in)equalities not decided by the atoms' variables."""
        atoms = list(enumerate(sch.normal.core_atoms))
        bound: set[int] = set()
        order: list[Atom] = []
        deltas: list[bool] = []
        if delta_atom is not None:
            order.append(atoms[delta_atom][1])
            deltas.append(True)
            atoms.pop(delta_atom)
            bound.update(self._vars_of(sch, order[0]))
        while atoms:
            def score(item: tuple[int, Atom]) -> tuple:
                a = item[1]
                n_bound = sum(1 for t in a.args if isinstance(t, Constant) or
                              sch.var_index[t.name] in bound)
                free = len(self._vars_of(sch, a) - bound)
                size = len(self._rel(a.predicate).facts)
                return (free > 0, size / (8.0 ** n_bound), item[0])
            best = min(atoms, key=score)
            atoms.remove(best)
            order.append(best[1])
            deltas.append(False)
            bound.update(self._vars_of(sch, best[1]))
        steps = []
        bound = set()
        pending_filters = list(sch.normal.equalities)
        for atom, is_delta in zip(order, deltas):
            key_pos, key_src, assign, repeats = [], [], [], []
            newly: set[int] = set()
            for pos, t in enumerate(atom.args):
                if isinstance(t, Constant):
                    key_pos.append(pos)
                    key_src.append((False, t.name))
                    continue
                v = self._var(sch, t)
                if v in bound:
                    key_pos.append(pos)
                    key_src.append((True, v))
                elif v in newly:
                    repeats.append((pos, v))
                else:
                    newly.add(v)
                    assign.append((pos, v))
            bound |= newly
            checks = tuple((v, sch.var_types[v]) for v in sorted(newly)
                           if sch.var_types[v] is not None)
            filters, pending_filters = self._ready_filters(sch, pending_filters, bound)
            steps.append(_Step(atom.predicate, tuple(key_pos), tuple(key_src), tuple(assign),
                               tuple(repeats), checks, filters, is_delta))
        return steps, pending_filters

    def _vars_of(self, sch: _Schema, atom: Atom) -> set[int]:
        return {self._var(sch, t) for t in atom.args if isinstance(t, Variable)}

    def _var(self, sch: _Schema, t: Variable) -> int:
        try:
            return sch.var_index[t.name]
        except KeyError:
            raise PDDLError(f"free variable '{t.name}' in the precondition of action "
                            f"'{sch.normal.name}'", t.loc) from None

    def _ready_filters(self, sch: _Schema, filters, bound: set[int]):
        ready, rest = [], []
        for left, right, equal in filters:
            lv = isinstance(left, Variable)
            rv = isinstance(right, Variable)
            li = self._var(sch, left) if lv else left.name
            ri = self._var(sch, right) if rv else right.name
            if (not lv or li in bound) and (not rv or ri in bound):
                ready.append((li, ri, equal, lv, rv))
            else:
                rest.append((left, right, equal))
        return tuple(ready), rest

    def _join(self, sch: _Schema, delta_atom: int | None, delta: dict[str, list]) -> None:
        steps, leftover = self._plan(sch, delta_atom)
        n = len(sch.var_objects)
        vals: list = [None] * n
        unbound = [v for v in range(n) if not any(v == a[1] for s in steps for a in s.assign)]
        bound_after = set(v for s in steps for _, v in s.assign)
        final_filters, _ = self._ready_filters(sch, leftover, bound_after | set(unbound))
        relations = self.relations
        emit = self._emit

        def check_filters(filters) -> bool:
            for li, ri, equal, lv, rv in filters:
                a = vals[li] if lv else li
                b = vals[ri] if rv else ri
                if (a == b) != equal:
                    return False
            return True

        def finish() -> None:
            if not unbound:
                if final_filters and not check_filters(final_filters):
                    return
                emit(sch, tuple(vals))
                return
            for combo in itertools.product(*(sch.var_objects[v] for v in unbound)):
                for v, o in zip(unbound, combo):
                    vals[v] = o
                if final_filters and not check_filters(final_filters):
                    continue
                emit(sch, tuple(vals))

        def rec(i: int) -> None:
            if i == len(steps):
                finish()
                return
            st = steps[i]
            if st.delta:
                cands = delta.get(st.predicate, ())
                if st.key_positions:
                    want = tuple(src for _, src in st.key_sources)
                    cands = [a for a in cands if tuple(a[p] for p in st.key_positions) == want]
            else:
                rel = relations.get(st.predicate)
                if rel is None:
                    return
                if st.key_positions:
                    key = tuple(vals[src] if is_var else src for is_var, src in st.key_sources)
                    cands = rel.index(st.key_positions).get(key, ())
                else:
                    cands = rel.facts
            assign, repeats, checks, filters = st.assign, st.repeats, st.type_checks, st.filters
            for args in cands:
                for pos, v in assign:
                    vals[v] = args[pos]
                ok = True
                for pos, v in repeats:
                    if args[pos] != vals[v]:
                        ok = False
                        break
                if ok:
                    for v, allowed in checks:
                        if vals[v] not in allowed:
                            ok = False
                            break
                if ok and filters and not check_filters(filters):
                    ok = False
                if ok:
                    rec(i + 1)
            for _, v in assign:
                vals[v] = None

        rec(0)

    # -- ground candidates ------------------------------------------------------------------
    def _emit(self, sch: _Schema, binding: tuple[str, ...]) -> None:
        if binding in sch.seen:
            return
        sch.seen.add(binding)
        self.stats.candidates += 1
        cand = self._instantiate(sch, binding)
        if cand is None:
            return
        self.candidates.append(cand)
        self._try_fire(cand)
        if not cand.enabled or not all(cand.fired):
            self.pending.append(cand)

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
        add: set = set()
        delete: set = set()
        conds: dict[tuple, tuple[list[Conj], set, set]] = {}
        for e in na.effects:
            if not e.params and e.condition is None:
                fact = (e.atom.predicate,) + tuple(term_value(t, env) for t in e.atom.args)
                (add if e.add else delete).add(fact)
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
                    (add if e.add else delete).add(fact)
                    continue
                key = tuple(cdnf)
                entry = conds.get(key)
                if entry is None:
                    entry = conds[key] = (cdnf, set(), set())
                (entry[1] if e.add else entry[2]).add(fact)
        cost = 1
        if self.use_costs:
            cost = sum(cost_value(c, env, self.values) for c in na.costs)
        args = binding[:len(na.action.params)]
        cond_list = list(conds.values())
        return _Candidate(sch, args, base, add, delete, cond_list, cost,
                          fired=[False] * len(cond_list))

    def _try_fire(self, cand: _Candidate) -> None:
        reached, new = self.reached, self.new
        if not cand.enabled:
            if not any(p <= reached for p, _ in cand.pre):
                return
            cand.enabled = True
            for f in cand.add:
                if f not in reached:
                    new[f] = None
        for i, (cdnf, add, _d) in enumerate(cand.cond):
            if cand.fired[i]:
                continue
            if any(p <= reached for p, _ in cdnf):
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
            result = _TRUE
            for part in parts:
                d = part()
                if not d:
                    return []
                if d is not _TRUE and d != _TRUE:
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
                for i, atom in enumerate(sch.normal.core_atoms):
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


def _build_task(g: _Grounder) -> Task:
    facts = tuple(sorted(g.reached))
    index = {f: i for i, f in enumerate(facts)}

    def mask(fs) -> int:
        m = 0
        for f in fs:
            i = index.get(f)
            if i is not None:
                m |= 1 << i
        return m

    def conj_masks(dnf: list[Conj]) -> list[tuple[int, int]]:
        out = []
        for pos, neg in dnf:
            if all(f in index for f in pos):
                out.append((mask(pos), mask(neg)))
        return out

    enabled = [c for c in g.candidates if c.enabled]
    enabled.sort(key=lambda c: (c.schema.index, c.args))
    ops: list[Operator] = []
    for cand in enabled:
        add_all = mask(cand.add)
        del_all = mask(cand.delete)
        conds = [(conj_masks(cdnf), mask(a), mask(d)) for cdnf, a, d in cand.cond]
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
            ops.append(Operator(len(ops), cand.schema.normal.name, cand.args, pre, neg, add,
                                delete, tuple(cond_effects), cand.cost))
    goal_dnf = g._dnf(g.problem.goal, {}, True, g.problem.loc)
    goals = tuple(conj_masks(goal_dnf))
    init = mask(_init_fluents(g))
    return Task(g.problem.name, facts, init, goals, tuple(ops), has_costs=g.use_costs)


def _init_fluents(g: _Grounder) -> set[Fact]:
    out = set()
    for item in g.problem.init:
        if isinstance(item, Atom) and item.predicate in g.fluents:
            out.add((item.predicate,) + tuple(t.name for t in item.args))
    return out


def ground(domain: Domain, problem: Problem, stats: GroundingStats | None = None) -> Task:
    """Ground ``problem`` of ``domain`` into a compact `Task` by relaxed reachability.

    Raises `PDDLError` for semantic problems found on the way (unknown type, missing function
    value) and `PDDLUnsupportedError` for a condition whose DNF grows past `MAX_DNF`.
    """
    start = time.perf_counter()
    g = _Grounder(domain, problem)
    g.run()
    task = _build_task(g)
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


__all__ = ["ground", "GroundingStats", "MAX_DNF"]
