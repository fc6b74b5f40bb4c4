"""Verifying the task plans of an external planner, and the run that comes out of it.

`PlanChecker` sends candidate plans to the geometric verifier (one PyBullet world, verified
prefixes reused, the local parts of a plan checked before its motions: as in the TAMP search),
keeps every rejected plan's verdict and failing step,
and remembers each failing prefix: a later candidate that starts with the same steps up to and
including a step that failed is pruned without a motion plan, as the TAMP search prunes the
subtree under a failed node. `result` gives the `TampResult` (status, plan, verdict, the
paper's Table I columns, the time split) that `afp_pddl.tamp.solve.TampRun` prints, so an
external planner's run reads like one of the TAMP search.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

from afp_pddl.planning.search.engine import SearchStatus
from afp_pddl.planning.task import Operator
from afp_pddl.tamp.search_result import TampResult, TampStats, Verdict
from afp_pddl.tamp.solve import TampProblem
from afp_pddl.tamp.verifier import GeometricVerifier
from geometry.motion import MotionSettings


@dataclass
class PlanChecker:
    """Verifies candidate plans and keeps the record (see the module docstring)."""

    problem: TampProblem
    motion: MotionSettings
    precheck: bool = True
    """The verifier checks the local parts of a plan's steps before any motion
    (`afp_pddl.tamp.verifier`)."""
    stats: TampStats = field(default_factory=TampStats)
    rejected: list[Verdict] = field(default_factory=list)
    failed_steps: list[Operator] = field(default_factory=list)
    pruned: int = 0

    def __post_init__(self) -> None:
        self._verifier = GeometricVerifier(self.problem.bridge, self.motion,
                                           precheck=self.precheck)
        self._failed_prefixes: set[tuple[int, ...]] = set()
        self._seen: set[tuple[int, ...]] = set()
        self.started = time.perf_counter()
        self.found: tuple[list[Operator], Verdict] | None = None

    def close(self) -> None:
        self._verifier.close()

    def seen(self, plan: Sequence[Operator]) -> bool:
        """True if `plan` was checked (verified or pruned) before."""
        return tuple(op.index for op in plan) in self._seen

    def doomed(self, plan: Sequence[Operator]) -> bool:
        """True if `plan` starts with a prefix whose last step was verified infeasible."""
        key = tuple(op.index for op in plan)
        return any(key[:n] in self._failed_prefixes for n in range(1, len(key) + 1))

    def check(self, plan: Sequence[Operator]) -> Verdict | None:
        """Verify `plan` (None: pruned by a failed prefix, or checked before)."""
        key = tuple(op.index for op in plan)
        if key in self._seen:
            return None
        self._seen.add(key)
        if self.doomed(plan):
            self.pruned += 1
            return None
        verdict = self._verifier.verify(plan)
        self.stats.count(verdict)
        if verdict.ok:
            self.found = (list(plan), verdict)
            return verdict
        k = verdict.failed_index if verdict.failed_index is not None else len(plan) - 1
        self.rejected.append(verdict)
        self.failed_steps.append(plan[k])
        self._failed_prefixes.add(key[: k + 1])
        return verdict

    def result(self, status: SearchStatus, *, time_prediction: float,
               expanded_nodes: int = 0) -> TampResult:
        """The run so far as a `TampResult`; search time is what prediction and motion
        planning leave of the total (the external planner's own time included)."""
        st = self.stats
        st.time_total = time.perf_counter() - self.started
        st.time_prediction = time_prediction
        st.time_search = max(st.time_total - st.time_prediction - st.time_motion, 0.0)
        st.expanded_nodes = expanded_nodes
        st.failure_reasons = dict(Counter(str(getattr(v.reason, "value", v.reason))
                                          for v in self.rejected))
        plan, verdict = (self.found if self.found is not None else (None, None))
        if plan is not None:
            status = SearchStatus.SOLVED
            st.plan_length = len(plan)
        return TampResult(status, plan, verdict, st, list(self.rejected),
                          list(self.failed_steps))
