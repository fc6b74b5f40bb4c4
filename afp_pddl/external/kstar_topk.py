"""The K* top-k planner (`kstar-planner` on PyPI: Fast Downward with K* inside) with AFP-Net.

`plan_kstar(problem)` asks K* for the k cheapest task plans of the problem, orders them by
predicted feasibility (the product of p along each plan, `PlanFeasibility.rank`), verifies them
in that order with the motion planner, and when every one of them fails asks for more (k times
`growth`, the plans it has seen skipped) until a plan is feasible, K* has no more plans, `max_k`
is reached or time runs out. A plan that starts with a step already verified infeasible after
the same prefix is pruned unverified (`PlanChecker`), as the TAMP search prunes a subtree.

Grasps: K*'s list holds every grasp variant of a skeleton as a plan of its own (six grasp
types per pick/place pair: 6**n variants of one cost), so for a 5-box problem its first
thousands of plans are one or two skeletons. By default (`KstarConfig.skeletons`) K* is given
the problem with one grasp object (`afp_pddl.external.skeletons`, when the grasps are
interchangeable symbolically): its plans are then skeletons, each gets its grasps by p
(`PlanFeasibility.repair`), the repaired plans are ranked, and a skeleton that fails is
repaired again with its failing step blocked (up to `regrasps` times). With `skeletons=False`
K* lists the variants itself and ranking alone chooses among them.

K* runs as a subprocess in a temporary folder (Fast Downward writes `output.sas` into its
working directory). Its Fast Downward has no axioms: a domain with `forall` or negated
preconditions over quantified variables (the ADL `domains/pick-place`) is refused with a clear
error naming the domain file; `domains/pick-place-strips` is the STRIPS version it reads.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from afp_pddl.errors import InputError, Location
from afp_pddl.external import require
from afp_pddl.external.checking import PlanChecker
from afp_pddl.external.feasibility import PlanFeasibility
from afp_pddl.external.skeletons import one_grasp_files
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
    """How many plans to ask K* for: `k` first (`first_k`), then `growth` times more, up to
    `max_k`;
    `skeletons`: give K* the problem with one grasp (`afp_pddl.external.skeletons`) and choose
    grasps by p, trying up to `regrasps` other grasp choices of a skeleton that fails."""

    k: int | None = None
    growth: int = 4
    max_k: int = 25600
    skeletons: bool = True
    regrasps: int = 3

    def __post_init__(self) -> None:
        if (self.k is not None and self.k < 1) or self.growth < 2 or self.max_k < self.first_k:
            raise ValueError(f"expected k >= 1, growth >= 2, max_k >= k; got {self}")

    @property
    def first_k(self) -> int:
        """`k`, or by default 20 skeletons (each is repaired, which costs predictions) or 100
        grasp variants."""
        if self.k is not None:
            return self.k
        return 20 if self.skeletons else 100


@dataclass
class TopK:
    """What one K* call gave: the plans (action texts, cheapest first) and how it ended."""

    plans: list[list[str]]
    timed_out: bool
    time: float


def kstar_topk(domain: str | Path, problem: str | Path, k: int, *,
               timeout: float | None = None, source: str | Path | None = None) -> TopK:
    """The `k` cheapest plans of a STRIPS problem, from K* (raises InputError when K* cannot
    read the files, located at `source`, by default `domain`)."""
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
    _raise_for(proc, source or domain, bool(plans))
    timed_out = proc.returncode in (2, 3, 21, 23, 24) or "search::time limit" in proc.stdout
    return TopK(plans, timed_out, time.perf_counter() - t0)


def _raise_for(proc: subprocess.CompletedProcess, domain: str | Path, got_plans: bool) -> None:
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
    raise InputError(f"K* failed (exit code {proc.returncode}): "
                     + " / ".join(last), Location(str(domain)))


def plan_kstar(tp: TampProblem, *, predictor: str = "afpnet", model: str | None = None,
               seed: int = 0, budget: float = DEFAULT_BUDGET, planner: str = "rrtconnect",
               deadline: float | None = None, config: KstarConfig = KstarConfig(),
               precheck: bool = True) -> TampRun:
    """K*'s top-k plans of `tp`, ranked by `predictor` and verified (see the module doc;
    `precheck`: as `PlanChecker`'s)."""
    require("kstar_planner", "the K* top-k planner")
    motion = MotionSettings(seed=seed, budget=budget, planner=planner)
    pred = make_predictor(predictor, tp.bridge, motion=motion, model=model)
    run = _KstarRun(tp, config, PlanFeasibility(tp, pred), PlanChecker(tp, motion, precheck),
                    deadline)
    try:
        with tempfile.TemporaryDirectory(prefix="afp-kstar-files-") as tmp:
            files = one_grasp_files(tp, tmp) if config.skeletons else None
            run.extra["kstar_mode"] = "skeletons" if files else "variants"
            status = run.loop(files or (Path(tp.domain_path), Path(tp.problem_path)),
                              skeletons=files is not None)
    finally:
        run.checker.close()
        close = getattr(pred, "close", None)
        if close is not None:
            close()
    run.extra["pruned_plans"] = run.checker.pruned
    result = run.checker.result(status, time_prediction=run.feas.stats.time)
    return TampRun(tp, predictor, seed, result, run.extra)


