"""The TAMP search: the paper's Algorithms 1 and 2, a best-first search with backtracking.

Each node is a symbolic state reached by one action sequence. Its priority is

    (w_depth * depth + w_goal * h(state) + w * risk,  -p,  -depth,  random)

smallest first: the cost of the paper, ties broken by the highest predicted feasibility p of the
action that produced the node (predicted in one batch for all children of a node, Algorithm 2),
then by the deeper node (among equally good options the search keeps going down one plan
instead of widening: with the `none` predictor this keeps it from a breadth-first crawl), then
by a seeded random draw (a reproducible exploration order for the baseline). `depth_ties`
swaps the two tie-breaks: the deeper node first, p among nodes of equal depth.

h is the goal distance `TampConfig.heuristic` (`afp_pddl.tamp.goal_distance`): "goals", the
number of unsatisfied goal atoms, or "ff", the length of a delete-relaxed plan on the task with
its negative preconditions compiled (it counts blockers and sees a pick of a misplaced box as
progress). With "goals", w_depth = 1 and w_goal = 3: moving one box to its goal takes two steps
(pick, place), so a goal-directed pick/place pair lowers the cost by 1, a pick alone raises it
by 1 and a detour (placing elsewhere) by 2. The pick raises the cost as much as a detour's pick
does, so the search reaches the goal-directed places only after every node of the pick's cost,
however unrelated: with p deciding among them, a plateau. With "ff" each step towards the goal
lowers h by one, so with w_goal = 2 each goal-directed step lowers the cost by 1 (a weighted
A*, f = g + 2 h), a step that h sees as no progress (the first move of a swap cycle) raises it
by 1 and a step away (picking a box that is home) by 3.

At a goal node the whole plan goes to the verifier. If it fails at step k, the node reached by
step k and all its descendants leave the queue (Algorithm 1, line 12), and the search goes on.

Thresholds (`TampConfig.thresholds`, `DEFAULT_THRESHOLDS` with a predictor): the search first
admits only actions with p >= tau_0; the children below the threshold are deferred, not
dropped. When the admitted space is exhausted (every plan in it verified infeasible, or no goal
reachable in it), the threshold drops to the next level and the deferred children whose p
reaches it join the queue, down to tau = 0, where every action is admitted. So the search
first looks for a plan among actions the predictor believes in, and a low p only delays an
action: the search stays complete. This acts on the predictor where a cost term cannot: the
cost rewards diving to the goal, so a doomed place one step after a pick (the grasp is chosen at
the pick, the doom shows at the place) is always tried before a same-length plan that picks
with another grasp, however low its p. With the `none` predictor (p = 1) thresholds change
nothing; with the oracle (p in {0, 1}) they give the checked-feasible actions first. A level
also gives way once it has expanded `LEVEL_EXPANSIONS` nodes, or `level_per_step` per step of
the initial state's goal distance, or as many as all levels before it, whichever is most,
since it began or last reached a goal: a level whose few goals were rejected early would
otherwise exhaust its whole space before the next one opens.

With `level_rejections` m (0, off, by default) a level also gives way once m plans have been
rejected since it began: a rejection is the predictor's mistake (it believed every step of the
plan up to the failing one), so a predictor that is wrong on this problem gets m plans per level
and no more before the search admits what it disbelieves. `last_level_prediction` False: the
children made once the last level (tau = 0) is open are queued with p = 1 instead of predicted
(the failure memory still lowers its suspects), since from there p only breaks ties.

Local levels (`TampConfig.local_levels`): a rejected plan is evidence against the predictor
at the node its failing step was taken from (the step it believed in failed), so that node's
own threshold drops one level below the search's, and its deferred children that reach the
new threshold, at no more than the failed child's cost, and are other ways to take the failed
step (the same action with one argument changed: another grasp type of the same pick, another
pose for the same place) join the queue at once. They still sort behind the believed children
of equal cost. Only a failure that another grasp could avoid lowers a level: none where an arm
link met something (`Collision.arm`), since the arm must be there to reach the pose at all,
and its other grasp types and poses mostly fail the same way. This reaches a false negative of the
predictor (the one grasp that works, predicted infeasible) where the search met it, without
waiting for the search-wide level to fall. A node's own threshold stops at the last level above
0: the last level admits what the predictor calls all but impossible and what the failure
memory has seen fail, and a local drop into it would verify those again and again where plans
keep failing; they wait for the search-wide level.

`feasibility_weight` w (0 by default) adds w * -log(max(p, P_FLOOR)) per action to the cost:
the cost is then the plan's length and goal distance plus w times -log of the plan's predicted
probability of being feasible (the actions taken as independent). `last_level_weight` (0 by
default: off) sets that weight from the last threshold level on, where every action is admitted
and p would otherwise only break ties: the keys of everything queued are computed again with
it when the level opens.

Lazy prediction (`TampConfig.lazy`, the planner's default with AFP-Net): an expansion queues
its children in groups of equal cost, unpredicted, each group keyed before every node of that
cost (p <= 1); when the queue reaches a group, its children are predicted in one batch and
queued or deferred as an eager expansion would have done. p only orders nodes of equal cost, so
the search predicts a group just before it needs to compare the group's p with anything, and
the children of a cost the search never reaches (the detours behind a goal-directed place, the
picks of a box already at its goal) are never predicted. The order of the expansions is that of
the eager search, except where a state is reached by two paths whose children are placed in the
other order (a state has one live node at a time).

Failures (`FailureModel`, `afp_pddl.tamp.failures`): a verified failure is evidence about
other nodes with the same step in the same geometry; the model lowers their p (never to 0),
so with thresholds they wait for the last level instead of being verified again. A failure
that shows the step feasible in no state (`FailureModel.impossible`: out of the arm's reach,
too wide for the grasp, or every grasp it could use without IK or with the hand in the fixed
scene) drops the operator: no node takes it again and the goal distance forgets it, so a
problem whose goal needed it ends with "no plan" as soon as the relaxation of what is left
cannot reach the goal. A place shown so infeasible after a pick at some pose (its held grasp
comes from there) is cut after such picks only (`FailureModel.impossible_after`): no node
reached by such a pick takes it.

Dead ends: a child from which even the relaxation cannot reach the goal (h = inf: the state
has lost a fact that no remaining operator gives back) is not queued; no plan runs through it.

Why not a pure tree search: the tree of all action sequences is infinite (pick and place the
same box forever) and, even without cycles, exponential, so a problem whose plans are all
infeasible would never end. Here each symbolic state has one live node at a time; another path
reaching a state that already has a live node waits beside it instead of being expanded. When
a pruning removes the live node of a state, the best waiting path to that state (among those
the threshold admits) takes its place (a new node, so geometrically a new situation). Every
(parent node, action) pair becomes a node at most once, so the search is finite, and it is
complete over the symbolic states: every state that no verified failure of its own prefix cuts
off is reached, by one path at least.

Sampling rounds (`TampConfig.rounds`, `afp_pddl.tamp.sampling_rounds`): `plan_tamp` runs this
search again with new draws before it says "no plan" while a rejection is unproven.

What a run reports (the verifier's `Verdict`, `TampStats`, `TampResult`) is defined in
`afp_pddl.tamp.search_result`.

This loop is separate from `afp_pddl.planning.search.engine.BestFirstSearch` because it needs
pruning with re-admission of waiting paths, which a classical engine does not have; it shares
the task interface (`applicable`, `apply`, `is_goal`, `unsatisfied_goals`).
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import random
import time
from collections import Counter
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np

from afp_pddl.planning.search.engine import SearchStatus
from afp_pddl.planning.task import Operator, Task
from afp_pddl.tamp.goal_distance import GoalDistance, make_goal_distance
from afp_pddl.tamp.sampling_rounds import search_in_rounds
from afp_pddl.tamp.search_config import (  # noqa: F401 - re-exported: the search's settings
    DEFAULT_THRESHOLDS,
    LEVEL_EXPANSIONS,
    P_FLOOR,
    TampConfig,
)
from afp_pddl.tamp.search_nodes import PendingChildren, SearchEdge, TampNode
from afp_pddl.tamp.search_result import TampResult, TampStats, Verdict

if TYPE_CHECKING:
    from afp_pddl.tamp.predictors import FeasibilityPredictor

log = logging.getLogger(__name__)


class PlanVerifier(Protocol):
    def verify(self, plan: Sequence[Operator]) -> Verdict: ...


class FailureModel(Protocol):
    """What the search learns from verified failures (see `afp_pddl.tamp.failures`)."""

    def record(self, state: int, op: Operator, verdict: Verdict) -> None:
        """Step `op`, taken in symbolic `state`, failed as `verdict` says."""

    def adjust(self, state: int, ops: Sequence[Operator], probs: np.ndarray) -> np.ndarray:
        """`probs` of `ops` in `state`, lowered where a verified failure speaks against them."""

    def impossible(self, op: Operator) -> bool:
        """Whether the verified failures show that no state makes `op` feasible."""

    def impossible_after(self, prev: Operator | None, op: Operator) -> bool:
        """Whether they show that no state makes `op` feasible right after the step `prev`
        (a place after the pick that fixed its grasp)."""




class _Search:
    """One run of the search (see the module docstring); `run()` gives the result."""

    def __init__(self, task: Task, predictor: FeasibilityPredictor, verifier: PlanVerifier,
                 cfg: TampConfig, failures: FailureModel | None,
                 goal_distance: GoalDistance | None = None,
                 dropped: set[int] | None = None, start_level: int = 0) -> None:
        self.task, self.predictor, self.verifier = task, predictor, verifier
        self.cfg, self.failures = cfg, failures
        self.h = goal_distance or make_goal_distance(cfg.heuristic, task)
        self.rng = random.Random(cfg.seed)
        self.stats = TampStats()
        self.rejected: list[Verdict] = []
        self.failed_steps: list[Operator] = []
        self.t_start = time.perf_counter()
        limits = [x for x in (cfg.deadline, None if cfg.time_limit is None
                              else self.t_start + cfg.time_limit) if x is not None]
        self.deadline = min(limits) if limits else None
        self.heap: list = []
        self.counter = itertools.count()
        self.live: dict[int, TampNode] = {}            # state -> its live node
        self.waiting: dict[int, list[SearchEdge]] = {}      # state -> paths waiting for it
        self.deferred: list[SearchEdge] = []                # children below the threshold
        self.level = start_level   # the threshold level in force (a later round may start late)
        self.risk_weight = cfg.feasibility_weight      # cost per unit of a path's -log p
        self.level_start = 0                           # expansions when the level began
        self.level_budget = LEVEL_EXPANSIONS           # set from h(init) in `run`
        self.last_goal = 0                 # expansions when the level last reached a goal
        self.level_rejected = 0            # plans rejected since the level began
        self.found: TampNode | None = None
        self.verdict_ok: Verdict | None = None
        # operator indices that no state makes feasible (with those of earlier rounds)
        self.dropped: set[int] = set(dropped or ())
        self.dead = False                  # the goal is unreachable without them

    @property
    def tau(self) -> float:
        return self.cfg.thresholds[self.level]

    def tau_of(self, node: TampNode) -> float:
        """The threshold for the children of `node`: the search's, or the node's own if a
        rejected plan has lowered it further."""
        return self.cfg.thresholds[max(self.level, node.level)]

    # -- nodes ------------------------------------------------------------------------------
    def risk_of(self, parent: TampNode | None, p: float) -> float:
        if not self.cfg.feasibility_weight and not self.cfg.last_level_weight:
            return 0.0
        base = 0.0 if parent is None else parent.risk
        return base - math.log(min(1.0, max(p, P_FLOOR)))

    def cost(self, depth: int, state: int, risk: float) -> float:
        cfg = self.cfg
        return (cfg.w_depth * depth + cfg.w_goal * self.h(state)
                + self.risk_weight * risk)

    def key(self, depth: int, state: int, p: float, risk: float,
            draw: float | None = None) -> tuple:
        """The queue key (cost, -p, -depth, draw), or (cost, -depth, -p, draw) with
        `depth_ties`; `draw` None: a new seeded draw."""
        return (self.cost(depth, state, risk), *self.ties(depth, p),
                self.rng.random() if draw is None else draw)

    def ties(self, depth: int, p: float) -> tuple[float, float]:
        """The key's tie-breaks after the cost: (-p, -depth), or (-depth, -p) with
        `depth_ties`."""
        return (-depth, -p) if self.cfg.depth_ties else (-p, -depth)

    def add(self, parent: TampNode | None, op: Operator | None, state: int, p: float,
            k: tuple) -> None:
        node = TampNode(state, parent, op, 0 if parent is None else parent.depth + 1, p,
                        self.risk_of(parent, p))
        if parent is not None:
            parent.children.append(node)
        self.live[state] = node
        heapq.heappush(self.heap, (k, next(self.counter), node))
        self.stats.generated_nodes += 1

    def admit(self, edge: SearchEdge) -> None:
        """A child the threshold admits: a node, or a waiting path if its state is taken."""
        if edge.op.index in self.dropped:
            return
        succ = self.task.apply(edge.parent.state, edge.op)
        if self.live.get(succ) is not None:
            self.waiting.setdefault(succ, []).append(edge)
        else:
            self.add(edge.parent, edge.op, succ, edge.p, edge.key)

    def prune(self, node: TampNode) -> None:
        stack = [node]
        freed: list[int] = []
        while stack:
            n = stack.pop()
            if n.pruned:
                continue
            n.pruned = True
            if self.live.get(n.state) is n:
                del self.live[n.state]
                freed.append(n.state)
            stack.extend(n.children)
        for state in freed:  # the best admitted waiting path to a freed state takes its place
            queue = [w for w in self.waiting.pop(state, ()) if not w.parent.pruned]
            self.readmit_waiting(state, queue)

    def readmit_waiting(self, state: int, queue: list[SearchEdge]) -> None:
        admitted = [w for w in queue if w.p >= self.tau_of(w.parent)]
        self.deferred.extend(w for w in queue if w.p < self.tau_of(w.parent))
        if not admitted:
            return
        admitted.sort(key=lambda w: w.key)
        best = admitted.pop(0)
        if admitted:
            self.waiting[state] = admitted
        self.add(best.parent, best.op, state, best.p, best.key)

    def expand(self, node: TampNode) -> None:
        node.expanded = True
        self.stats.expanded_nodes += 1
        ops, succs = [], []
        for op in self.task.applicable(node.state):
            if op.index in self.dropped or self.cut_after(node, op):
                continue
            succ = self.task.apply(node.state, op)
            if math.isinf(self.h(succ)):  # a dead end: no plan runs through it
                continue
            ops.append(op)
            succs.append(succ)
        if not ops:
            return
        draws = [self.rng.random() for _ in ops]
        if not self.cfg.lazy:
            self.place_children(node, ops, succs, draws)
            return
        groups: dict[float, PendingChildren] = {}
        depth = node.depth + 1
        for op, succ, draw in zip(ops, succs, draws, strict=True):
            g = groups.setdefault(self.cost(depth, succ, self.risk_of(node, 1.0)),
                                  PendingChildren(node))
            g.ops.append(op)
            g.succs.append(succ)
            g.draws.append(draw)
        for cost, g in groups.items():
            # before every child of the group (p <= 1, draws >= 0): popped in time to order them
            heapq.heappush(self.heap, ((cost, *self.ties(depth, 1.0), -1.0),
                                       next(self.counter), g))

    def place_children(self, node: TampNode, ops: list[Operator], succs: list[int],
                       draws: list[float]) -> None:
        """Predict p for children of `node` (one batch) and queue or defer each."""
        if self.dropped or self.failures is not None:  # dropped since the group was queued
            kept = [i for i, op in enumerate(ops)
                    if op.index not in self.dropped and not self.cut_after(node, op)]
            if not kept:
                return
            if len(kept) < len(ops):
                ops = [ops[i] for i in kept]
                succs = [succs[i] for i in kept]
                draws = [draws[i] for i in kept]
        t0 = time.perf_counter()
        last = len(self.cfg.thresholds) > 1 and self.level == len(self.cfg.thresholds) - 1
        if last and not self.cfg.last_level_prediction:
            probs = np.ones(len(ops))  # the last level admits all: p would only break ties
        else:
            probs = self.predictor.predict(node.state, ops)
            self.stats.predictions += len(ops)
        if self.failures is not None:
            probs = self.failures.adjust(node.state, ops, probs)
        self.stats.time_prediction += time.perf_counter() - t0
        for op, succ, draw, p in zip(ops, succs, draws, probs, strict=True):
            k = self.key(node.depth + 1, succ, float(p), self.risk_of(node, float(p)), draw)
            edge = SearchEdge(k, node, op, float(p))
            if edge.p < self.tau_of(node):
                self.deferred.append(edge)
                self.stats.deferred_nodes += 1
            else:
                self.admit(edge)

    def lower_threshold(self) -> bool:
        """The next threshold level, its deferred children admitted; False at the last."""
        if self.level + 1 >= len(self.cfg.thresholds):
            return False
        self.level += 1
        self.level_start = self.last_goal = self.stats.expanded_nodes
        self.level_rejected = 0
        if self.level == len(self.cfg.thresholds) - 1 and self.cfg.last_level_weight:
            self.weigh_risk(self.cfg.last_level_weight)
        keep = []
        for edge in self.deferred:
            if edge.parent.pruned:
                continue
            if edge.p >= self.tau:
                self.admit(edge)
            else:
                keep.append(edge)
        self.deferred = keep
        log.info("threshold lowered to %g after %d expansions: %d paths in the queue",
                 self.tau, self.stats.expanded_nodes, len(self.heap))
        return True

    def weigh_risk(self, weight: float) -> None:
        """From now on a path's -log p costs `weight` per unit: the keys of every queued node,
        pending group and deferred child are computed again with it (their tie-break draws
        kept), so the order stays one order."""
        self.risk_weight = weight
        heap = []
        for k, n, item in self.heap:
            if isinstance(item, PendingChildren):
                if item.parent.pruned:
                    continue
                cost = self.cost(item.parent.depth + 1, item.succs[0],
                                 self.risk_of(item.parent, 1.0))
                k = (cost, *k[1:])
            elif not item.pruned:
                k = self.key(item.depth, item.state, item.p, item.risk, k[-1])
            else:
                continue
            heap.append((k, n, item))
        heapq.heapify(heap)
        self.heap = heap
        for edge in itertools.chain(self.deferred, *self.waiting.values()):
            if not edge.parent.pruned:
                succ = self.task.apply(edge.parent.state, edge.op)
                edge.key = self.key(edge.parent.depth + 1, succ, edge.p,
                                    self.risk_of(edge.parent, edge.p), edge.key[-1])

    # -- the loop ---------------------------------------------------------------------------
    def verify(self, node: TampNode) -> bool:
        """Verify the plan to a goal node; True if feasible, else prune and remember why."""
        plan = node.plan()
        verdict = self.verifier.verify(plan)
        st = self.stats
        st.count(verdict)
        if verdict.ok:
            self.found, self.verdict_ok = node, verdict
            log.info("task plan %d feasible (%d steps, lowest p %.3f, %d expanded)",
                     st.infeasible_task_plans + 1, len(plan),
                     min((n.p for n in node.path()[1:]), default=1.0), st.expanded_nodes)
            return True
        self.rejected.append(verdict)
        self.level_rejected += 1
        k = verdict.failed_index if verdict.failed_index is not None else len(plan) - 1
        self.failed_steps.append(plan[k])
        path = node.path()
        log.info("task plan %d infeasible at step %d %s (p %.3f, %d expanded%s): %s %s",
                 st.infeasible_task_plans, k + 1, plan[k].label, path[k + 1].p,
                 st.expanded_nodes, ", pre-check" if verdict.prechecked else "",
                 verdict.reason, verdict.detail)
        if self.failures is not None:
            t0 = time.perf_counter()  # its checks of the step alone are verification work
            self.failures.record(path[k].state, plan[k], verdict)
            st.time_motion += time.perf_counter() - t0
            if self.failures.impossible(plan[k]):
                self.drop(plan[k])
        self.prune(path[k + 1])
        arm = verdict.collision is not None and verdict.collision.arm
        if self.cfg.local_levels and not arm:
            child = path[k + 1]
            self.lower_local(path[k], self.cost(child.depth, child.state, child.risk),
                             plan[k])
        return False

    def drop(self, op: Operator) -> None:
        """No state makes `op` feasible: no node takes it from now on (those queued leave when
        popped, `dropped_step`), and the goal distance forgets it for the states it values
        from now on; if that leaves the goal unreachable from the initial state, the search is
        over (`dead`)."""
        self.dropped.add(op.index)
        self.stats.dropped_steps += 1
        forget = getattr(self.h, "drop", None)
        if forget is not None:
            self.dead = not forget(op.index)
        log.info("step %s dropped: no state makes it feasible%s", op.label,
                 "; the goal is unreachable without it" if self.dead else "")

    def cut_after(self, node: TampNode, op: Operator) -> bool:
        """Whether the failures show `op` infeasible in every state when taken from `node`,
        right after `node`'s own step (`FailureModel.impossible_after`)."""
        return self.failures is not None and self.failures.impossible_after(node.op, op)

    def dropped_step(self, node: TampNode) -> TampNode | None:
        """The first node on `node`'s path reached by a dropped operator, or by one that the
        failures show infeasible after its parent's step; None if none."""
        if not self.dropped and self.failures is None:
            return None
        path = node.path()
        return next((n for prev, n in zip(path, path[1:], strict=False) if n.op is not None
                     and (n.op.index in self.dropped or self.cut_after(prev, n.op))), None)

    def unproven_rejections(self) -> int:
        """How many rejected plans failed at a step that no failure proved infeasible (not
        dropped): what another sampling round could find feasible."""
        return sum(op.index not in self.dropped for op in self.failed_steps)

    def lower_local(self, node: TampNode, max_cost: float, failed: Operator) -> None:
        """A plan failed at a step taken from `node`, a child of cost `max_cost`: the node's own
        threshold drops one level below the search's (but not to the last level, 0), and its
        deferred children that reach it, at no more than that cost, and are variants of the
        `failed` step (`_variant`: the other ways to take it) join the queue, behind the
        believed ones of equal cost, which p still orders first."""
        level = max(self.level, node.level) + 1
        if level >= len(self.cfg.thresholds) - 1:  # the last level (0) stays the search's
            return
        node.level = level
        tau, keep = self.cfg.thresholds[level], []
        for edge in self.deferred:
            if (edge.parent is node and edge.p >= tau and edge.key[0] <= max_cost + 1e-9
                    and _variant(edge.op, failed)):
                self.admit(edge)
            else:
                keep.append(edge)
        self.deferred = keep

    def level_spent(self) -> bool:
        """The current level has expanded its share since it began or last reached a goal."""
        if (not self.deferred
                or self.level + 1 >= len(self.cfg.thresholds)):
            return False
        if self.cfg.level_rejections and self.level_rejected >= self.cfg.level_rejections:
            return True
        done = self.stats.expanded_nodes - self.last_goal
        return done >= max(self.level_budget, self.level_start)

    def defer_if_suspect(self, node: TampNode) -> bool:
        """Send the popped `node` back among the deferred children if a failure verified since
        it was queued speaks against its action (for a goal node, against any step on its
        path: the first such step goes back, with its subtree); True if it did."""
        if self.failures is None:
            return False
        path = node.path()
        steps = range(len(path) - 1) if self.task.is_goal(node.state) else [len(path) - 2]
        for k in steps:
            child = path[k + 1]
            if k < 0 or child.op is None:
                continue
            p = float(self.failures.adjust(path[k].state, [child.op], np.array([child.p]))[0])
            if p < child.p and p < self.tau_of(path[k]):
                self.prune(child)
                key = self.key(child.depth, child.state, p, self.risk_of(path[k], p))
                self.deferred.append(SearchEdge(key, path[k], child.op, p))
                self.stats.deferred_nodes += 1
                return True
        return False

    def run(self) -> TampResult:
        task = self.task
        if len(self.cfg.thresholds) == 1 and self.cfg.last_level_weight:
            self.risk_weight = self.cfg.last_level_weight  # the one level is the last
        self.add(None, None, task.init, 1.0, self.key(0, task.init, 1.0, 0.0))
        h0 = self.h(task.init)
        if self.cfg.level_per_step > 0 and math.isfinite(h0):
            self.level_budget = max(LEVEL_EXPANSIONS, round(self.cfg.level_per_step * h0))
        log.debug("level budget %d expansions (h of the initial state %s)", self.level_budget, h0)
        status = SearchStatus.UNSOLVABLE
        while not self.dead and (self.heap or (self.deferred and self.lower_threshold())):
            if not self.heap or self.level_spent():
                if self.heap:
                    self.lower_threshold()
                continue
            node = heapq.heappop(self.heap)[2]
            if isinstance(node, PendingChildren):
                if not node.parent.pruned:
                    self.place_children(node.parent, node.ops, node.succs, node.draws)
                continue
            if node.pruned or node.expanded:
                continue
            gone = self.dropped_step(node)
            if gone is not None:
                self.prune(gone)
                continue
            if self.defer_if_suspect(node):
                continue
            if self.deadline is not None and time.perf_counter() > self.deadline:
                status = SearchStatus.TIME_LIMIT
                break
            if task.is_goal(node.state):
                self.last_goal = self.stats.expanded_nodes
                if self.verify(node):
                    status = SearchStatus.SOLVED
                    break
                continue
            if self.cfg.node_limit is not None and self.stats.expanded_nodes >= \
                    self.cfg.node_limit:
                status = SearchStatus.NODE_LIMIT
                break
            self.expand(node)
        return self.result(status)

    def result(self, status: SearchStatus) -> TampResult:
        st = self.stats
        st.time_total = time.perf_counter() - self.t_start
        st.time_search = max(st.time_total - st.time_prediction - st.time_motion, 0.0)
        st.threshold = self.tau
        st.failure_reasons = dict(Counter(str(getattr(v.reason, "value", v.reason))
                                          for v in self.rejected))
        plan = None
        if self.found is not None:
            plan = self.found.plan()
            st.plan_length = len(plan)
        return TampResult(status, plan, self.verdict_ok, st, self.rejected, self.failed_steps)


