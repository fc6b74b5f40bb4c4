"""The planner as one call: load a PDDL problem with its scene and binding, then plan.

    from afp_pddl.tamp.solve import load_problem, solve
    problem = load_problem("domains/pick-place/domain.pddl", "domains/pick-place/swap-5.pddl")
    run = solve(problem, predictor="oracle", seed=0)
    print(run.plan_text(), run.stats_table())

`load_problem` parses and checks the PDDL, grounds it, and builds the bridge from the domain's
`bridge.yaml` and the problem's `PROBLEM.scene.yaml` (or the paths given). `solve` runs the TAMP
search with a feasibility predictor and the geometric verifier; the run keeps the statistics
(the paper's Table I columns and the time split), the verified plan and its trajectory.
Also `verify_plan`: check the plan of any planner (its operators, e.g. from an IPC plan file
through `plan_operators`) symbolically, then geometrically.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from afp_pddl.pddl.ast import Domain, Problem
from afp_pddl.pddl.checks import load
from afp_pddl.planning.grounding import ground
from afp_pddl.planning.search.engine import SearchStatus
from afp_pddl.planning.task import Operator, Task
from afp_pddl.tamp.bridge import Bridge
from afp_pddl.tamp.failures import FailureMemory, explain_failure
from afp_pddl.tamp.predictors import SHARE_RADIUS, make_predictor
from afp_pddl.tamp.screen import Screen, StepScreen, screen_task
from afp_pddl.tamp.search import DEFAULT_THRESHOLDS, TampConfig, plan_tamp
from afp_pddl.tamp.search_config import SAMPLING_ROUNDS
from afp_pddl.tamp.search_result import TampResult, TampStats, Verdict
from afp_pddl.tamp.verifier import GeometricVerifier
from geometry.motion import DEFAULT_BUDGET, MotionSettings
from geometry.verify import VerifyResult


@dataclass
class TampProblem:
    domain: Domain
    problem: Problem
    task: Task
    bridge: Bridge
    domain_path: str
    problem_path: str
    load_time: float = 0.0


def load_problem(domain_path: str | Path, problem_path: str | Path, *,
                 scene: str | Path | None = None, bridge: str | Path | None = None
                 ) -> TampProblem:
    """Parse and check the domain and the problem, ground them, and build the bridge.

    `scene` defaults to PROBLEM.scene.yaml beside the problem, `bridge` to bridge.yaml beside
    the domain. Every error in the files (PDDL syntax or semantics, a bad binding, a scene
    without geometry for some box or pose, an initial state that is not collision-free) is
    an `InputError` located at `file:line:col`. The result carries the parsed files, the
    grounded task, the bridge and the time this took."""
    t0 = time.perf_counter()
    domain, problem = load(domain_path, problem_path)
    task = ground(domain, problem)
    br = Bridge.load(domain, problem, task, domain_path=domain_path, problem_path=problem_path,
                     scene_path=scene, bridge_path=bridge)
    return TampProblem(domain, problem, task, br, str(domain_path), str(problem_path),
                       time.perf_counter() - t0)


@dataclass
class TampRun:
    problem: TampProblem
    predictor: str
    seed: int
    result: TampResult
    extra: dict = field(default_factory=dict)
    search_started: float = 0.0
    """When the search began (`time.perf_counter()`), the predictor and verifier ready."""
    screen: Screen | None = None
    """What the screen dropped before the search (`afp_pddl.tamp.screen`), if it ran."""

    @property
    def solved(self) -> bool:
        return self.result.solved

    @property
    def verified(self) -> VerifyResult | None:
        """The geometric result of the verified plan (every step), None when unsolved."""
        verdict = self.result.verdict
        return verdict.result if self.solved and verdict is not None else None

    def plan_text(self) -> str:
        from afp_pddl.pddl.plan_io import format_plan
        return format_plan(self.result.plan or [])

    def stats_dict(self) -> dict:
        d = self.result.stats.as_dict()
        d.update(status=self.result.status.value, predictor=self.predictor, seed=self.seed,
                 problem=Path(self.problem.problem_path).stem, load_time=self.problem.load_time,
                 **self.extra)
        return d

    def stats_table(self) -> str:
        s = self.result.stats
        rows = [
            ("status", self.result.status.value),
            ("predictor", self.predictor),
            ("plan length", "-" if s.plan_length is None else str(s.plan_length)),
            ("steps dropped by the screen", str(s.screened_steps)),
            ("infeasible task plans", str(s.infeasible_task_plans)),
            ("  of which by the pre-check", str(s.prechecked_task_plans)),
            ("pre-checked steps", str(s.local_checks)),
            ("motion-planning calls", str(s.motion_planning_calls)),
            ("infeasible motion plans", str(s.infeasible_motion_plans)),
            ("expanded nodes", str(s.expanded_nodes)),
            ("sampling rounds", str(s.rounds)),
            ("time total (s)", f"{s.time_total:.3f}"),
            ("  screen (s)", f"{s.time_screen:.3f}"),
            ("  search (s)", f"{s.time_search:.3f}"),
            ("  prediction (s)", f"{s.time_prediction:.3f}"),
            ("  motion planning (s)", f"{s.time_motion:.3f}"),
        ]
        for k, v in self.extra.items():
            rows.append((k.replace("_", " "), str(v)))
        w = max(len(k) for k, _ in rows)
        return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)

    def explain(self) -> str:
        """Why no feasible plan was found, in one line (empty for a solved run)."""
        if self.solved:
            return ""
        if self.screen is not None and self.screen.dead:
            return ("no task plan avoids steps that no state makes feasible: "
                    + self.screen.explain(self.problem.bridge))
        return explain_failure(self.result, self.problem.bridge)

    def trajectory_json(self) -> dict:
        from geometry.trajectory import to_json
        if self.verified is None:
            raise ValueError("no verified plan")
        return to_json(self.verified)


def solve(tp: TampProblem, *, predictor: str = "none", seed: int = 0,
          time_limit: float | None = None, deadline: float | None = None,
          node_limit: int | None = None, model: str | None = None,
          budget: float = DEFAULT_BUDGET, planner: str = "rrtconnect", w_depth: float = 1.0,
          w_goal: float | None = None, feasibility_weight: float | None = None,
          thresholds: Sequence[float] | None = None, failure_memory: bool = True,
          lazy: bool | None = None, mirror: bool | None = None, heuristic: str | None = None,
          depth_ties: bool = False, local_levels: bool | None = None,
          precheck: bool = True, screen: bool = True,
          share_radius: float | None = None, level_per_step: float = 0.0,
          level_rejections: int = 0, last_level_prediction: bool | None = None,
          last_level_weight: float = 0.0, rounds: int = SAMPLING_ROUNDS,
          later_rounds_last_level: bool = False) -> TampRun:
    """Plan `tp` with the named predictor.

    `feasibility_weight` and `thresholds` None: what suits the predictor
    (`default_feasibility_weight`, `default_thresholds`). `failure_memory`: each rejected plan
    lowers p of the same step in the same geometry (`afp_pddl.tamp.failures`). `lazy`: predict
    a node's children when the queue reaches them (None: `default_lazy`). `mirror`: AFP-Net's
    mirror averaging (None: as the checkpoint recommends); `share_radius`: AFP-Net's latents are
    shared across states that differ only beyond it (`learn.predictor`; None:
    `predictors.SHARE_RADIUS`; 0: never).
    `heuristic`: the goal distance of
    the cost (`afp_pddl.tamp.goal_distance`; None: `default_heuristic`), weighted by `w_goal`
    (None: `default_goal_weight` of that heuristic); `depth_ties`: among equal costs the deeper
    node first, then the higher p; `local_levels`: a rejected plan lowers the threshold of the
    node its failing step was taken from (`TampConfig.local_levels`; None:
    `default_local_levels`); `level_rejections`: a threshold level gives way after that many
    rejected plans (0: only by its expansion budget); `last_level_prediction`: predict the
    children made at the last threshold level (None: `default_last_level_prediction`);
    `rounds`: sampling rounds (`TampConfig.rounds`: while every plan was rejected at a step
    that no failure proved infeasible, the search runs again with new draws; 1: one search);
    `later_rounds_last_level`: those rounds start at the last threshold level;
    `precheck`: the verifier checks the local parts of a plan's steps before planning any
    motion (`geometry.verify`); `screen`: drop the steps that no
    state makes feasible before the search (`afp_pddl.tamp.screen`). `deadline` is an
    absolute `time.perf_counter()` limit (a command's start-up counts), `time_limit` seconds
    from the start of the search; the earlier applies. `seed`, `budget` and `planner` make the
    one `MotionSettings` that the oracle and the verifier share."""
    if feasibility_weight is None:
        feasibility_weight = default_feasibility_weight(predictor)
    if thresholds is None:
        thresholds = default_thresholds(predictor)
    if lazy is None:
        lazy = default_lazy(predictor)
    if heuristic is None:
        heuristic = default_heuristic(predictor)
    if w_goal is None:
        w_goal = default_goal_weight(heuristic)
    if local_levels is None:
        local_levels = default_local_levels(predictor)
    if last_level_prediction is None:
        last_level_prediction = default_last_level_prediction(predictor)
    # the oracle's checks and the verifier's motion plans stop at the search's limit too
    stop = deadline
    if time_limit is not None:
        at = time.perf_counter() + time_limit
        stop = at if stop is None else min(stop, at)
    extra: dict = {"heuristic": f"{w_goal:g} * {heuristic}",
                   "feasibility_weight": feasibility_weight,
                   "thresholds": ",".join(f"{float(t):g}" for t in thresholds),
                   "local_levels": local_levels, "precheck": precheck, "screen": screen}
    if share_radius is None:
        share_radius = SHARE_RADIUS
    if predictor == "afpnet":
        extra["share_radius"] = share_radius
        extra["last_level_prediction"] = last_level_prediction
    motion = MotionSettings(seed=seed, budget=budget, planner=planner, deadline=stop)
    verifier = GeometricVerifier(tp.bridge, motion, precheck=precheck)
    pred = None
    try:
        scr = (screen_task(tp.task, tp.bridge, stop, robot=verifier.world.robot,
                           world=verifier.world) if screen
               else None)
        if scr is not None and scr.dead:  # no plan: no predictor is needed
            return screened_out(tp, predictor, seed, scr, extra)
        pred = make_predictor(predictor, tp.bridge, motion=motion, model=model, mirror=mirror,
                              share_radius=share_radius)
        cfg = TampConfig(w_depth=w_depth, w_goal=w_goal, seed=seed, time_limit=time_limit,
                         deadline=deadline, node_limit=node_limit,
                         feasibility_weight=feasibility_weight, thresholds=tuple(thresholds),
                         lazy=lazy, heuristic=heuristic, depth_ties=depth_ties,
                         local_levels=local_levels, level_per_step=level_per_step,
                         level_rejections=level_rejections,
                         last_level_prediction=last_level_prediction,
                         last_level_weight=last_level_weight, rounds=rounds,
                         later_rounds_last_level=later_rounds_last_level)
        never = scr.steps if scr is not None else StepScreen(tp.bridge, verifier.world.robot,
                                                              verifier.world)
        memory = FailureMemory(tp.bridge, never) if failure_memory else None
        task = tp.task if scr is None else scr.task
        h = scr.goal_distance if scr is not None and heuristic == "ff" else None
        search_started = time.perf_counter()
        result = plan_tamp(task, pred, verifier, cfg, failures=memory, goal_distance=h)
    finally:
        verifier.close()
        close = getattr(pred, "close", None)
        if close is not None:
            close()
    if scr is not None:
        scr.charge(result.stats)
    checks = getattr(getattr(pred, "stats", None), "geometric_checks", None)
    if checks:
        extra["oracle_checks"] = checks
    return TampRun(tp, predictor, seed, result, extra, search_started, scr)


def screened_out(tp: TampProblem, predictor: str, seed: int, scr: Screen,
                 extra: dict | None = None) -> TampRun:
    """The run of a problem that the screen found without a plan (`scr.dead`): no node
    expanded, the screen's work in the statistics, its dropped steps the reason."""
    stats = TampStats()
    scr.charge(stats)
    return TampRun(tp, predictor, seed, TampResult(SearchStatus.UNSOLVABLE, None, None, stats),
                   dict(extra or {}), time.perf_counter(), scr)


def default_feasibility_weight(predictor: str) -> float:
    """0 for every predictor: the thresholds act on p (see `afp_pddl.tamp.search`)."""
    return 0.0


def default_heuristic(predictor: str) -> str:
    """h_FF ("ff") for every predictor: with the goal count the search spends AFP-Net's first
    threshold level on the plateau of equal-cost picks before any goal-directed place (see
    `afp_pddl.tamp.search`), and one goal distance for all predictors keeps their comparison
    one of the predictor alone."""
    return "ff"


def default_goal_weight(heuristic: str) -> float:
    """w_goal for a goal distance: 3 per goal atom (a pick/place pair home lowers the cost by
    1), 2 per relaxed-plan step (each step home lowers it by 1; see `afp_pddl.tamp.search`)."""
    return 2.0 if heuristic == "ff" else 3.0


def default_lazy(predictor: str) -> bool:
    """Lazy prediction for AFP-Net, whose predictions are most of its search's time; `none`
    predicts nothing and the oracle's checks keep the order they were measured with."""
    return predictor == "afpnet"


def default_local_levels(predictor: str) -> bool:
    """Local threshold levels wherever there are thresholds (not for `none`): a rejected plan
    lowers the threshold of the node its failing step was taken from, which reaches a
    predictor's false negative where the search met it (see `afp_pddl.tamp.search`)."""
    return predictor != "none"


def default_last_level_prediction(predictor: str) -> bool:
    """False for AFP-Net: once the last threshold level admits every action, p only breaks
    ties, and on problems whose plans the first levels did not hold (often problems without a
    plan) predicting every new child there was most of AFP-Net's prediction time for no fewer
    rejected plans (bench/RESULTS.md, "Session 17"). The oracle keeps its checks."""
    return predictor != "afpnet"


def default_thresholds(predictor: str) -> tuple[float, ...]:
    """`DEFAULT_THRESHOLDS` for a predictor that knows geometry; (0,) for `none`."""
    return (0.0,) if predictor == "none" else DEFAULT_THRESHOLDS


@dataclass
class PlanCheck:
    """The geometric verdict on a given plan (from any planner)."""

    plan: list[Operator]
    symbolic_error: str | None
    verdict: Verdict | None

    @property
    def ok(self) -> bool:
        return self.symbolic_error is None and self.verdict is not None and self.verdict.ok

    @property
    def verified(self) -> VerifyResult | None:
        """The geometric result of every step when the plan is feasible, else None."""
        return self.verdict.result if self.ok and self.verdict is not None else None


def verify_plan(tp: TampProblem, plan: Sequence[Operator], *, seed: int = 0,
                budget: float = DEFAULT_BUDGET, planner: str = "rrtconnect",
                deadline: float | None = None) -> PlanCheck:
    """Symbolic replay (each step applicable, goal reached), then the geometric check, which
    stops at `deadline` (an absolute `time.perf_counter()` time; the verdict's result then
    says `timed_out`)."""
    task = tp.task
    state = task.init
    for k, op in enumerate(plan):
        if not op.is_applicable(state):
            return PlanCheck(list(plan), f"step {k + 1} {op.label} is not applicable", None)
        state = task.apply(state, op)
    if not task.is_goal(state):
        return PlanCheck(list(plan), "the plan does not reach the goal", None)
    motion = MotionSettings(seed=seed, budget=budget, planner=planner, deadline=deadline)
    with GeometricVerifier(tp.bridge, motion, cache=False) as v:
        return PlanCheck(list(plan), None, v.verify(plan))


def write_json(path: str | Path, data: dict) -> None:
    Path(path).write_text(json.dumps(data, indent=1, default=float), encoding="utf-8")


def plan_operators(tp: TampProblem, steps) -> list[Operator]:
    """The task operators of plan-file steps; an unknown step is an InputError at its line."""
    from afp_pddl.errors import InputError

    by_label: dict[tuple[str, tuple[str, ...]], Operator] = {}
    for op in tp.task.operators:
        by_label.setdefault((op.name, tuple(op.args)), op)
    ops = []
    for s in steps:
        found = by_label.get((s.name, tuple(s.args)))
        if found is None:
            raise InputError(f"step {s.label} is not an action of this problem (unknown action, "
                             "wrong arguments, or never applicable)", s.loc)
        ops.append(found)
    return ops


def render_steps(run: TampRun, out_dir: str | Path) -> list[Path]:
    """Pictures of the run (`afp_pddl.tamp.pictures.render_run`): the start and each verified
    step, or, without a plan, the start and the most frequent failing step."""
    from afp_pddl.tamp.pictures import render_run

    return render_run(run, out_dir)
