"""What an external task planner asks the feasibility bridge: p of steps, plans, repairs.

`PlanFeasibility` wraps one loaded TAMP problem and one predictor (none, oracle or AFP-Net) and
answers in terms of the problem's ground operators:

- `step_p(plan)`: p of each step in the state the plan has reached before it;
- `rank(plans)`: the plans ordered by their predicted probability of being feasible (the product
  of their steps' p, steps taken as independent), best first; the prediction is batched per
  state, so plans that share prefixes (a top-k planner's grasp variants) cost little more than
  one;
- `repair(plan)`: the same symbolic skeleton with each pick/place pair's grasp chosen by p (the
  pick's p times the place's p, the pair keeping one grasp, as `holding` requires);
- `blocked`: steps (in a geometric situation) that the verifier has rejected; they get p = 0, so
  a planner that filters on p does not take them there again.

Probabilities are cached per (geometric situation, operator): the same pick of the same box in
the same arrangement is predicted once however many plans contain it.

The public `afp_pddl.FeasibilityBridge` asks the same questions in PDDL text, one plan at a time;
this class works on the ground operators a planner's inner loop already has, batches a ranking's
predictions per state, and keeps the blocked steps a planner learns while it runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from afp_pddl.planning.task import Operator
from afp_pddl.tamp.predictors import FeasibilityPredictor, PredictorStats
from afp_pddl.tamp.solve import TampProblem
from geometry.grasp_types import ActionKind
from geometry.state import BoxState

P_FLOOR = 1e-9
"""The smallest p that enters a log: a plan with a step of p = 0 has log p = log(1e-9)."""


@dataclass
class PlanFeasibility:
    """Feasibility questions about plans of one problem (see the module docstring)."""

    problem: TampProblem
    predictor: FeasibilityPredictor
    stats: PredictorStats = field(default_factory=PredictorStats)
    blocked: set[tuple[BoxState, int]] = field(default_factory=set)

    def __post_init__(self) -> None:
        self._cache: dict[tuple[BoxState, int], float] = {}
        self._by_label: dict[tuple[str, tuple[str, ...]], Operator] = {}
        for op in self.problem.task.operators:
            self._by_label.setdefault((op.name, tuple(op.args)), op)

    # -- single questions --------------------------------------------------------------------
    def operator(self, name: str, args: Sequence[str]) -> Operator | None:
        """The task operator `(name args...)`, None if the problem has none."""
        return self._by_label.get((name.lower(), tuple(a.lower() for a in args)))

    def predict(self, state: int, ops: Sequence[Operator]) -> list[float]:
        """p of each of `ops` in symbolic `state` (0 for a blocked step), cached."""
        geo = self.problem.bridge.state(state)
        out: list[float | None] = []
        missing: list[int] = []
        for i, op in enumerate(ops):
            key = (geo, op.index)
            if key in self.blocked:
                out.append(0.0)
                continue
            p = self._cache.get(key)
            out.append(p)
            if p is None:
                missing.append(i)
        if missing:
            t0 = time.perf_counter()
            probs = self.predictor.predict(state, [ops[i] for i in missing])
            self.stats.time += time.perf_counter() - t0
            self.stats.calls += 1
            self.stats.queries += len(missing)
            for i, p in zip(missing, probs, strict=True):
                out[i] = self._cache[(geo, ops[i].index)] = float(p)
        return [float(p) if p is not None else 1.0 for p in out]

    def block(self, state: int, op: Operator) -> None:
        """Step `op` in `state` was verified infeasible: p = 0 there from now on."""
        self.blocked.add((self.problem.bridge.state(state), op.index))

    def is_blocked(self, state: int, op: Operator) -> bool:
        """True if `op` in `state` was verified infeasible (`block`)."""
        return (self.problem.bridge.state(state), op.index) in self.blocked

    def states(self, plan: Sequence[Operator]) -> list[int]:
        """The symbolic state before each step of `plan` (each step must be applicable)."""
        task = self.problem.task
        state, out = task.init, []
        for op in plan:
            out.append(state)
            state = task.apply(state, op)
        return out

    # -- plans ---------------------------------------------------------------------------------
    def step_p(self, plan: Sequence[Operator]) -> list[float]:
        """p of each step of `plan` in the state before it."""
        return [self.predict(s, [op])[0] for s, op in zip(self.states(plan), plan, strict=True)]

    def rank(self, plans: Sequence[Sequence[Operator]]) -> list[tuple[int, float]]:
        """(index into `plans`, log p of that plan), most probably feasible first; ties keep
        the planner's order. One predictor call per distinct state over all plans."""
        wanted: dict[int, list[Operator]] = {}
        per_plan = []
        for plan in plans:
            pairs = list(zip(self.states(plan), plan, strict=True))
            per_plan.append(pairs)
            for s, op in pairs:
                wanted.setdefault(s, []).append(op)
        for s, ops in wanted.items():
            unique = list({op.index: op for op in ops}.values())
            self.predict(s, unique)
        scores = []
        for i, pairs in enumerate(per_plan):
            log_p = sum(math.log(max(self.predict(s, [op])[0], P_FLOOR)) for s, op in pairs)
            scores.append((i, log_p))
        scores.sort(key=lambda t: -t[1])
        return scores

    def repair(self, plan: Sequence[Operator]) -> list[Operator]:
        """`plan` with the grasp of each pick (and of the place that ends its hold) chosen by
        p; the original grasp wins ties. Steps that move no box stay as they are."""
        bridge = self.problem.bridge
        out = list(plan)
        for k, op in enumerate(out):
            ab = bridge.binding.action(op.name)
            if ab is None or ab.kind is not ActionKind.PICK:
                continue
            j = self._place_of(out, k)
            best, best_p = (op, out[j] if j is not None else None), -1.0
            for grasp in bridge.binding.grasps:
                cand = self._with_grasp(out, k, j, grasp)
                if cand is None:
                    continue
                p = self._pair_p(cand, k, j)
                better = p > best_p + 1e-12 or (abs(p - best_p) <= 1e-12
                                                  and op.args[ab.grasp_arg] == grasp)
                if better:
                    best, best_p = (cand[k], cand[j] if j is not None else None), p
            out[k] = best[0]
            if j is not None and best[1] is not None:
                out[j] = best[1]
        return out

    def _place_of(self, plan: Sequence[Operator], k: int) -> int | None:
        """The index of the place that puts down what the pick at `k` takes, if any."""
        bridge = self.problem.bridge
        box = bridge.step(plan[k])
        for j in range(k + 1, len(plan)):
            ab = bridge.binding.action(plan[j].name)
            step = bridge.step(plan[j])
            if ab is not None and ab.kind is ActionKind.PICK:
                return None
            if step is not None and box is not None and step.box == box.box:
                return j
        return None

    def _with_grasp(self, plan: list[Operator], k: int, j: int | None, grasp: str
                    ) -> list[Operator] | None:
        """`plan` with grasp `grasp` at steps k and j, None if an operator is missing or the
        plan is no longer applicable."""
        cand = list(plan)
        for i in (k, j):
            if i is None:
                continue
            ab = self.problem.bridge.binding.action(plan[i].name)
            assert ab is not None
            args = list(plan[i].args)
            args[ab.grasp_arg] = grasp
            op = self.operator(plan[i].name, args)
            if op is None:
                return None
            cand[i] = op
        task = self.problem.task
        state = task.init
        for op in cand[: (j if j is not None else k) + 1]:
            if not op.is_applicable(state):
                return None
            state = task.apply(state, op)
        return cand

    def _pair_p(self, plan: list[Operator], k: int, j: int | None) -> float:
        states = self.states(plan[: (j if j is not None else k) + 1])
        p = self.predict(states[k], [plan[k]])[0]
        if j is not None:
            p *= self.predict(states[j], [plan[j]])[0]
        return p