def _variant(op: Operator, failed: Operator) -> bool:
    """Whether `op` is another way to take the step `failed`: the same action with one
    argument changed (another grasp type of the same pick, another pose for the same place)."""
    return (op.name == failed.name and len(op.args) == len(failed.args)
            and sum(a != b for a, b in zip(op.args, failed.args, strict=True)) == 1)


def plan_tamp(task: Task, predictor: FeasibilityPredictor, verifier: PlanVerifier,
              config: TampConfig | None = None, *,
              failures: FailureModel | None = None,
              goal_distance: GoalDistance | None = None) -> TampResult:
    """Find a task plan that the verifier accepts (see the module docstring), in up to
    `config.rounds` sampling rounds (`afp_pddl.tamp.sampling_rounds`). `failures` learns from
    each rejected plan (None: the paper's pruning only). `goal_distance`: the
    `config.heuristic` of `task`, if already built (None: build it)."""
    cfg = config or TampConfig()
    h = goal_distance or make_goal_distance(cfg.heuristic, task)
    late = len(cfg.thresholds) - 1 if cfg.later_rounds_last_level else 0

    def new_search(one: TampConfig, dropped: set[int], later: bool) -> _Search:
        return _Search(task, predictor, verifier, one, failures, h, dropped,
                       start_level=late if later else 0)

    return search_in_rounds(cfg, verifier, new_search)
