"""Greedy best-first search, eager or lazy, optionally with preferred operators (dual queue)."""

from __future__ import annotations

import math
from collections.abc import Callable

from afp_pddl.planning.search.engine import BestFirstSearch, Node, SearchResult
from afp_pddl.planning.task import Task


def gbfs(task: Task, heuristic: Callable[[int], float], *, preferred: bool = False,
         lazy: bool = False, node_limit: int | None = None, time_limit: float | None = None
         ) -> SearchResult:
    """GBFS with duplicate detection (no re-opening) and goal test on generation.

    With ``preferred=True`` the heuristic must have ``evaluate(state) -> (h, helpful_ops)``;
    nodes reached by a helpful operator also go into a second open list, popped alternately.
    With ``lazy=True`` a node enters the open list with its parent's h and is evaluated only
    when popped (far fewer evaluations when the branching factor is high); among siblings the
    preferred ones come first.
    """
    if preferred and not hasattr(heuristic, "evaluate"):
        raise ValueError(f"{type(heuristic).__name__} has no preferred operators")

    def evaluate(node: Node) -> bool:
        if preferred:
            h, helpful = heuristic.evaluate(node.state)  # type: ignore[attr-defined]
            node.helpful = helpful
        else:
            h = heuristic(node.state)
        node.h = h
        return h != math.inf

    if lazy:
        def priority(node: Node):
            parent_h = node.parent.h if node.parent is not None else 0
            return (parent_h, not node.preferred)
    else:
        def priority(node: Node):
            if not evaluate(node):
                return None
            return (node.h, node.g)

    return BestFirstSearch(task, priority, duplicate_detection=True, node_limit=node_limit,
                           time_limit=time_limit, goal_on_generation=True,
                           preferred_queue=preferred, reopen=False,
                           evaluate_on_pop=evaluate if lazy else None).run()
