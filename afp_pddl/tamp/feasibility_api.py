"""The feasibility bridge for other planners: predict, score, rank, repair and verify at the
level of PDDL text.

    from afp_pddl import FeasibilityBridge
    with FeasibilityBridge.open("domains/pick-place/domain.pddl",
                                "domains/pick-place/reorder-2.pddl") as fb:
        s = fb.state_from_atoms(["(handempty)", "(at red a-low-1)", "(at green a-up-1)"])
        fb.predict(s, ["(pick red top-x a-low-1)", "(pick red front a-low-1)"])   # [p, p]
        plan = ["(pick red top-x a-low-1)", "(place red top-x b-up-1)"]
        fb.score(plan).log_p, fb.repair(plan).plan, fb.verify(plan, seed=0).feasible

A `FeasibilityBridge` is opened from a domain, a problem, the problem's scene and the domain's
binding (the same files and defaults as `afp-pddl plan`) and a predictor (`afpnet` with the
packaged weights or `model`, `oracle`, or `none`). States are the one geometric state type,
`geometry.state.BoxState`, made from PDDL atoms by `state_from_atoms` (checked: see
`afp_pddl.tamp.pddl_state`), or lists of atoms; actions and plans are PDDL text (a plan may also
be IPC plan text, or `PlanStep`s read from a plan file). Every error a caller can cause is a
`QueryError` with a `code` (`afp_pddl.tamp.query_errors.ErrorCode`) and a message that names
what was wrong; `afp-pddl serve` answers the same calls over JSON lines.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Self

from afp_pddl.tamp.pddl_state import PddlReader, plan_facts
from afp_pddl.tamp.plan_repair import Repair, repair_plan
from afp_pddl.tamp.plan_scoring import (
    DEFAULT_THRESHOLD,
    PlanScore,
    Ranking,
    rank_plans,
    replay,
    score_plan,
)
from afp_pddl.tamp.predictors import PREDICTORS, CachedPredictor, make_predictor
from afp_pddl.tamp.query_errors import ErrorCode, QueryError
from afp_pddl.tamp.solve import TampProblem, load_problem
from geometry.actions import FailureReason
from geometry.motion import DEFAULT_BUDGET, MotionSettings
from geometry.state import BoxState
from geometry.verify import VerifyResult

if TYPE_CHECKING:
    from afp_pddl.tamp.verifier import GeometricVerifier

State = BoxState | Sequence[str] | None
"""A state for `predict`: a `BoxState`, the true atoms as PDDL text, or None (the initial one)."""


@dataclass(frozen=True)
class PlanVerdict:
    """What the motion planner says about a plan (or a prefix of one)."""

    feasible: bool
    failed_step: int | None
    """Index (from 0) of the first infeasible step, or None."""
    reason: FailureReason | None
    detail: str
    collided: tuple[str, str] | None
    """The two parts that touched at the failure (robot links by URDF name, boxes, surfaces)."""
    reaches_goal: bool
    """Whether the plan reaches the goal (a prefix that does not is verified all the same)."""
    motion_calls: int
    time: float
    result: VerifyResult | None
    """Every checked step's geometric result: its trajectory and the state after it."""

    def trajectory_json(self) -> dict:
        """The joint trajectory of the feasible steps (`geometry.trajectory` JSON layout)."""
        from geometry.trajectory import to_json

        if self.result is None:
            return {}
        return to_json(self.result)


