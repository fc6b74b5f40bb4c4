"""A* search: priority (g + h, h), so among equal f the node closer to the goal goes first."""

from __future__ import annotations

import math
from collections.abc import Callable

from afp_pddl.planning.search.engine import BestFirstSearch, Node, SearchResult
from afp_pddl.planning.task import Task


def astar(task: Task, heuristic: Callable[[int], float], *, node_limit: int | None = None,
          time_limit: float | None = None) -> SearchResult:
    """A* with duplicate detection and re-opening; cost-optimal with an admissible heuristic."""

    def priority(node: Node):
        h = heuristic(node.state)
        if h == math.inf:
            return None
        node.h = h
        return (node.g + h, h)

    return BestFirstSearch(task, priority, duplicate_detection=True, node_limit=node_limit,
                           time_limit=time_limit).run()
