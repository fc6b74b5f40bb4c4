"""The TAMP search: the paper's Algorithms 1 and 2, a best-first search with backtracking.

Each node is a symbolic state reached by one action sequence. Its priority is

    (w_depth * depth + w_goal * unsatisfied goal atoms,  -p,  -depth,  random)

smallest first: the cost of the paper, ties broken by the highest predicted feasibility p of the
action that produced the node (predicted in one batch for all children of a node, Algorithm 2),
then by the deeper node (among equally good options the search keeps going down one plan
instead of widening: with the `none` predictor this keeps it from a breadth-first crawl), then
by a seeded random draw (a reproducible exploration order for the baseline).

Defaults w_depth = 1, w_goal = 3: moving one box to its goal takes two steps (pick, place), so
a goal-directed pick/place pair lowers the cost by 1, a pick alone raises it by 1 and a detour
(placing elsewhere) by 2. Each box brought home strictly lowers the cost, which keeps the search
going down towards a goal instead of widening over every sequence with as many detours. p still
decides among actions of equal cost, e.g. which box to pick and with which grasp.

At a goal node the whole plan goes to the verifier. If it fails at step k, the node reached by
step k and all its descendants leave the queue (Algorithm 1, line 12), and the search goes on.
Nothing is dropped because of a low p.

`feasibility_weight` w (0 by default: the paper's rule) also puts p into the cost: each action
adds w * -log(max(p, P_FLOOR)) to the cost of every node below it, so the cost is the plan's
length and goal distance plus w times -log of the plan's predicted probability of being
feasible (the actions taken as independent). Why: with p only breaking ties, a plan through an
action predicted infeasible is still tried before any feasible plan that needs a detour,
because the detour costs more. P_FLOOR bounds the penalty of one action (6.9 w), so nothing is
dropped and the search stays complete.

CLASSIFIER_FEASIBILITY_WEIGHT = 0.1 is what the planner uses with AFP-Net
(`afp_pddl.tamp.solve.solve`): large enough that a plan through an action predicted infeasible
waits behind a short detour, small enough that the search does not widen over every cheaper
partial plan first. The weight is not used with the oracle: its p in {0, 1} is a verdict, not a
probability, and any positive weight turns a 0 into the largest penalty, which makes its search
wide. With the `none` predictor (p = 1) w changes nothing.

Why not a pure tree search: the tree of all action sequences is infinite (pick and place the
same box forever) and, even without cycles, exponential, so a problem whose plans are all
infeasible would never end. Here each symbolic state has one live node at a time; another path
reaching a state that already has a live node waits beside it instead of being expanded. When
a pruning removes the live node of a state, the best waiting path to that state takes its place
(a new node, so geometrically a new situation). Every (parent node, action) pair becomes a node
at most once, so the search is finite, and it is complete: every action sequence that is not
cut by a verified failure of its own prefix stays reachable.

With `remember_failures` (off by default, to match the paper), a failed step also marks its
(geometric configuration, action) pair as infeasible everywhere: the Markov assumption that an
action's feasibility depends on where the boxes are and not on how they got there. It saves
task plans that would fail at the same step again.

This loop is separate from `afp_pddl.planning.search.engine.BestFirstSearch` because it needs pruning
with re-admission of waiting paths, which a classical engine does not have; it shares the task
interface (`applicable`, `apply`, `is_goal`, `unsatisfied_goals`).
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import random
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Protocol

from afp_pddl.planning.search.engine import SearchStatus
from afp_pddl.planning.task import Operator, Task

if TYPE_CHECKING:
    from afp_pddl.tamp.predictors import FeasibilityPredictor
    from geometry.actions import FailureReason
    from geometry.verify import VerifyResult
    from geometry.world import Collision

log = logging.getLogger(__name__)


@dataclass
class Verdict:
    """What the verifier says about one complete task plan: feasible or not, the first
    infeasible step (its index in the task plan), why and what collided, the work it took, and
    the geometric result of every step (`result`, from the plan's first step on)."""

    ok: bool
    failed_index: int | None = None  # index into the plan of the first infeasible step
    reason: FailureReason | None = None
    detail: str = ""
    collision: Collision | None = None
    motion_calls: int = 0            # actions checked by the motion planner for this plan
    infeasible_motions: int = 0      # of which infeasible
    time: float = 0.0
    result: VerifyResult | None = None


class PlanVerifier(Protocol):
    def verify(self, plan: Sequence[Operator]) -> Verdict: ...


@dataclass
class TampConfig:
    w_depth: float = 1.0
    w_goal: float = 3.0
    seed: int = 0
    time_limit: float | None = None
    node_limit: int | None = None
    remember_failures: bool = False
    feasibility_weight: float = 0.0  # cost per unit of -log p of the plan (0: p breaks ties)

    def __post_init__(self) -> None:
        if not (self.feasibility_weight >= 0.0 and math.isfinite(self.feasibility_weight)):
            raise ValueError(f"feasibility_weight must be finite and >= 0, got "
                             f"{self.feasibility_weight!r}")


CLASSIFIER_FEASIBILITY_WEIGHT = 0.1
"""The feasibility weight for a classifier's probabilities (AFP-Net); see the module doc."""
P_FLOOR = 1e-3
"""The lowest p that the feasibility cost uses: one action costs at most -log(1e-3) = 6.9 w."""


@dataclass
class TampStats:
    """The paper's Table I columns, plus where the time went."""

    infeasible_task_plans: int = 0
    motion_planning_calls: int = 0
    infeasible_motion_plans: int = 0
    expanded_nodes: int = 0
    generated_nodes: int = 0
    plan_length: int | None = None
    time_total: float = 0.0
    time_search: float = 0.0
    time_prediction: float = 0.0
    time_motion: float = 0.0
    predictions: int = 0

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class TampResult:
    status: SearchStatus
    plan: list[Operator] | None
    verdict: Verdict | None
    stats: TampStats = field(default_factory=TampStats)
    rejected: list[Verdict] = field(default_factory=list)

    @property
    def solved(self) -> bool:
        return self.status is SearchStatus.SOLVED


@dataclass(eq=False)
class TampNode:
    """A state reached by one action sequence (the tree node of the paper)."""

    state: int
    parent: TampNode | None
    op: Operator | None
    depth: int
    p: float = 1.0
    risk: float = 0.0  # -log of the predicted probability that the path to here is feasible
    children: list[TampNode] = field(default_factory=list)
    pruned: bool = False
    expanded: bool = False

    def path(self) -> list[TampNode]:
        """Root first: `path()[k]` is the node reached by step k (the root is [0])."""
        nodes = []
        n: TampNode | None = self
        while n is not None:
            nodes.append(n)
            n = n.parent
        nodes.reverse()
        return nodes

    def plan(self) -> list[Operator]:
        return [n.op for n in self.path()[1:]]


def plan_tamp(task: Task, predictor: FeasibilityPredictor, verifier: PlanVerifier,
              config: TampConfig | None = None, *, failure_key=None) -> TampResult:
    """Find a task plan that the verifier accepts (see the module docstring).

    `failure_key(state, op)` gives the geometric identity of an action for `remember_failures`
    (the bridge's configuration of the state and the operator); by default the state itself.
    """
    cfg = config or TampConfig()
    rng = random.Random(cfg.seed)
    stats = TampStats()
    rejected: list[Verdict] = []
    t_start = time.perf_counter()
    deadline = None if cfg.time_limit is None else t_start + cfg.time_limit
    key_of = failure_key or (lambda state, op: (state, op.index))
    failed_edges: set = set()

    heap: list = []
    counter = itertools.count()
    live: dict[int, TampNode] = {}                 # state -> its live node
    waiting: dict[int, list[tuple[tuple, TampNode, Operator, float]]] = {}

    def risk_of(parent: TampNode | None, p: float) -> float:
        if not cfg.feasibility_weight:
            return 0.0
        base = 0.0 if parent is None else parent.risk
        return base - math.log(min(1.0, max(p, P_FLOOR)))

    def key(depth: int, state: int, p: float, risk: float) -> tuple:
        cost = (cfg.w_depth * depth + cfg.w_goal * task.unsatisfied_goals(state)
                + cfg.feasibility_weight * risk)
        return (cost, -p, -depth, rng.random())

    def add(parent: TampNode | None, op: Operator | None, state: int, p: float,
            k: tuple, risk: float) -> None:
        node = TampNode(state, parent, op, 0 if parent is None else parent.depth + 1, p, risk)
        if parent is not None:
            parent.children.append(node)
        live[state] = node
        heapq.heappush(heap, (k, next(counter), node))
        stats.generated_nodes += 1

    def prune(node: TampNode) -> None:
        stack = [node]
        freed: list[int] = []
        while stack:
            n = stack.pop()
            if n.pruned:
                continue
            n.pruned = True
            if live.get(n.state) is n:
                del live[n.state]
                freed.append(n.state)
            stack.extend(n.children)
        for state in freed:  # the best waiting path to a freed state takes its place
            queue = [w for w in waiting.get(state, ()) if not w[1].pruned]
            if not queue:
                waiting.pop(state, None)
                continue
            queue.sort(key=lambda w: w[0])
            k, parent, op, p = queue.pop(0)
            waiting[state] = queue
            add(parent, op, state, p, k, risk_of(parent, p))

    def expand(node: TampNode) -> None:
        node.expanded = True
        stats.expanded_nodes += 1
        ops = list(task.applicable(node.state))
        if not ops:
            return
        t0 = time.perf_counter()
        probs = predictor.predict(node.state, ops)
        stats.time_prediction += time.perf_counter() - t0
        stats.predictions += len(ops)
        for op, p in zip(ops, probs):
            if cfg.remember_failures and key_of(node.state, op) in failed_edges:
                continue
            succ = task.apply(node.state, op)
            risk = risk_of(node, float(p))
            k = key(node.depth + 1, succ, float(p), risk)
            holder = live.get(succ)
            if holder is not None:
                waiting.setdefault(succ, []).append((k, node, op, float(p)))
                continue
            add(node, op, succ, float(p), k, risk)

    add(None, None, task.init, 1.0, key(0, task.init, 1.0, 0.0), 0.0)
    status = SearchStatus.UNSOLVABLE
    found: TampNode | None = None
    verdict_ok: Verdict | None = None
    while heap:
        node = heapq.heappop(heap)[2]
        if node.pruned or node.expanded:
            continue
        if task.is_goal(node.state):
            plan = node.plan()
            verdict = verifier.verify(plan)
            stats.time_motion += verdict.time
            stats.motion_planning_calls += verdict.motion_calls
            stats.infeasible_motion_plans += verdict.infeasible_motions
            if verdict.ok:
                found, verdict_ok, status = node, verdict, SearchStatus.SOLVED
                break
            stats.infeasible_task_plans += 1
            rejected.append(verdict)
            k = verdict.failed_index if verdict.failed_index is not None else len(plan) - 1
            path = node.path()
            log.info("task plan %d infeasible at step %d %s (p %.3f): %s %s",
                     stats.infeasible_task_plans, k + 1, plan[k].label, path[k + 1].p,
                     verdict.reason, verdict.detail)
            if cfg.remember_failures:
                failed_edges.add(key_of(path[k].state, plan[k]))
            prune(path[k + 1])
            continue
        if deadline is not None and time.perf_counter() > deadline:
            status = SearchStatus.TIME_LIMIT
            break
        if cfg.node_limit is not None and stats.expanded_nodes >= cfg.node_limit:
            status = SearchStatus.NODE_LIMIT
            break
        expand(node)

    stats.time_total = time.perf_counter() - t_start
    stats.time_search = max(stats.time_total - stats.time_prediction - stats.time_motion, 0.0)
    if found is None:
        return TampResult(status, None, None, stats, rejected)
    plan = found.plan()
    stats.plan_length = len(plan)
    return TampResult(status, plan, verdict_ok, stats, rejected)
