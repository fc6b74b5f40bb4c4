"""pyperplan's search with AFP-Net, its plans repaired by p and verified by the motion planner.

`plan_pyperplan(problem)` parses and grounds the problem's PDDL files with pyperplan (plain
STRIPS: `domains/pick-place-strips` for the pick/place domain) and runs one of its searches
(greedy best-first with h_FF by default) on a task whose successor generator drops every
successor whose step has p below a threshold (`thresholds`, lowered in turn when the search
finds no plan with what is left, down to 0, where only steps already verified infeasible are
dropped). With `feasibility_weight` w > 0 the heuristic also counts w * -log p of the step
into each node. Its plan's grasps are then chosen by p (`PlanFeasibility.repair`: same
skeleton, each pick/place pair's grasp the most probably feasible) and the plan goes to the
motion planner. A plan that fails blocks its failing step in that geometric situation (p = 0
there, so the filter drops it) and the search runs again, until a plan is feasible, the search
finds none, `max_plans` plans were verified or time runs out.

pyperplan's states are sets of fact strings; they map to the bridge's states through the
grounded task of afp_pddl (the same fluent facts), and its operators to afp_pddl's by name.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from afp_pddl.errors import InputError, Location
from afp_pddl.external import require
from afp_pddl.external.checking import PlanChecker
from afp_pddl.external.feasibility import P_FLOOR, PlanFeasibility
from afp_pddl.planning.search.engine import SearchStatus
from afp_pddl.planning.task import Operator
from afp_pddl.tamp.predictors import make_predictor
from afp_pddl.tamp.search import DEFAULT_THRESHOLDS
from afp_pddl.tamp.solve import TampProblem, TampRun
from geometry.motion import DEFAULT_BUDGET, MotionSettings


class _OutOfTime(Exception):
    """Raised inside pyperplan's search when the deadline has passed."""


class _OutOfNodes(Exception):
    """Raised inside pyperplan's search when the expansion limit is reached."""


@dataclass(frozen=True)
class PyperplanConfig:
    """Which pyperplan search and heuristic, the p thresholds, the heuristic's p weight."""

    search: str = "gbf"
    heuristic: str = "hff"
    thresholds: tuple[float, ...] = DEFAULT_THRESHOLDS
    feasibility_weight: float = 0.0
    max_plans: int = 200
    node_limit: int | None = None  # expansions over all searches


class _Translation:
    """pyperplan's fact strings and operator names to afp_pddl's states and operators."""

    def __init__(self, feas: PlanFeasibility) -> None:
        self.feas = feas
        self.index = feas.problem.task.fact_index
        self._states: dict[frozenset, int] = {}
        self._ops: dict[str, Operator] = {}

    def state(self, facts: frozenset) -> int:
        s = self._states.get(facts)
        if s is None:
            s = 0
            for f in facts:
                i = self.index.get(tuple(f.strip("()").split()))
                if i is not None:
                    s |= 1 << i
            self._states[facts] = s
        return s

    def op(self, name: str) -> Operator:
        op = self._ops.get(name)
        if op is None:
            action, *args = name.strip("()").split()
            found = self.feas.operator(action, args)
            if found is None:
                raise InputError(f"pyperplan grounded {name}, which afp_pddl's grounding of "
                                 "the same files does not have",
                                 Location(self.feas.problem.problem_path))
            op = self._ops[name] = found
        return op


class _FilteredTask:
    """A pyperplan task whose successors with p below `threshold` are dropped."""

    def __init__(self, task: Any, tr: _Translation, deadline: float | None,
                 node_limit: int | None = None) -> None:
        self._task, self.tr, self.deadline, self.node_limit = task, tr, deadline, node_limit
        self.threshold = 0.0
        self.expansions = 0
        self.name, self.facts = task.name, task.facts
        self.initial_state, self.goals, self.operators = (task.initial_state, task.goals,
                                                          task.operators)

    def goal_reached(self, state: frozenset) -> bool:
        return self._task.goal_reached(state)

    def keep(self, state: frozenset, succ: list) -> list[bool]:
        """For each successor: p reaches the threshold and the step is not blocked."""
        s, feas = self.tr.state(state), self.tr.feas
        ops = [self.tr.op(op.name) for op, _ in succ]
        return [p >= self.threshold and not feas.is_blocked(s, op)
                for op, p in zip(ops, feas.predict(s, ops), strict=True)]

    def get_successor_states(self, state: frozenset) -> list:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise _OutOfTime
        if self.node_limit is not None and self.expansions >= self.node_limit:
            raise _OutOfNodes
        self.expansions += 1
        succ = self._task.get_successor_states(state)
        if not succ:
            return succ
        return [pair for pair, ok in zip(succ, self.keep(state, succ), strict=True) if ok]