class FeasibilityBridge:
    """Predicted and verified geometric feasibility of PDDL actions and plans (module doc)."""

    def __init__(self, problem: TampProblem, predictor: str = "afpnet", *,
                 model: str | Path | None = None, motion: MotionSettings | None = None):
        """`problem` from `afp_pddl.tamp.solve.load_problem`; `predictor` one of `PREDICTORS`;
        `model` the AFP-Net checkpoint (a path or a packaged name; None: the default
        weights); `motion` the oracle's seed and OMPL budget."""
        if predictor not in PREDICTORS:
            raise QueryError(ErrorCode.BAD_REQUEST, f"unknown predictor {predictor!r}; "
                                                    f"expected one of {', '.join(PREDICTORS)}")
        self.problem = problem
        self.predictor_name = predictor
        self._reader = PddlReader(problem.bridge)
        self._predictor = CachedPredictor(
            make_predictor(predictor, problem.bridge, motion=motion,
                           model=None if model is None else str(model)), problem.bridge)
        self._verifier: GeometricVerifier | None = None

    @classmethod
    def open(cls, domain: str | Path, problem: str | Path, *, scene: str | Path | None = None,
             bridge: str | Path | None = None, predictor: str = "afpnet",
             model: str | Path | None = None) -> FeasibilityBridge:
        """Load and check the files (scene: PROBLEM.scene.yaml, bridge: bridge.yaml beside
        the domain, by default) and make the predictor."""
        return cls(load_problem(domain, problem, scene=scene, bridge=bridge), predictor,
                   model=model)

    def close(self) -> None:
        """Free the PyBullet worlds of the oracle and the verifier."""
        for obj in (self._predictor, self._verifier):
            close = getattr(obj, "close", None)
            if close is not None:
                close()
        self._verifier = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- states -----------------------------------------------------------------------------
    @property
    def initial_state(self) -> BoxState:
        """Where the problem's initial state puts each box and what the hand holds."""
        return self.problem.bridge.state(self.problem.task.init)

    def state_from_atoms(self, atoms: Sequence[str]) -> BoxState:
        """The geometric state of the true `atoms` (PDDL text); a `QueryError` for an unknown
        atom (`unknown_atom`) or atoms that describe no physical situation
        (`inconsistent_state`: a box at two poses, two boxes at one pose, a held box that
        also stands, a box that is nowhere, boxes that intersect)."""
        return self._reader.state(atoms)[1]

    # -- predictions ------------------------------------------------------------------------
    def predict(self, state: State, actions: Sequence[str], *, check: bool = True
                ) -> list[float]:
        """p of each ground action (PDDL text) in `state`, in the given order.

        With `check`, an action whose precondition is false there is a `not_applicable`
        QueryError: for atoms the whole PDDL precondition is checked, for a `BoxState` where
        the box stands and what the hand holds (see `PddlReader.operator`)."""
        if isinstance(actions, str):
            raise QueryError(ErrorCode.BAD_REQUEST,
                             "expected a list of actions as PDDL text, got one string")
        s = self._symbolic_or_geometric(state)
        ops = [self._reader.operator(a, s, check) for a in actions]
        if not ops:
            return []
        return [float(p) for p in self._predictor.predict(s, ops)]

    def score(self, plan: object, *, state: Sequence[str] | None = None,
              threshold: float = DEFAULT_THRESHOLD) -> PlanScore:
        """p of each step along the states the plan passes from `state` (atoms; None: the
        initial state), log p, the first step below `threshold`, and whether it reaches the
        goal. Every step must be applicable (`not_applicable` names the first that is not)."""
        return score_plan(self._reader, self._predictor, plan_facts(plan),
                          start=self._start(state), threshold=threshold)

    def rank(self, plans: Sequence[object], *, state: Sequence[str] | None = None,
             threshold: float = DEFAULT_THRESHOLD) -> Ranking:
        """The plans' scores and their order by log p, the most likely feasible first."""
        if isinstance(plans, str):
            raise QueryError(ErrorCode.BAD_REQUEST, "expected a list of plans, got one string")
        return rank_plans(self._reader, self._predictor, [plan_facts(p) for p in plans],
                          start=self._start(state), threshold=threshold)

    def repair(self, plan: object, *, state: Sequence[str] | None = None,
               threshold: float = DEFAULT_THRESHOLD) -> Repair:
        """The plan with the grasp of each pick/place pair chosen by p (same skeleton, the
        place with the grasp of its pick); see `afp_pddl.tamp.plan_repair`."""
        return repair_plan(self._reader, self._predictor, plan_facts(plan),
                           start=self._start(state), threshold=threshold)

    # -- verification -----------------------------------------------------------------------
    def verify(self, plan: object, *, seed: int = 0, budget: float = DEFAULT_BUDGET
               ) -> PlanVerdict:
        """Replay the plan from the initial state with the motion planner (IK, approach and
        retreat, OMPL paths, the held box attached): the first infeasible step, why, what
        collided, and the trajectory. The plan must be symbolically applicable step by step
        (`not_applicable` otherwise); it need not reach the goal. The same seed gives the same
        verdict."""
        from afp_pddl.tamp.verifier import GeometricVerifier

        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise QueryError(ErrorCode.BAD_REQUEST, f"seed must be an integer >= 0, got {seed!r}")
        if isinstance(budget, bool) or not (isinstance(budget, int | float) and budget > 0):
            raise QueryError(ErrorCode.BAD_REQUEST, f"budget must be positive, got {budget!r}")
        task = self.problem.task
        r = replay(self._reader, plan_facts(plan), task.init)
        motion = MotionSettings(seed=seed, budget=float(budget))
        if self._verifier is None:
            self._verifier = GeometricVerifier(self.problem.bridge, motion, cache=False)
        self._verifier.motion = motion
        v = self._verifier.verify(r.ops)
        return PlanVerdict(v.ok, v.failed_index, v.reason, v.detail,
                           None if v.collision is None else v.collision.names,
                           task.is_goal(r.end), v.motion_calls, v.time, v.result)

    # -- helpers ----------------------------------------------------------------------------
    def _symbolic_or_geometric(self, state: State) -> int | BoxState:
        if state is None:
            return self.problem.task.init
        if isinstance(state, BoxState):
            return state
        return self._reader.state(state)[0]

    def _start(self, state: Sequence[str] | None) -> int:
        if state is None:
            return self.problem.task.init
        if isinstance(state, BoxState):
            raise QueryError(ErrorCode.BAD_REQUEST, "a plan's start state must be given as "
                                                    "atoms (its symbolic facts matter)")
        return self._reader.state(state)[0]
