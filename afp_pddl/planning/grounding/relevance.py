"""Relevance pruning: the operators that cannot help reach the goal, dropped.

Grounding keeps every reachable operator (as Fast Downward's translator does before its own
relevance analysis); `prune_irrelevant` removes those irrelevant to the goal, on request.
"""

from __future__ import annotations

from collections.abc import Collection
from itertools import compress
from operator import attrgetter

from afp_pddl.planning.deadline import NO_DEADLINE, Deadline
from afp_pddl.planning.task import Operator, Task, bits

_CHECK = 4095
"""The deadline is checked every `_CHECK` + 1 operators."""


def prune_irrelevant(task: Task, deadline: Deadline = NO_DEADLINE) -> Task:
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
    steps). Raises `TimeLimitReached` once ``deadline`` has passed.
    """
    if task.operators and task.operators[0].pre is None:
        return _prune_irrelevant_sets(task, deadline)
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
        for k, op in enumerate(remaining):
            if not k & _CHECK:
                deadline.check()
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
    return Task(task.name, task.facts, task.init, task.goals,
                _renumbered(ops, relevant, deadline), has_costs=task.has_costs)


def _ored_masks(masks) -> int:
    out = 0
    for m in masks:
        out |= m
    return out


def _renumbered(ops: tuple[Operator, ...], keep: list[bool], deadline: Deadline
                ) -> tuple[Operator, ...]:
    """The kept operators with indices 0..k-1. Those whose index does not change are shared
    with the input (all of them when nothing is dropped); the others are copies."""
    if all(keep):
        return ops
    out = []
    for i, (op, k) in enumerate(zip(ops, keep, strict=False)):
        if not i & _CHECK:
            deadline.check()
        if not k:
            continue
        if op.index != len(out):
            op = Operator(len(out), op.name, op.args, op.pre, op.neg, op.add, op.delete,
                          op.cond, op.cost, op.pre_facts, op.neg_facts, op.add_facts,
                          op.del_facts)
        out.append(op)
    return ops if len(out) == len(ops) else tuple(out)


def _prune_irrelevant_sets(task: Task, deadline: Deadline = NO_DEADLINE) -> Task:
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
    for k, op in enumerate(task.operators):
        if not k & _CHECK:
            deadline.check()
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
            if not i & _CHECK:
                deadline.check()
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
                _renumbered(task.operators, relevant, deadline), has_costs=task.has_costs)


_TUPLE_OF = {"pre": "pre_facts", "neg": "neg_facts", "add": "add_facts", "delete": "del_facts"}