class _FeasibilityHeuristic:
    """pyperplan's heuristic plus w * -log p of the step that made the node."""

    def __init__(self, base: Any, task: _FilteredTask, weight: float) -> None:
        self.base, self.task, self.weight = base, task, weight

    def __call__(self, node: Any) -> float:
        h = self.base(node)
        if node.parent is None or self.weight == 0.0 or h == float("inf"):
            return h
        tr = self.task.tr
        p = tr.feas.predict(tr.state(node.parent.state), [tr.op(node.action.name)])[0]
        return h + self.weight * -math.log(max(p, P_FLOOR))


def plan_pyperplan(tp: TampProblem, *, predictor: str = "afpnet", model: str | None = None,
                   seed: int = 0, budget: float = DEFAULT_BUDGET, planner: str = "rrtconnect",
                   deadline: float | None = None, config: PyperplanConfig = PyperplanConfig(),
                   precheck: bool = True) -> TampRun:
    """pyperplan on `tp` with `predictor` as filter, repaired and verified (see module doc;
    `precheck`: as `PlanChecker`'s)."""
    require("pyperplan", "pyperplan")
    from pyperplan import planner as pp

    if config.search not in pp.SEARCHES or config.heuristic not in pp.HEURISTICS:
        raise InputError(f"pyperplan has no search {config.search!r} or heuristic "
                         f"{config.heuristic!r} (searches: {', '.join(pp.SEARCHES)}; "
                         f"heuristics: {', '.join(pp.HEURISTICS)})")
    task = _ground(pp, tp)
    motion = MotionSettings(seed=seed, budget=budget, planner=planner)
    pred = make_predictor(predictor, tp.bridge, motion=motion, model=model)
    feas = PlanFeasibility(tp, pred)
    checker = PlanChecker(tp, motion, precheck)
    filtered = _FilteredTask(task, _Translation(feas), deadline, config.node_limit)
    heuristic = _FeasibilityHeuristic(pp.HEURISTICS[config.heuristic](task), filtered,
                                      config.feasibility_weight)
    extra: dict = {"task_planner": "pyperplan", "pyperplan_searches": 0, "repaired_steps": 0}
    status = SearchStatus.UNSOLVABLE
    try:
        status = _loop(pp, config, filtered, heuristic, feas, checker, extra)
    except _OutOfTime:
        status = SearchStatus.TIME_LIMIT
    except _OutOfNodes:
        status = SearchStatus.NODE_LIMIT
    finally:
        checker.close()
        close = getattr(pred, "close", None)
        if close is not None:
            close()
    extra["pruned_plans"] = checker.pruned
    result = checker.result(status, time_prediction=feas.stats.time,
                            expanded_nodes=filtered.expansions)
    return TampRun(tp, predictor, seed, result, extra)


def _ground(pp: Any, tp: TampProblem) -> Any:
    """pyperplan's grounded task of `tp`'s files (its parse errors as InputErrors)."""
    try:
        return pp._ground(pp._parse(tp.domain_path, tp.problem_path))
    except (SystemExit, Exception) as exc:  # pyperplan's parser exits or raises on bad input
        raise InputError(f"pyperplan cannot read this domain or problem ({exc or 'parse error'});"
                         " it reads plain STRIPS with types, as domains/pick-place-strips "
                         "is written", Location(tp.domain_path)) from None


def _loop(pp: Any, config: PyperplanConfig, filtered: _FilteredTask, heuristic: Any,
          feas: PlanFeasibility, checker: PlanChecker, extra: dict) -> SearchStatus:
    """Search, repair, verify, block the failing step, search again (see module doc)."""
    search = pp.SEARCHES[config.search]
    levels = list(config.thresholds)
    while levels:
        filtered.threshold = levels[0]
        extra["pyperplan_searches"] += 1
        found = search(filtered) if config.search in ("bfs", "ids", "sat") \
            else search(filtered, heuristic)
        if found is None:
            levels.pop(0)  # nothing left at this threshold: admit lower p
            continue
        raw = [filtered.tr.op(op.name) for op in found]
        plan = feas.repair(raw)
        extra["repaired_steps"] += sum(a is not b for a, b in zip(raw, plan, strict=True))
        verdict = checker.check(plan)
        if verdict is not None and verdict.ok:
            return SearchStatus.SOLVED
        if verdict is not None:
            k = verdict.failed_index if verdict.failed_index is not None else len(plan) - 1
            feas.block(feas.states(plan)[k], plan[k])
        if checker.stats.infeasible_task_plans >= config.max_plans:
            return SearchStatus.NODE_LIMIT
        if verdict is None and not _blocks_new(feas, plan):
            levels.pop(0)  # the same plan again: nothing new at this threshold
    return SearchStatus.UNSOLVABLE


def _blocks_new(feas: PlanFeasibility, plan: Sequence[Operator]) -> bool:
    """Block the first step of an already-checked plan that is not blocked yet."""
    for s, op in zip(feas.states(plan), plan, strict=True):
        if not feas.is_blocked(s, op):
            feas.block(s, op)
            return True
    return False
