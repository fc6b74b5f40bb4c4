"""The compact grounded task that search works on.

Produced by `afp_pddl.planning.grounding.ground(domain, problem)`; it knows nothing of PDDL syntax.

Representation
--------------
* Facts are integers ``0 .. n_facts-1``; ``task.facts[i]`` is the ground atom as a tuple
  ``(predicate, arg1, ...)`` of lower-case names and ``task.fact_name(i)`` prints it as PDDL.
  Only fluent facts are kept: static facts (predicates no action changes) are evaluated during
  grounding and disappear from the task.
* A state is a Python ``int`` used as a bitset: fact ``i`` holds iff ``state >> i & 1``. States
  are immutable, hashable and cheap to copy and compare, so they go straight into dicts/sets.
* An `Operator` has bitmasks ``pre`` (facts that must hold), ``neg`` (facts that must not hold:
  negative preconditions), ``add`` and ``delete``, a tuple of `CondEffect` (each with its own
  positive/negative condition masks and add/delete masks, evaluated on the state *before* the
  step), a ``cost`` and, for printing and for the TAMP bridge, the action schema ``name`` and the
  argument object names ``args``. Several operators may share name and args when a disjunctive
  precondition was split (DNF) into several conjunctions.
* PDDL semantics of a step: all (conditional) effects are evaluated in the old state; then deletes
  are applied, then adds (an atom both added and deleted ends up true).
* The goal is a disjunction of conjunctions (almost always exactly one): ``task.goals`` is a tuple
  of ``(pos_mask, neg_mask)``; a state is a goal if it satisfies any of them.

What TAMP search uses
---------------------
``task.init``, ``task.applicable(state)`` (indexed successor generator, not a scan of all
operators), ``task.apply(state, op)``, ``task.is_goal(state)``, ``task.unsatisfied_goals(state)``
(count of goal atoms not yet true, minimum over goal disjuncts), and ``op.name`` / ``op.args`` /
``op.label`` for the schema name and object names of a step.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from afp_pddl.planning.deadline import NO_DEADLINE, Deadline

Fact = tuple[str, ...]


def bits(mask: int) -> Iterator[int]:
    """The indices of the set bits of ``mask``, lowest first."""
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


def bit_list(mask: int) -> list[int]:
    """`bits` as a list (for precomputed tuples)."""
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


@dataclass(frozen=True, slots=True)
class CondEffect:
    """A conditional effect ``(when (and pre (not neg)) (and add (not delete)))``, ground."""

    pre: int
    neg: int
    add: int
    delete: int


@dataclass(eq=False, slots=True)
class Operator:
    """A ground action (one conjunction of its precondition, when that was a disjunction).

    Identity semantics (``eq=False``): two operators are the same only if they are the same
    object; ``index`` is the operator's position in ``task.operators``. On a very large task
    (more than `afp_pddl.planning.grounding.EAGER_MASKS` facts) the bitmasks ``pre``, ``neg``,
    ``add``, ``delete`` are None until `Task.prepare` (called by ``applicable``/``apply`` and the
    heuristics) builds them from the sorted fact tuples ``pre_facts``/``neg_facts``/
    ``add_facts``/``del_facts``, which are filled only in that case: a Python int costs memory
    up to its highest bit, so 100k operators over 30k facts would need about a gigabyte of
    masks. Use ``bits(op.pre)`` for the facts of a prepared operator.
    """

    index: int
    name: str
    args: tuple[str, ...]
    pre: int | None
    neg: int | None
    add: int | None
    delete: int | None
    cond: tuple[CondEffect, ...] = ()
    cost: float = 1
    pre_facts: tuple[int, ...] = ()
    neg_facts: tuple[int, ...] = ()
    add_facts: tuple[int, ...] = ()
    del_facts: tuple[int, ...] = ()

    @property
    def label(self) -> str:
        """The step as it is written in a plan file: ``(name arg1 arg2)``."""
        return "(" + " ".join((self.name,) + self.args) + ")"

    def is_applicable(self, state: int) -> bool:
        """True iff the precondition holds in ``state``."""
        return state & self.pre == self.pre and not state & self.neg

    def __repr__(self) -> str:
        return f"Operator#{self.index}{self.label}"


@dataclass(eq=False)
class Task:
    """A grounded planning task over integer facts and bitset states (see module docstring)."""

    name: str
    facts: tuple[Fact, ...]
    init: int
    goals: tuple[tuple[int, int], ...]
    operators: tuple[Operator, ...]
    has_costs: bool = False
    """True if the problem uses ``:action-costs`` (plans are printed with "(general cost)")."""
    fact_index: dict[Fact, int] = field(init=False, repr=False)
    _buckets: dict[int, tuple[Operator, ...]] = field(init=False, repr=False)
    _always: tuple[Operator, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.fact_index = {f: i for i, f in enumerate(self.facts)}
        self._buckets = None  # type: ignore[assignment]  # built on first use (search only)
        self._always = ()

    def prepare(self, deadline: Deadline = NO_DEADLINE) -> None:
        """Build any operator bitmasks still missing (see `Operator`); idempotent, cheap when
        they exist. Raises `TimeLimitReached` once ``deadline`` has passed (what is built
        stays built)."""
        if self.operators and self.operators[-1].pre is not None and \
                self.operators[0].pre is not None:
            return
        for k, op in enumerate(self.operators):
            if not k & 1023:
                deadline.check()
            if op.pre is None:
                op.pre = _mask(op.pre_facts)
                op.neg = _mask(op.neg_facts)
                op.add = _mask(op.add_facts)
                op.delete = _mask(op.del_facts)

    # -- successor generation ---------------------------------------------------------------
    def build_successor_index(self, deadline: Deadline = NO_DEADLINE) -> None:
        """Index each operator under one of its positive precondition facts (`applicable`
        does it on first use; a search with a deadline calls it first, since it raises
        `TimeLimitReached` once ``deadline`` has passed).

        The key is the precondition fact that occurs in the fewest operators' preconditions
        (usually the most specific one, e.g. ``(at truck1 l3)`` rather than ``(time-now t4)``),
        so a state visits only the buckets of its true facts, and each bucket is small.
        """
        if self._buckets is not None:
            return
        self.prepare(deadline)
        freq = [0] * len(self.facts)
        pres = []
        for op in self.operators:
            if not op.index & 4095:
                deadline.check()
            pre = op.pre_facts or bit_list(op.pre)
            pres.append(pre)
            for f in pre:
                freq[f] += 1
        buckets: dict[int, list[Operator]] = {}
        always: list[Operator] = []
        for op, pre in zip(self.operators, pres, strict=False):
            if not op.index & 4095:
                deadline.check()
            if not pre:
                always.append(op)
                continue
            key = min(pre, key=freq.__getitem__)
            buckets.setdefault(key, []).append(op)
        self._buckets = {k: tuple(v) for k, v in buckets.items()}
        self._always = tuple(always)

    def applicable(self, state: int) -> list[Operator]:
        """The operators applicable in ``state``, in increasing index order."""
        if self._buckets is None:
            self.build_successor_index()
        result = [op for op in self._always if not state & op.neg]
        buckets = self._buckets
        s = state
        while s:
            low = s & -s
            s ^= low
            bucket = buckets.get(low.bit_length() - 1)
            if bucket:
                for op in bucket:
                    if state & op.pre == op.pre and not state & op.neg:
                        result.append(op)
        result.sort(key=_op_index)
        return result

    # -- semantics ----------------------------------------------------------------------------
    def apply(self, state: int, op: Operator) -> int:
        """The state after applying ``op`` in ``state`` (``op`` is assumed applicable)."""
        if op.add is None:
            self.prepare()
        if not op.cond:
            return (state & ~op.delete) | op.add
        add, delete = op.add, op.delete
        for c in op.cond:
            if state & c.pre == c.pre and not state & c.neg:
                add |= c.add
                delete |= c.delete
        return (state & ~delete) | add

    def is_goal(self, state: int) -> bool:
        """True iff ``state`` satisfies the goal."""
        return any(state & pos == pos and not state & neg for pos, neg in self.goals)

    def unsatisfied_goals(self, state: int) -> int:
        """How many goal literals are false in ``state`` (minimum over goal disjuncts)."""
        best = None
        for pos, neg in self.goals:
            n = (pos & ~state).bit_count() + (neg & state).bit_count()
            if best is None or n < best:
                best = n
        return best if best is not None else 0

    # -- printing -----------------------------------------------------------------------------
    def fact_name(self, i: int) -> str:
        """Fact ``i`` as a PDDL atom, e.g. ``(on a b)``."""
        return "(" + " ".join(self.facts[i]) + ")"

    def state_atoms(self, state: int) -> list[str]:
        """The true facts of ``state`` as PDDL atoms."""
        return [self.fact_name(i) for i in bits(state)]

    def mask(self, facts: Sequence[Fact]) -> int:
        """The bitmask of the given facts (KeyError for a fact the task does not have)."""
        m = 0
        for f in facts:
            m |= 1 << self.fact_index[f]
        return m

    def plan_cost(self, plan: Sequence[Operator]) -> float:
        """Sum of the operators' costs."""
        return sum(op.cost for op in plan)

    def __repr__(self) -> str:
        return f"Task({self.name!r}, {len(self.facts)} facts, {len(self.operators)} operators)"


def _op_index(op: Operator) -> int:
    return op.index


def _mask(facts: Sequence[int]) -> int:
    m = 0
    for f in facts:
        m |= 1 << f
    return m
