"""A generic best-first search engine over `afp_pddl.planning.task.Task`.

    search = BestFirstSearch(task, priority, duplicate_detection=True,
                             node_limit=None, time_limit=None)
    result = search.run()           # SearchResult(status, plan, cost, goal_node, stats)

``priority(node) -> tuple | None`` orders the open list (smallest first; ties are broken
first-in first-out); ``None`` marks a dead end, which is dropped. It is called once per
generated node, may store values on the node (``node.h``, ``node.helpful``: operator indices
the node's heuristic prefers, ``node.data``: anything the caller wants) and may read
``node.parent``, ``node.op``, ``node.g``, ``node.depth``.

Goals
-----
The first goal node popped from the open list (or generated, with ``goal_on_generation=True``)
ends the search with status SOLVED and that node's plan.

Duplicate detection
-------------------
With ``duplicate_detection=True`` (classical planning) a state is kept only with its cheapest
known g; a cheaper path re-opens it. With False (tree search, as the TAMP search needs, where
the same symbolic state reached by different plans is geometrically different) every generated
node is kept.

Limits: ``node_limit`` (expansions) and ``time_limit`` (seconds) end the search with status
NODE_LIMIT or TIME_LIMIT instead of raising, so the caller decides (the CLI maps TIME_LIMIT to
exit code 3). An exhausted open list gives UNSOLVABLE (proved only if no dead end was dropped by
an unsafe heuristic).
"""

from __future__ import annotations

import enum
import heapq
import itertools
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from afp_pddl.planning.deadline import Deadline, TimeLimitReached
from afp_pddl.planning.task import Operator, Task

log = logging.getLogger(__name__)


class SearchStatus(enum.Enum):
    """How a search ended."""

    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIME_LIMIT = "time limit"
    NODE_LIMIT = "node limit"


@dataclass(eq=False, slots=True)
class Node:
    """A search node: a state, how it was reached, and per-node values set by the priority."""

    state: int
    parent: Node | None
    op: Operator | None
    g: float
    depth: int
    h: float | None = None
    helpful: frozenset[int] | None = None
    preferred: bool = False
    """True if ``op`` was a helpful operator of the parent (set by the engine)."""
    closed: bool = False
    """True once expanded (a node may sit in two open lists)."""
    data: Any = None

    def plan(self) -> list[Operator]:
        """The operators from the initial state to this node."""
        ops = []
        n: Node | None = self
        while n is not None and n.op is not None:
            ops.append(n.op)
            n = n.parent
        ops.reverse()
        return ops


@dataclass
class SearchStats:
    """Counters of one search run."""

    expanded: int = 0
    generated: int = 0
    evaluated: int = 0
    dead_ends: int = 0
    reopened: int = 0
    time: float = 0.0

    def summary(self) -> str:
        return (f"expanded {self.expanded}, generated {self.generated}, evaluated "
                f"{self.evaluated}, dead ends {self.dead_ends}, time {self.time:.3f} s")


@dataclass
class SearchResult:
    """The outcome of a search: status, plan (operators) and cost when solved, statistics."""

    status: SearchStatus
    plan: list[Operator] | None = None
    cost: float | None = None
    goal_node: Node | None = None
    stats: SearchStats = field(default_factory=SearchStats)

    @property
    def solved(self) -> bool:
        return self.status is SearchStatus.SOLVED


Priority = Callable[[Node], "tuple | None"]


