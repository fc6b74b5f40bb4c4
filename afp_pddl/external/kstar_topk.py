"""The K* top-k planner (`kstar-planner` on PyPI: Fast Downward with K* inside) with AFP-Net.

`plan_kstar(problem)` asks K* for the k cheapest task plans of the problem's PDDL files, orders
them by predicted feasibility (the product of p along each plan, `PlanFeasibility.rank`),
verifies them in that order with the motion planner, and when every one of them fails asks for
more (k times `growth`, the plans it has seen skipped) until a plan is feasible, K* has no more
plans (the problem's plans are exhausted: no plan), `max_k` is reached or time runs out. A plan
that starts with a step already verified infeasible after the same prefix is pruned unverified
(`PlanChecker`). K*'s top-k list holds every grasp variant of a skeleton (six grasp types per
pick/place pair), so ranking by p is what chooses the grasps.

K* runs as a subprocess in a temporary folder (Fast Downward writes `output.sas` into its
working directory). Its Fast Downward has no axioms: a domain with `forall` or negated
preconditions over quantified variables (the ADL `domains/pick-place`) is refused with a clear
error; `domains/pick-place-strips` is the STRIPS version it reads.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from afp_pddl.errors import InputError, Location
from afp_pddl.external import require
from afp_pddl.external.checking import PlanChecker
from afp_pddl.external.feasibility import PlanFeasibility
from afp_pddl.planning.search.engine import SearchStatus
from afp_pddl.planning.task import Operator
from afp_pddl.tamp.predictors import make_predictor
from afp_pddl.tamp.solve import TampProblem, TampRun
from geometry.motion import DEFAULT_BUDGET, MotionSettings

SYMMETRIES = ("sym=structural_symmetries(time_bound=0,search_symmetries=oss,"
              "stabilize_initial_state=false,keep_operator_symmetries=true)")
"""The structural-symmetry setting of `kstar_planner.planners.plan_topk`."""

HEURISTIC = "lmcut(transform=undo_to_origin())"


@dataclass(frozen=True)
class KstarConfig:
    """How many plans to ask K* for: `k` first, then `growth` times more, up to `max_k`."""

    k: int = 100
    growth: int = 4
    max_k: int = 25600

    def __post_init__(self) -> None:
        if self.k < 1 or self.growth < 2 or self.max_k < self.k:
            raise ValueError(f"expected k >= 1, growth >= 2, max_k >= k; got {self}")


@dataclass
class TopK:
    """What one K* call gave: the plans (action texts, cheapest first) and how it ended."""

    plans: list[list[str]]
    timed_out: bool
    time: float


def kstar_topk(domain: str | Path, problem: str | Path, k: int, *,
               timeout: float | None = None) -> TopK:
    """The `k` cheapest plans of a STRIPS problem, from K* (raises InputError when K* cannot
    read the files)."""
    require("kstar_planner", "the K* top-k planner")
    from kstar_planner.driver import limits
    from kstar_planner.planners import build_dir

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="afp-kstar-") as tmp:
        out = Path(tmp) / "plans.json"
        stop = f"k={k}" + (f", max_time={max(int(timeout), 1)}" if timeout else "")
        search = (f"kstar({HEURISTIC}, {stop}, find_unordered_plans=false, "
                  f"dump_plan_files=false, json_file_to_dump={out}, symmetries=sym)")
        limit = (["--overall-time-limit", f"{max(int(timeout), 1)}s"]
                 if timeout and limits.can_set_time_limit() else [])
        cmd = [sys.executable, "-B", "-m", "kstar_planner.driver.main",
               "--build", str(Path(build_dir).absolute()), *limit,
               str(Path(domain).absolute()), str(Path(problem).absolute()),
               "--symmetries", SYMMETRIES, "--search", search]
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, check=False)
        plans = []
        if out.is_file() and out.stat().st_size > 0:
            plans = [p["actions"] for p in json.loads(out.read_text("utf-8"))["plans"]]
    _raise_for(proc, domain, problem, bool(plans))
    timed_out = proc.returncode in (2, 3, 21, 23, 24) or "time limit" in proc.stdout[-2000:]
    return TopK(plans, timed_out, time.perf_counter() - t0)


def _raise_for(proc: subprocess.CompletedProcess, domain: str | Path, problem: str | Path,
               got_plans: bool) -> None:
    """An InputError for a K* run that failed on its input."""
    if got_plans or proc.returncode in (0, 2, 3, 10, 11, 12, 21, 23, 24):
        return
    text = (proc.stderr + proc.stdout)
    if proc.returncode == 34 or "does not support axioms" in text:
        raise InputError("K* (Fast Downward without axioms) cannot read this domain: its "
                         "forall or negated preconditions compile to axioms; write it in "
                         "STRIPS (a clear/free fact kept by the actions), as "
                         "domains/pick-place-strips/domain.pddl does", Location(str(domain)))
    last = [ln for ln in text.splitlines() if ln.strip()][-3:]
    raise InputError(f"K* failed on {problem} (exit code {proc.returncode}): "
                     + " / ".join(last), Location(str(domain)))


def plan_kstar(tp: TampProblem, *, predictor: str = "afpnet", model: str | None = None,
               seed: int = 0, budget: float = DEFAULT_BUDGET, planner: str = "rrtconnect",
               deadline: float | None = None, config: KstarConfig = KstarConfig()) -> TampRun:
    """K*'s top-k plans of `tp`, ranked by `predictor` and verified (see the module doc)."""
    motion = MotionSettings(seed=seed, budget=budget, planner=planner)
    pred = make_predictor(predictor, tp.bridge, motion=motion, model=model)
    feas = PlanFeasibility(tp, pred)
    checker = PlanChecker(tp, motion)
    extra = {"task_planner": "kstar", "kstar_calls": 0, "kstar_plans": 0, "kstar_time": 0.0,
             "pruned_plans": 0}
    status = SearchStatus.NODE_LIMIT
    k = config.k
    try:
        while True:
            left = None if deadline is None else deadline - time.perf_counter()
            if left is not None and left <= 0:
                status = SearchStatus.TIME_LIMIT
                break
            top = kstar_topk(tp.domain_path, tp.problem_path, k, timeout=left)
            extra["kstar_calls"] += 1
            extra["kstar_plans"] = len(top.plans)
            extra["kstar_time"] = round(extra["kstar_time"] + top.time, 3)
            fresh = _fresh_plans(feas, checker, top.plans, tp.problem_path)
            if _verify_ranked(feas, checker, fresh, deadline):
                break
            if deadline is not None and time.perf_counter() >= deadline or top.timed_out:
                status = SearchStatus.TIME_LIMIT
                break
            if len(top.plans) < k:
                status = SearchStatus.UNSOLVABLE  # K* listed every plan there is
                break
            if k >= config.max_k:
                break
            k = min(k * config.growth, config.max_k)
    finally:
        checker.close()
        close = getattr(pred, "close", None)
        if close is not None:
            close()
    extra["pruned_plans"] = checker.pruned
    extra["top_k"] = k
    result = checker.result(status, time_prediction=feas.stats.time)
    return TampRun(tp, predictor, seed, result, extra)


def _fresh_plans(feas: PlanFeasibility, checker: PlanChecker, plans: list[list[str]],
                 problem_path: str) -> list[list[Operator]]:
    """K*'s plans as task operators, without those checked before or doomed by a failed
    prefix (those count as pruned)."""
    out = []
    for actions in plans:
        ops = []
        for text in actions:
            name, *args = text.strip("() ").split()
            op = feas.operator(name, args)
            if op is None:
                raise InputError(f"K* returned ({text}), which is not an action of this "
                                 "problem", Location(problem_path))
            ops.append(op)
        if checker.seen(ops):
            continue
        if checker.doomed(ops):
            checker.check(ops)  # counts it as pruned
            continue
        out.append(ops)
    return out


def _verify_ranked(feas: PlanFeasibility, checker: PlanChecker,
                   plans: list[list[Operator]], deadline: float | None) -> bool:
    """Verify `plans` most probably feasible first; True once one is feasible."""
    for i, _log_p in feas.rank(plans):
        if deadline is not None and time.perf_counter() >= deadline:
            return False
        verdict = checker.check(plans[i])
        if verdict is not None and verdict.ok:
            return True
    return False
