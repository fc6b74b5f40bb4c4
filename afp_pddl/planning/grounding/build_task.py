"""The compact `Task` from the reachability model: facts become integers, actions operators.

Fluent facts reached become integers 0..n-1 (sorted; every container whose order matters is a
list or dict, so the task does not depend on string hashing). The STRIPS-like batches come
first, in emission order, then each enabled candidate becomes one `Operator` per DNF disjunct
whose atoms are all reachable, with static facts gone, deletes of unreachable facts dropped,
add-after-delete semantics applied, and operators without any effect dropped (as Fast
Downward's translator does, e.g. gripper's ``(move rooma rooma)``). Tasks over more than
`EAGER_MASKS` facts keep sorted fact tuples and build the bitmasks when first searched.
"""

from __future__ import annotations

from collections.abc import Iterable

from afp_pddl.pddl.ast import Problem
from afp_pddl.planning.deadline import NO_DEADLINE, Deadline
from afp_pddl.planning.grounding.instantiate import Candidate, action_cost
from afp_pddl.planning.grounding.reachability import Reachability
from afp_pddl.planning.task import CondEffect, Operator, Task

EAGER_MASKS = 8192
"""Tasks with at most this many facts get their operator bitmasks at once; larger ones when
first searched (see `afp_pddl.planning.task.Operator`)."""

Fact = tuple[str, ...]


class _FactBits:
    """Bitmasks of reached facts (facts not reached have none)."""

    def __init__(self, facts: tuple[Fact, ...]):
        self.index = {f: i for i, f in enumerate(facts)}
        self.eager = len(facts) <= EAGER_MASKS
        if self.eager:
            self.bit: dict[Fact, int] | None = {f: 1 << i for f, i in self.index.items()}
            self.get = self.bit.get
        else:
            self.bit = None
            index = self.index

            def get(f, default=None):
                i = index.get(f)
                return default if i is None else 1 << i
            self.get = get

    def mask(self, fs: Iterable[Fact]) -> int:
        """The facts of ``fs`` that were reached, as a bitmask."""
        get = self.get
        m = 0
        for f in fs:
            m |= get(f, 0)
        return m

    def conj_masks(self, dnf) -> list[tuple[int, int]]:
        """The (positive, negative) masks of the conjunctions of ``dnf`` whose positive facts
        were all reached."""
        get = self.get
        out = []
        for conj in dnf:
            m = 0
            for f in conj[0]:
                b = get(f)
                if b is None:
                    break
                m |= b
            else:
                out.append((m, self.mask(conj[1])))
        return out


def build_task(model: Reachability, problem: Problem, use_costs: bool,
               deadline: Deadline = NO_DEADLINE) -> Task:
    """The task of ``problem`` from its reachability ``model`` (the deadline is checked
    between batches and every 1024 candidates)."""
    facts = tuple(sorted(model.facts.reached))
    fb = _FactBits(facts)
    ops: list[Operator] = []
    if model.strips:  # STRIPS-like: one conjunction whose positive facts were all reached
        one = fb.bit if fb.eager else fb.index
        values = model.values
        for sch, bindings, cols in model.strips:
            deadline.check()
            sch.strips.build(bindings, cols, one, ops, Operator, sch.normal.name,
                             sch.fixed_cost, lambda b, sch=sch: action_cost(sch, b, values),
                             fb.eager)
    for k, cand in enumerate(model.candidates):
        if not k & 1023:
            deadline.check()
        if cand.enabled:
            _add_operators(cand, fb, ops)
    goal_dnf = model.conds.dnf(problem.goal, {}, True, problem.loc)
    goals = tuple(fb.conj_masks(goal_dnf))
    init = fb.mask(model.facts.init_fluents)
    return Task(problem.name, facts, init, goals, tuple(ops), has_costs=use_costs)


def _add_operators(cand: Candidate, fb: _FactBits, ops: list[Operator]) -> None:
    """Append the operators of an enabled candidate: one per reachable precondition disjunct
    that has an effect."""
    mask = fb.mask
    add_all = mask(cand.add)
    del_all = mask(cand.delete)
    conds = [(fb.conj_masks(cdnf), mask(a), mask(d)) for cdnf, a, d in cand.cond]
    name = cand.schema.normal.name
    for pre, neg in fb.conj_masks(cand.pre):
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
