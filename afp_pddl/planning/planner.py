"""The classical planner in one call: parse, check, ground (relaxed reachability, then
relevance pruning), search, return a `PlanResult`.

    from afp_pddl.planning.planner import plan
    result = plan("domain.pddl", "p01.pddl", search="gbfs-ff", time_limit=60)
    if result.solved:
        print(result.plan_text())

Search configurations (`SEARCHES`): ``gbfs-ff`` (default: lazy greedy best-first search with
h_FF and preferred operators), ``gbfs-add`` (the same with h_add), ``eager-gbfs-ff``,
``eager-gbfs-add`` (eager evaluation, no preferred operators), and A* with an admissible
heuristic: ``astar-blind``, ``astar-hmax``, ``astar-lmcut``. ``optimal=True`` picks
`OPTIMAL_SEARCH` unless an A* configuration is named.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from afp_pddl.pddl import load
from afp_pddl.pddl.ast import Domain, Problem
from afp_pddl.pddl.plan_io import format_plan
from afp_pddl.planning.deadline import Deadline, TimeLimitReached
from afp_pddl.planning.grounding import (
    GroundingStats,
    collector_paused,
    ground,
    prune_irrelevant,
)
from afp_pddl.planning.heuristics import HFF, BlindHeuristic, HAdd, HMax, LMCut
from afp_pddl.planning.search import SearchResult, SearchStats, SearchStatus, astar, gbfs
from afp_pddl.planning.task import Operator, Task

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SearchConfig:
    """A named search configuration: how to run it on a task, and whether it is optimal."""

    description: str
    optimal: bool
    run: Callable[[Task, Deadline, int | None], SearchResult]
    """(task, deadline, node limit) -> result; the heuristic's set-up raises
    `TimeLimitReached` once the deadline has passed, the search returns TIME_LIMIT."""


def _astar(h) -> Callable[[Task, Deadline, int | None], SearchResult]:
    return lambda task, dl, nl: astar(task, h(task, dl), time_limit=dl.left(), node_limit=nl)


def _gbfs(h, preferred: bool, lazy: bool):
    return lambda task, dl, nl: gbfs(task, h(task, dl), preferred=preferred, lazy=lazy,
                                     time_limit=dl.left(), node_limit=nl)


SEARCHES: dict[str, SearchConfig] = {
    "gbfs-ff": SearchConfig("lazy GBFS, h_FF, preferred operators", False,
                            _gbfs(HFF, True, True)),
    "gbfs-add": SearchConfig("lazy GBFS, h_add, preferred operators", False,
                             _gbfs(HAdd, True, True)),
    "eager-gbfs-ff": SearchConfig("eager GBFS, h_FF", False, _gbfs(HFF, False, False)),
    "eager-gbfs-add": SearchConfig("eager GBFS, h_add", False, _gbfs(HAdd, False, False)),
    "astar-blind": SearchConfig("A*, blind heuristic (optimal)", True, _astar(BlindHeuristic)),
    "astar-hmax": SearchConfig("A*, h_max (optimal)", True, _astar(HMax)),
    "astar-lmcut": SearchConfig("A*, LM-cut (optimal)", True, _astar(LMCut)),
}
DEFAULT_SEARCH = "gbfs-ff"
OPTIMAL_SEARCH = "astar-lmcut"
"""What ``--optimal`` runs: LM-cut expands one to two orders of magnitude fewer nodes than
h_max; per node it costs more, so h_max wins on small symmetric tasks (gripper), LM-cut on the
rest (logistics 4-0: 0.25 s against 4.6 s)."""


@dataclass
class PlanResult:
    """Everything one planner run produced."""

    status: SearchStatus
    task: Task
    search: str
    plan: list[Operator] | None = None
    cost: float | None = None
    optimal: bool = False
    parse_time: float = 0.0
    ground_time: float = 0.0
    grounding: GroundingStats = field(default_factory=GroundingStats)
    search_stats: SearchStats = field(default_factory=SearchStats)

    @property
    def solved(self) -> bool:
        return self.status is SearchStatus.SOLVED

    def plan_text(self) -> str:
        """The plan in IPC format (empty string when there is none)."""
        if self.plan is None:
            return ""
        return format_plan(self.plan, self.cost, unit_cost=not self.task.has_costs)

    def stats_text(self) -> str:
        """Human-readable statistics (the CLI prints them on stderr)."""
        g = self.grounding
        lines = [
            f"search: {self.search} ({SEARCHES[self.search].description})",
            f"status: {self.status.value}",
            (f"task: {len(self.task.operators)} operators"
             + (f" ({g.operators} reachable, the rest irrelevant to the goal)"
                if g.operators != len(self.task.operators) else "") + f", {g.facts} facts"),
            (f"parse {self.parse_time:.3f} s, ground {self.ground_time:.3f} s, "
             f"search {self.search_stats.time:.3f} s"),
            f"search: {self.search_stats.summary()}",
        ]
        if self.solved:
            kind = "general" if self.task.has_costs else "unit"
            lines.append(f"plan: {len(self.plan or [])} steps, cost {_num(self.cost)} "
                         f"({kind} cost){', optimal' if self.optimal else ''}")
        return "\n".join(lines)


def choose_search(search: str | None, optimal: bool) -> str:
    """The configuration name to run for the CLI's ``--search``/``--optimal``."""
    if search is None:
        return OPTIMAL_SEARCH if optimal else DEFAULT_SEARCH
    if search not in SEARCHES:
        raise ValueError(f"unknown search '{search}' (known: {', '.join(SEARCHES)})")
    if optimal and not SEARCHES[search].optimal:
        raise ValueError(f"--optimal needs an optimal search, not '{search}' "
                         f"(use one of: {', '.join(k for k, v in SEARCHES.items() if v.optimal)})")
    return search


