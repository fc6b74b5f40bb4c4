"""What a TAMP search reports: the verifier's verdict on one task plan (`Verdict`), the run's
statistics (`TampStats`: the paper's Table I columns, where the time went, why plans failed)
and its result (`TampResult`). `afp_pddl.tamp.search` produces them; the verifier, the
external planners' runs and the command line read them."""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING

from afp_pddl.planning.search.engine import SearchStatus
from afp_pddl.planning.task import Operator

if TYPE_CHECKING:
    from geometry.actions import FailureReason
    from geometry.verify import VerifyResult
    from geometry.world import Collision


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
    blocked: tuple[Collision, ...] = ()  # the failing step's blocked arm configurations
    motion_calls: int = 0            # actions checked by the motion planner for this plan
    infeasible_motions: int = 0      # of which infeasible
    time: float = 0.0
    result: VerifyResult | None = None
    local_checks: int = 0            # steps whose local parts the pre-check checked
    prechecked: bool = False         # rejected by the pre-check, before any motion planning


@dataclass
class TampStats:
    """The paper's Table I columns, plus where the time went and why plans failed."""

    infeasible_task_plans: int = 0
    prechecked_task_plans: int = 0   # of which rejected by the pre-check, no motion planned
    local_checks: int = 0            # steps checked by the pre-check (local parts only)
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
    deferred_nodes: int = 0          # children held back by a threshold (at some level)
    threshold: float = 0.0           # the threshold in force when the search ended
    screened_steps: int = 0          # operators dropped before the search (`tamp.screen`)
    dropped_steps: int = 0           # dropped during it: no state makes them feasible
    time_screen: float = 0.0         # the screen's seconds (in time_total)
    failure_reasons: dict[str, int] = field(default_factory=dict)  # of the rejected plans
    rounds: int = 1                  # sampling rounds the search ran (`TampConfig.rounds`)

    def count(self, verdict: Verdict) -> None:
        """Add one verified plan's work to the counts (and a rejection, if it was one)."""
        self.time_motion += verdict.time
        self.motion_planning_calls += verdict.motion_calls
        self.infeasible_motion_plans += verdict.infeasible_motions
        self.local_checks += verdict.local_checks
        if not verdict.ok:
            self.infeasible_task_plans += 1
            self.prechecked_task_plans += int(verdict.prechecked)

    def as_dict(self) -> dict:
        return asdict(self)

    def then(self, later: TampStats) -> TampStats:
        """These statistics followed by those of a `later` sampling round of the same run:
        counts, times and reasons summed; the plan length and the threshold are the later's,
        the screen's figures (counted once, before the first round) these."""
        out = TampStats()
        for f in fields(TampStats):
            a, b = getattr(self, f.name), getattr(later, f.name)
            if f.name in _LATER:
                value = b
            elif f.name in _ONCE:
                value = a
            elif f.name == "failure_reasons":
                value = dict(Counter(a) + Counter(b))
            else:
                value = a + b
            setattr(out, f.name, value)
        return out


_LATER = ("plan_length", "threshold")
_ONCE = ("screened_steps", "time_screen")


@dataclass
class TampResult:
    status: SearchStatus
    plan: list[Operator] | None
    verdict: Verdict | None
    stats: TampStats = field(default_factory=TampStats)
    rejected: list[Verdict] = field(default_factory=list)
    failed_steps: list[Operator] = field(default_factory=list)  # the failing op of each rejected

    @property
    def solved(self) -> bool:
        return self.status is SearchStatus.SOLVED

    def then(self, later: TampResult) -> TampResult:
        """This result followed by a `later` sampling round's: the later's status, plan and
        verdict, both rounds' rejected plans and statistics."""
        return TampResult(later.status, later.plan, later.verdict,
                          self.stats.then(later.stats), self.rejected + later.rejected,
                          self.failed_steps + later.failed_steps)
