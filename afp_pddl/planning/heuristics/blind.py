"""The blind heuristic: 0 on goal states, otherwise the cost of the cheapest operator."""

from __future__ import annotations

from afp_pddl.planning.deadline import NO_DEADLINE, Deadline
from afp_pddl.planning.task import Task


class BlindHeuristic:
    """Admissible and consistent; turns A* into uniform-cost search with a goal-aware tweak."""

    admissible = True

    def __init__(self, task: Task, deadline: Deadline = NO_DEADLINE):
        deadline.check()
        self.task = task
        self._min_cost = min((op.cost for op in task.operators), default=0)

    def __call__(self, state: int) -> float:
        return 0 if self.task.is_goal(state) else self._min_cost