def solve_task(task: Task, search: str = DEFAULT_SEARCH, *, time_limit: float | None = None,
               node_limit: int | None = None) -> SearchResult:
    """Run one named search configuration on a grounded task (a time limit counts the
    heuristic's set-up too)."""
    try:
        return SEARCHES[search].run(task, Deadline.after(time_limit), node_limit)
    except TimeLimitReached:
        return SearchResult(SearchStatus.TIME_LIMIT)


def plan_problem(domain: Domain, problem: Problem, *, search: str | None = None,
                 optimal: bool = False, time_limit: float | None = None,
                 node_limit: int | None = None, parse_time: float = 0.0,
                 raise_time_limit: bool = False) -> PlanResult:
    """Ground and solve an already parsed (and checked) problem, the cyclic garbage
    collector paused (see `collector_paused`); the time limit (counted
    with ``parse_time`` already spent) holds in grounding, pruning and the heuristic's set-up
    too. A limit reached before the search gives status TIME_LIMIT, or with
    ``raise_time_limit`` raises `TimeLimitReached`, whose traceback still holds the partial
    work: freeing millions of partial bindings takes seconds, which a command that exits at
    its limit need not spend."""
    with collector_paused():
        return _plan_problem(domain, problem, choose_search(search, optimal), time_limit,
                             node_limit, parse_time, raise_time_limit)


def _plan_problem(domain: Domain, problem: Problem, name: str, time_limit: float | None,
                  node_limit: int | None, parse_time: float, raise_time_limit: bool
                  ) -> PlanResult:
    """`plan_problem` with the search configuration ``name`` chosen."""
    start = time.perf_counter()
    deadline = Deadline.after(None if time_limit is None else time_limit - parse_time, start)
    gstats = GroundingStats()
    try:
        task = prune_irrelevant(ground(domain, problem, gstats, deadline), deadline)
    except TimeLimitReached:
        if raise_time_limit:
            raise
        empty = Task(problem.name, (), 0, (), ())
        return PlanResult(SearchStatus.TIME_LIMIT, empty, name, parse_time=parse_time,
                          ground_time=time.perf_counter() - start, grounding=gstats)
    ground_time = time.perf_counter() - start
    result = solve_task(task, name, time_limit=deadline.left(), node_limit=node_limit)
    log.info("%s: %s", name, result.stats.summary())
    return PlanResult(result.status, task, name, result.plan, result.cost,
                      result.solved and SEARCHES[name].optimal, parse_time, ground_time,
                      gstats, result.stats)


def plan(domain_path: str | Path, problem_path: str | Path, *, search: str | None = None,
         optimal: bool = False, time_limit: float | None = None,
         node_limit: int | None = None, raise_time_limit: bool = False) -> PlanResult:
    """Parse and check both files, ground, search; raises `PDDLError` for bad input.

    A time or node limit is reported in ``result.status`` (TIME_LIMIT / NODE_LIMIT), not
    raised (unless ``raise_time_limit``, see `plan_problem`); the CLI turns TIME_LIMIT into
    exit code 3. The time limit counts parsing, grounding, pruning and the heuristic's set-up.
    """
    start = time.perf_counter()
    domain, problem = load(domain_path, problem_path)
    parse_time = time.perf_counter() - start
    return plan_problem(domain, problem, search=search, optimal=optimal, time_limit=time_limit,
                        node_limit=node_limit, parse_time=parse_time,
                        raise_time_limit=raise_time_limit)


def _num(x: float | None) -> str:
    if x is None:
        return "-"
    return str(int(x)) if float(x).is_integer() else str(x)
