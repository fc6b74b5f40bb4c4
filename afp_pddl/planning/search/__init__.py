"""Best-first search over the compact task.

`engine.BestFirstSearch` is the generic engine (pluggable priority, optional duplicate
detection, node/time limits, lazy evaluation, a preferred-operator queue);
`astar` and `gbfs` are thin configurations of it.
"""

from afp_pddl.planning.search.astar import astar
from afp_pddl.planning.search.engine import (
           BestFirstSearch,
           Node,
           SearchResult,
           SearchStats,
           SearchStatus,
)
from afp_pddl.planning.search.gbfs import gbfs

__all__ = ["BestFirstSearch", "Node", "SearchResult", "SearchStats", "SearchStatus", "astar",
           "gbfs"]
