"""External task planners against the TAMP search: K* + ranking, pyperplan + filter, builtin.

    python -m bench.external                                    # 5-box bundled + a few others
    python -m bench.external --problems reorder-5,swap-5 --planners builtin,kstar --seeds 2
    python -m bench.external --planners kstar --predictors none,afpnet   # ranking or K* order

Every planner plans the same STRIPS files: the bundled problems of
`domains/pick-place-strips`, the other pick/place problems of the benchmark set
(`benchmarks/tamp/set.yaml`) rewritten for the STRIPS domain (`afp_pddl.external.strips`, in a
temporary folder, their scenes beside them), and the stockroom problems as they are (STRIPS
already). Planners: `builtin` (the TAMP search, its default settings), `kstar` (K*'s top-k
plans, skeletons with grasps chosen by p, ranked by p and verified in that order),
`kstar-variants` (K* listing every grasp variant itself, ranked by p), `pyperplan` (greedy
best-first with h_FF, successors below a p threshold dropped, grasps repaired by p).

Prints one markdown table, a row per (problem, planner, predictor): how the runs ended, then
means over the seeds of rejected (infeasible) task plans, plans pruned unverified by a failed
prefix, motion-planning calls, plan length, and seconds in total, in the task planner (search,
K* or pyperplan), in prediction and in motion planning. Counts are deterministic for a seed;
times depend on the machine's load.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

from bench.tamp import ROOT, Entry, load_set, markdown, outcome, select

DEFAULT_PROBLEMS = ("reorder-5", "unpack-5", "swap-5", "reorder-high-3", "swap-high-3",
                    "reorder-tight-4", "rack-3")
PLANNERS = ("builtin", "kstar", "kstar-variants", "pyperplan")
COLS = ("infeasible_task_plans", "pruned_plans", "motion_planning_calls", "plan_length",
        "time_total", "time_search", "time_prediction", "time_motion")
HEAD = ("problem", "planner", "predictor", "runs", "rejected TP", "pruned", "MP calls",
        "length", "total s", "planner s", "pred. s", "motion s")


def strips_files(entry: Entry, tmp: Path) -> tuple[Path, Path, Path | None]:
    """Domain, problem and bridge files of `entry` that pyperplan and K* read."""
    from afp_pddl.external.strips import STRIPS_DOMAIN, strips_problem_text
    from afp_pddl.pddl.checks import load

    domain, problem = ROOT / entry.domain, ROOT / entry.problem
    bundled = STRIPS_DOMAIN / problem.name
    if bundled.exists() and problem.parent == ROOT / "domains" / "pick-place":
        return STRIPS_DOMAIN / "domain.pddl", bundled, None
    d, p = load(domain, problem)
    if d.name != "pick-place":
        return domain, problem, ROOT / entry.bridge if entry.bridge else None
    out = tmp / problem.name
    out.write_text(strips_problem_text(p, d), encoding="utf-8")
    shutil.copy(problem.with_suffix(".scene.yaml"), out.with_suffix(".scene.yaml"))
    return STRIPS_DOMAIN / "domain.pddl", out, None


def run_one(entry: Entry, planner: str, predictor: str, seed: int, time_limit: float,
            tmp: Path) -> dict:
    """One run's statistics (status `error` with the message if it raised)."""
    from afp_pddl.tamp.solve import load_problem, solve

    d: dict = {"problem": entry.name, "planner": planner, "predictor": predictor, "seed": seed}
    t0 = time.perf_counter()
    try:
        domain, problem, bridge = strips_files(entry, tmp)
        tp = load_problem(domain, problem, bridge=bridge)
        deadline = time.perf_counter() + time_limit
        if planner == "builtin":
            run = solve(tp, predictor=predictor, seed=seed, deadline=deadline)
        elif planner.startswith("kstar"):
            from afp_pddl.external.kstar_topk import KstarConfig, plan_kstar
            cfg = KstarConfig(skeletons=planner == "kstar")
            run = plan_kstar(tp, predictor=predictor, seed=seed, deadline=deadline, config=cfg)
        elif planner == "pyperplan":
            from afp_pddl.external.pyperplan_search import plan_pyperplan
            run = plan_pyperplan(tp, predictor=predictor, seed=seed, deadline=deadline)
        else:
            raise SystemExit(f"unknown planner {planner!r}; expected one of "
                             f"{', '.join(PLANNERS)}")
        d.update(run.result.stats.as_dict())
        d.update(run.extra)
        d["status"] = run.result.status.value
    except Exception as exc:  # noqa: BLE001 - recorded in the run's statistics
        d.update(status="error", error=f"{type(exc).__name__}: {exc}")
    d["wall"] = time.perf_counter() - t0
    return d


def rows(entries: list[Entry], planners: list[str], predictors: list[str],
         runs: list[dict]) -> list[tuple]:
    out = []
    for e in entries:
        for pl in planners:
            for pd in predictors:
                rs = [r for r in runs if (r["problem"], r["planner"], r["predictor"])
                      == (e.name, pl, pd)]
                if not rs:
                    continue
                cells = []
                for c in COLS:
                    xs = [r[c] for r in rs if r.get(c) is not None]
                    cells.append(f"{sum(xs) / len(xs):.1f}" if xs else "-")
                out.append((e.name, pl, pd, outcome(rs, e.feasible), *cells))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", default=",".join(DEFAULT_PROBLEMS),
                    help="comma-separated names from benchmarks/tamp/set.yaml, or all")
    ap.add_argument("--planners", default="builtin,kstar,pyperplan",
                    help="comma-separated: " + ", ".join(PLANNERS))
    ap.add_argument("--predictors", default="afpnet", help="comma-separated: none, afpnet")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=120.0, help="seconds per run")
    ap.add_argument("--json", default=None, help="write every run's statistics here")
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    entries = select(load_set(), args.problems)
    planners = [p for p in args.planners.split(",") if p]
    predictors = [p for p in args.predictors.split(",") if p]
    runs = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="afp-bench-external-") as tmp:
        for e in entries:
            for pl in planners:
                for pd in predictors:
                    for seed in range(args.seeds):
                        r = run_one(e, pl, pd, seed, args.time_limit, Path(tmp))
                        print(f"# {e.name} {pl} {pd} seed {seed}: {r['status']} "
                              f"({r['wall']:.0f} s)" + (f" {r['error']}" if "error" in r
                                                         else ""), file=sys.stderr, flush=True)
                        runs.append(r)
    print(f"# {len(runs)} runs in {time.perf_counter() - t0:.0f} s, time limit "
          f"{args.time_limit:g} s per run", file=sys.stderr)
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1, default=float))
    print(markdown(HEAD, rows(entries, planners, predictors, runs)))
    return 1 if any(r["status"] == "error" for r in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
