"""h_add over arrays: the fact costs and best supporters of `relaxation.relaxed_costs`, from
whole-array passes instead of a heap.

`relaxed_costs` runs a Dijkstra in Python, one (fact, operator) pair at a time; on a task with
thousands of relaxed operators (a 10-box pick-and-place has 2400, each place with eleven
preconditions) that loop is where a search spends most of its time. Here the fixpoint of h_add,

    cost(f) = 0 if f holds, else min over the operators r adding f of cost(r) + sum of cost(pre(r)),

is reached by Jacobi sweeps, each a weighted `bincount` (every operator's summed precondition
costs, over the preconditions false in the state only) and a `minimum.reduceat` (every false
fact's cheapest achiever). The number of sweeps is the depth of the cheapest supports, a few on
pick-and-place tasks. The fixpoint is unique, so the costs are the Dijkstra's.

The supporters are the Dijkstra's too, tie-breaks included. The Dijkstra pops facts by (cost,
index), so an operator completes at the pop of its precondition with the highest (cost, index)
(operators without preconditions come first, by number; operators of one fact's pop by number),
and the first operator to reach a fact's final cost is its supporter (a later one of equal cost
does not replace it). Among a fact's achievers at its cost, the supporter is therefore the one
that completes first: the smallest (cost of its last precondition, that precondition, operator
number). Facts the Dijkstra had not settled when it stopped (it stops once every goal fact is)
get exact values here where it kept an over-estimate; a relaxed plan never reads them.

The supporters are found when the relaxed plan asks for them (`Supporters`): a plan reads a few
dozen facts' supporters, and the sweeps need none. Used only for positive integer operator
costs (exact comparisons of summed costs); `relaxed_costs` keeps the heap for everything else.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, overload

import numpy as np

if TYPE_CHECKING:
    from afp_pddl.planning.heuristics.relaxation import RelaxedTask

INF = math.inf


def state_bits(state: int, n: int) -> np.ndarray:
    """Facts 0 .. n-1 of the bitmask `state` as a boolean array."""
    raw = np.frombuffer(state.to_bytes((n + 7) // 8, "little"), dtype=np.uint8)
    return np.unpackbits(raw, bitorder="little")[:n].astype(bool)


def _csr(rows: Sequence[Sequence[int]]) -> tuple[np.ndarray, np.ndarray]:
    """(row pointers, flat values) of a list of integer lists."""
    ptr = np.zeros(len(rows) + 1, dtype=np.intp)
    ptr[1:] = np.cumsum([len(r) for r in rows])
    flat = np.fromiter((v for r in rows for v in r), dtype=np.intp, count=int(ptr[-1]))
    return ptr, flat


def _gather(ptr: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For `rows` of a CSR structure: the flat positions of their entries (row by row), each
    entry's row, and where each row's entries start among them."""
    starts = ptr[rows]
    lens = ptr[rows + 1] - starts
    first = np.cumsum(lens) - lens
    total = int(lens.sum())
    pos = np.arange(total, dtype=np.intp) + np.repeat(starts - first, lens)
    return pos, np.repeat(rows, lens), first


class ArrayHAdd:
    """h_add costs and supporters of one `RelaxedTask` (see the module docstring)."""

    def __init__(self, rt: RelaxedTask) -> None:
        if rt.int_costs is None:
            raise ValueError("array h_add needs positive integer operator costs")
        n, n_ops = rt.n_facts, len(rt.pre)
        self.n, self.n_ops = n, n_ops
        self.pre_of_ptr, self.pre_of = _csr(rt.pre_of)   # fact -> operators it is a pre of
        achievers: list[list[int]] = [[] for _ in range(n)]
        for r, adds in enumerate(rt.add):
            for a in adds:
                achievers[a].append(r)
        self.ach_ptr, self.ach = _csr(achievers)          # fact -> operators adding it
        self.has_ach = np.diff(self.ach_ptr) > 0
        self.pre_ptr, self.pre = _csr(rt.pre)             # operator -> its preconditions
        self.with_pre = np.flatnonzero(np.diff(self.pre_ptr) > 0)
        self.with_pre_start = self.pre_ptr[self.with_pre]
        self.op_cost = np.asarray(rt.int_costs, dtype=float)

    def holds(self, state: int) -> np.ndarray:
        """The facts of `state` as a boolean array."""
        return state_bits(state, self.n)

    def costs(self, state: int) -> tuple[list[float], Supporters]:
        """(fact costs, supporters) as `relaxed_costs` gives them; the supporters are found
        when asked for (a relaxed plan reads a few dozen of them)."""
        n_ops = self.n_ops
        holds = self.holds(state)
        false = np.flatnonzero(~holds)
        pos, pre_fact, _ = _gather(self.pre_of_ptr, false)
        pre_op = self.pre_of[pos]
        open_ = false[self.has_ach[false]]
        apos, _, seg = _gather(self.ach_ptr, open_)
        ach_op = self.ach[apos]
        cost = np.where(holds, 0.0, np.inf)
        while True:
            value = np.bincount(pre_op, weights=cost[pre_fact], minlength=n_ops) + self.op_cost
            if not open_.size:
                break
            best = np.minimum.reduceat(value[ach_op], seg)
            better = best < cost[open_]
            if not better.any():
                break
            cost[open_[better]] = best[better]
        # the (cost, index) of each operator's last precondition, packed (-1: none)
        last = np.full(n_ops, -1.0)
        if self.with_pre.size:
            finite = np.where(cost < INF, cost, -1.0)[self.pre]
            last[self.with_pre] = np.maximum.reduceat(finite * (self.n + 1) + self.pre,
                                                      self.with_pre_start)
        costs = cost.tolist()
        return costs, Supporters(self, costs, value, last.tolist())


class Supporters(Sequence[int]):
    """Each fact's best supporter (-1: none, or the fact holds), found on first access: among
    the fact's achievers at its cost, the one the Dijkstra completes first (see the module
    docstring)."""

    def __init__(self, arrays: ArrayHAdd, cost: list[float], value: np.ndarray,
                 last: list[float]) -> None:
        self.arrays, self.cost, self.value, self.last = arrays, cost, value, last
        self.found: dict[int, int] = {}

    def __len__(self) -> int:
        return self.arrays.n

    @overload
    def __getitem__(self, f: int) -> int: ...

    @overload
    def __getitem__(self, f: slice) -> list[int]: ...

    def __getitem__(self, f: int | slice) -> int | list[int]:
        if isinstance(f, slice):
            return [self[i] for i in range(*f.indices(len(self)))]
        r = self.found.get(f)
        if r is None:
            r = self.found[f] = self._find(f)
        return r

    def _find(self, f: int) -> int:
        c = self.cost[f]
        if c == 0.0 or c == INF:
            return -1
        a = self.arrays
        ops = a.ach[a.ach_ptr[f]:a.ach_ptr[f + 1]]
        last = self.last
        return min(ops[self.value[ops] == c].tolist(), key=lambda r: (last[r], r))