@dataclass
class _KstarRun:
    """The state of one `plan_kstar` run."""

    tp: TampProblem
    config: KstarConfig
    feas: PlanFeasibility
    checker: PlanChecker
    deadline: float | None
    extra: dict = field(default_factory=lambda: {"task_planner": "kstar", "kstar_calls": 0,
                                                 "kstar_plans": 0, "kstar_time": 0.0})

    def out_of_time(self) -> bool:
        return self.deadline is not None and time.perf_counter() >= self.deadline

    def loop(self, files: tuple[Path, Path], *, skeletons: bool) -> SearchStatus:
        """Ask for k plans, rank and verify the new ones, ask for more; the final status."""
        k = self.config.first_k
        while True:
            left = None if self.deadline is None else self.deadline - time.perf_counter()
            if left is not None and left <= 0:
                return SearchStatus.TIME_LIMIT
            top = kstar_topk(files[0], files[1], k, timeout=left, source=self.tp.domain_path)
            self.extra["kstar_calls"] += 1
            self.extra["kstar_plans"] = len(top.plans)
            self.extra["kstar_time"] = round(self.extra["kstar_time"] + top.time, 3)
            self.extra["top_k"] = k
            plans = [self._operators(actions) for actions in top.plans]
            if skeletons:
                plans = self._repaired(plans)
            if self._verify_ranked(self._fresh(plans), regrasp=skeletons):
                return SearchStatus.SOLVED
            if self.out_of_time() or top.timed_out:
                return SearchStatus.TIME_LIMIT
            if len(top.plans) < k:  # K* listed every plan there is
                return SearchStatus.NODE_LIMIT if skeletons else SearchStatus.UNSOLVABLE
            if k >= self.config.max_k:
                return SearchStatus.NODE_LIMIT
            k = min(k * self.config.growth, self.config.max_k)

    def _repaired(self, plans: list[list[Operator]]) -> list[list[Operator]]:
        """Each skeleton with its grasps chosen by p, as many as time allows."""
        out = []
        for plan in plans:
            if self.out_of_time():
                break
            out.append(self.feas.repair(plan))
        return out

    def _operators(self, actions: list[str]) -> list[Operator]:
        """One K* plan as task operators."""
        ops = []
        for text in actions:
            name, *args = text.strip("() ").split()
            op = self.feas.operator(name, args)
            if op is None:
                raise InputError(f"K* returned ({text}), which is not an action of this "
                                 "problem", Location(self.tp.problem_path))
            ops.append(op)
        return ops

    def _fresh(self, plans: list[list[Operator]]) -> list[list[Operator]]:
        """`plans` without those checked before or doomed by a failed prefix (those count as
        pruned), each once."""
        out, keys = [], set()
        for ops in plans:
            key = tuple(op.index for op in ops)
            if key in keys or self.checker.seen(ops):
                continue
            keys.add(key)
            if self.checker.doomed(ops):
                self.checker.check(ops)  # counts it as pruned
                continue
            out.append(ops)
        return out

    def _verify_ranked(self, plans: list[list[Operator]], *, regrasp: bool) -> bool:
        """Verify `plans` most probably feasible first; True once one is feasible. With
        `regrasp`, a failed plan's step is blocked and the plan repaired again (other grasps
        for the same skeleton), up to `config.regrasps` times."""
        for i, _log_p in self.feas.rank(plans):
            plan = plans[i]
            for _ in range(1 + (self.config.regrasps if regrasp else 0)):
                if self.out_of_time():
                    return False
                verdict = self.checker.check(plan)
                if verdict is None or verdict.ok:
                    if verdict is not None:
                        return True
                    break
                k = verdict.failed_index if verdict.failed_index is not None else len(plan) - 1
                self.feas.block(self.feas.states(plan)[k], plan[k])
                plan = self.feas.repair(plan)
        return False