class BestFirstSearch:
    """Generic best-first search (see module docstring for the hooks and their contracts).

    ``preferred_queue=True`` adds a second open list holding only nodes reached by a helpful
    operator of their parent (needs a priority that sets ``node.helpful``); the two lists are
    popped alternately, as Fast Downward's dual-queue GBFS does. ``reopen=False`` (with duplicate
    detection) never revisits a state seen before, even on a cheaper path (greedy search).
    ``evaluate_on_pop(node) -> bool`` makes the search lazy (deferred evaluation, as in Fast
    Downward's lazy search): the priority of a node is computed cheaply at generation (usually
    from its parent's values), the expensive evaluation runs only when the node is popped, and
    False drops the node as a dead end.
    """

    def __init__(self, task: Task, priority: Priority, *, duplicate_detection: bool = True,
                 node_limit: int | None = None, time_limit: float | None = None,
                 goal_on_generation: bool = False,
                 preferred_queue: bool = False, reopen: bool = True,
                 evaluate_on_pop: Callable[[Node], bool] | None = None):
        self.task = task
        self.priority = priority
        self.duplicate_detection = duplicate_detection
        self.node_limit = node_limit
        self.time_limit = time_limit
        self.goal_on_generation = goal_on_generation
        self.preferred_queue = preferred_queue
        self.reopen = reopen
        self.evaluate_on_pop = evaluate_on_pop
        self.stats = SearchStats()
        self._counter = itertools.count()
        self._queues: list[list] = [[]] if not preferred_queue else [[], []]
        self._best: dict[int, Node] = {}
        self._turn = 0

    # -- internals ----------------------------------------------------------------------------
    def _push(self, node: Node) -> bool:
        if self.evaluate_on_pop is None:
            self.stats.evaluated += 1
        prio = self.priority(node)
        if prio is None:
            self.stats.dead_ends += 1
            return False
        entry = (prio, next(self._counter), node)
        heapq.heappush(self._queues[0], entry)
        if self.preferred_queue and node.preferred:
            heapq.heappush(self._queues[1], entry)
        return True

    def _pop(self) -> Node | None:
        queues = self._queues
        for _ in range(len(queues)):
            q = queues[self._turn % len(queues)]
            self._turn += 1
            while q:
                node = heapq.heappop(q)[2]
                if node.closed:  # already expanded through the other open list
                    continue
                if self.duplicate_detection and self._best.get(node.state) is not node:
                    continue  # a cheaper path to this state was found later
                return node
        return None

    def _result(self, status: SearchStatus, node: Node | None, start: float) -> SearchResult:
        self.stats.time = time.perf_counter() - start
        if node is None:
            return SearchResult(status, stats=self.stats)
        plan = node.plan()
        return SearchResult(status, plan, node.g, node, self.stats)

    def run(self) -> SearchResult:
        """Search until a goal node is accepted, the open list empties or a limit is hit."""
        task = self.task
        start = time.perf_counter()
        deadline = None if self.time_limit is None else start + self.time_limit
        try:  # the successor index of a huge task takes long to build: within the limit
            task.build_successor_index(Deadline(deadline))
        except TimeLimitReached:
            return self._result(SearchStatus.TIME_LIMIT, None, start)
        root = Node(task.init, None, None, 0, 0)
        self.stats.generated += 1
        if self.duplicate_detection:
            self._best[root.state] = root
        if self.goal_on_generation and task.is_goal(root.state):
            return self._result(SearchStatus.SOLVED, root, start)
        self._push(root)
        while True:
            node = self._pop()
            if node is None:
                return self._result(SearchStatus.UNSOLVABLE, None, start)
            if not self.goal_on_generation and task.is_goal(node.state):
                return self._result(SearchStatus.SOLVED, node, start)
            if deadline is not None and time.perf_counter() > deadline:
                return self._result(SearchStatus.TIME_LIMIT, None, start)
            if self.node_limit is not None and self.stats.expanded >= self.node_limit:
                return self._result(SearchStatus.NODE_LIMIT, None, start)
            if self.evaluate_on_pop is not None:
                self.stats.evaluated += 1
                if not self.evaluate_on_pop(node):
                    self.stats.dead_ends += 1
                    node.closed = True
                    continue
            node.closed = True
            self.stats.expanded += 1
            found = self._expand(node)
            if found is not None:
                return self._result(SearchStatus.SOLVED, found, start)

    def _expand(self, node: Node) -> Node | None:
        task = self.task
        helpful = node.helpful
        best = self._best
        for op in task.applicable(node.state):
            succ = task.apply(node.state, op)
            g = node.g + op.cost
            if self.duplicate_detection:
                old = best.get(succ)
                if old is not None and (old.g <= g or not self.reopen):
                    continue
                if old is not None:
                    self.stats.reopened += 1
            child = Node(succ, node, op, g, node.depth + 1)
            if helpful is not None and op.index in helpful:
                child.preferred = True
            self.stats.generated += 1
            if self.duplicate_detection:
                best[succ] = child
            if self.goal_on_generation and task.is_goal(succ):
                return child
            self._push(child)
        return None
