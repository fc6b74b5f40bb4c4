"""The TAMP search's settings (`TampConfig`) and the constants its levels and cost use; the
search itself is `afp_pddl.tamp.search`, whose docstring says what each setting does."""

from __future__ import annotations

import math
from dataclasses import dataclass

DEFAULT_THRESHOLDS = (0.5, 0.05, 0.005, 0.0)
"""The threshold schedule for a predictor's probabilities: first the actions predicted at
least as likely feasible as not, then ten times less likely at each level, then every action."""


@dataclass
class TampConfig:
    w_depth: float = 1.0
    w_goal: float = 3.0
    seed: int = 0
    time_limit: float | None = None  # seconds from the start of the search
    deadline: float | None = None    # an absolute `time.perf_counter()` limit (the earlier wins)
    node_limit: int | None = None
    feasibility_weight: float = 0.0  # cost per unit of -log p of the plan (0: p breaks ties)
    thresholds: tuple[float, ...] = (0.0,)  # p thresholds, lowered in turn; (0.0,): the paper's
    lazy: bool = False  # predict a node's children when the queue reaches them, not at once
    heuristic: str = "goals"  # the goal distance h of the cost (`goal_distance.HEURISTICS`)
    depth_ties: bool = False  # among equal costs, the deeper node first, then the higher p
    local_levels: bool = False  # a rejected plan lowers the threshold of its failing step's node
    level_per_step: float = 0.0  # a level gets at least this many expansions per step of h(init)
    level_rejections: int = 0  # a level gives way after this many rejected plans (0: never)
    last_level_prediction: bool = True  # False: children made at the last level get p = 1
    # from the last threshold level on, this cost per unit of -log p (0: feasibility_weight)
    last_level_weight: float = 0.0
    rounds: int = 1  # sampling rounds: the search again, new draws, while plans were rejected
    # rounds after the first start at the last threshold level (every action admitted)
    later_rounds_last_level: bool = False

    def __post_init__(self) -> None:
        if not (self.feasibility_weight >= 0.0 and math.isfinite(self.feasibility_weight)):
            raise ValueError(f"feasibility_weight must be finite and >= 0, got "
                             f"{self.feasibility_weight!r}")
        if not (self.last_level_weight >= 0.0 and math.isfinite(self.last_level_weight)):
            raise ValueError(f"last_level_weight must be finite and >= 0, got "
                             f"{self.last_level_weight!r}")
        if not (isinstance(self.rounds, int) and self.rounds >= 1):
            raise ValueError(f"rounds must be an integer >= 1, got {self.rounds!r}")
        t = tuple(float(x) for x in self.thresholds)
        if (not t or t[-1] != 0.0 or any(not 0.0 <= x <= 1.0 for x in t)
                or any(a <= b for a, b in zip(t, t[1:], strict=False))):
            raise ValueError("thresholds must decrease strictly from at most 1 to a last 0, "
                             f"got {self.thresholds!r}")
        self.thresholds = t


SAMPLING_ROUNDS = 2
"""The planner's sampling rounds (`TampConfig.rounds`): a search that ends with every plan
rejected, some at steps that no failure proved infeasible, runs once more with new draws
before it says "no plan" (bench/RESULTS.md, "Session 19": on 45 random problems without a
plan found, a second round found plans for 5 of 6 runs that three rounds rescued)."""


LEVEL_EXPANSIONS = 100
"""A threshold level that has expanded this many nodes (or as many as all levels before it,
if more) since it began or last reached a goal gives way to the next: its queue stays, the next
level only admits more, so nothing is lost by moving on early. The count restarts at each goal
(a goal is progress: its verdict teaches the failure memory), and only there: a level whose
few goals were all rejected early would otherwise have to exhaust its whole space, which can be
many times the search that the next level needs. With `TampConfig.level_per_step` the share
is at least that many expansions per step of the initial state's goal distance."""

P_FLOOR = 1e-3
"""The lowest p that the feasibility cost uses: one action costs at most -log(1e-3) = 6.9 w."""
