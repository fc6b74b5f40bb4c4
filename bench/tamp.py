"""TAMP benchmark: the paper's Table I columns and the time split, per problem and predictor.

    python -m bench.tamp                       # 6 problems x 10 seeds x (none, oracle)
    python -m bench.tamp --seeds 3 --predictors none,oracle,afpnet --problems reorder-5,swap-5
    python -m bench.tamp --json out.json       # also every run's statistics
    python -m bench.tamp --predictors afpnet --feasibility-weights 0,0.15,0.3

Prints one row per (problem, predictor): means over the seeds of infeasible task plans,
motion-planning calls (actions checked by the motion planner), infeasible motion plans,
expanded nodes, plan length, and seconds spent in total, search, prediction and motion
planning; solved runs out of all. `--feasibility-weights` compares search priorities
(`afp_pddl.tamp.search.TampConfig.feasibility_weight`; 0 is the paper's, `default` the planner's).
Beside the 5-box rows, the paper's (Table I and, for the total time, the AGFP-Net paper's
AFP-Net planner).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = ROOT / "domains" / "pick-place"
PROBLEMS = ("reorder-2", "unpack-2", "swap-2", "reorder-5", "unpack-5", "swap-5")
# Table I (None -> AFP-Net): infeasible task plans, MP calls, infeasible MPs, expanded nodes;
# then total planning time (s) from the AGFP-Net paper (same group, AFP-Net planner).
PAPER = {
    ("reorder-5", "none"): (5.0, 19.8, 9.8, 46.4, 61.0),
    ("unpack-5", "none"): (11.8, 29.5, 19.5, 85.2, 71.7),
    ("swap-5", "none"): (30.6, 67.7, 53.7, 200.4, 125.8),
    ("reorder-5", "afpnet"): (0.4, 10.5, 0.5, 10.4, 20.5),
    ("unpack-5", "afpnet"): (3.3, 17.1, 6.3, 33.3, 21.9),
    ("swap-5", "afpnet"): (3.9, 22.0, 7.8, 85.3, 22.2),
}
COLS = ("infeasible_task_plans", "motion_planning_calls", "infeasible_motion_plans",
        "expanded_nodes", "plan_length", "time_total", "time_search", "time_prediction",
        "time_motion")


def _one_torch_thread() -> None:
    """One torch thread per worker process: with 2 workers of 2 threads each on 2 cores,
    AFP-Net's prediction time in the planner was measured 25x longer (Swap-5: 86 s against
    3.4 s alone), which made the time columns meaningless."""
    import torch

    torch.set_num_threads(1)


def run_one(job: tuple) -> dict:
    problem, predictor, seed, time_limit, model, weight = job
    from afp_pddl.tamp.solve import load_problem, solve

    tp = load_problem(DOMAINS / "domain.pddl", DOMAINS / f"{problem}.pddl")
    t0 = time.perf_counter()
    run = solve(tp, predictor=predictor, seed=seed, time_limit=time_limit, model=model,
                feasibility_weight=weight)
    d = run.stats_dict()
    d["wall"] = time.perf_counter() - t0
    d["feasibility_weight"] = weight
    return d


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--predictors", default="none,oracle")
    ap.add_argument("--problems", default=",".join(PROBLEMS))
    ap.add_argument("--time-limit", type=float, default=300.0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--model", default=None, help="AFP-Net checkpoint (default: packaged)")
    ap.add_argument("--feasibility-weights", default="default",
                    help="comma-separated search weights of -log p (0: the paper's priority; "
                         "default: the predictor's own, afp_pddl.tamp.solve)")
    ap.add_argument("--json", default=None, help="write every run's statistics here")
    args = ap.parse_args()
    weights = [None if w == "default" else float(w) for w in args.feasibility_weights.split(",")]
    jobs = [(pr, pd, s, args.time_limit, args.model, w)
            for pr in args.problems.split(",") for pd in args.predictors.split(",")
            for w in weights for s in range(args.seeds)]
    t0 = time.perf_counter()
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers, initializer=_one_torch_thread) as ex:
            runs = list(ex.map(run_one, jobs))
    else:
        runs = [run_one(j) for j in jobs]
    print(f"# {len(runs)} runs in {time.perf_counter() - t0:.0f} s, {args.workers} workers, "
          f"time limit {args.time_limit:.0f} s per run", file=sys.stderr)
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1, default=float))

    head = ("problem", "predictor", "weight", "solved", "inf.TP", "MP calls", "inf.MP", "expanded",
            "length", "total s", "search s", "pred. s", "motion s", "| paper: inf.TP",
            "MP calls", "inf.MP", "expanded", "total s")
    rows = []
    for pr in args.problems.split(","):
        for pd, w in ((pd, w) for pd in args.predictors.split(",") for w in weights):
            rs = [r for r in runs if r["problem"] == pr and r["predictor"] == pd
                  and r["feasibility_weight"] == w]
            ok = [r for r in rs if r["status"] == "solved"]
            mean = {c: np.mean([r[c] for r in rs if r[c] is not None]) if rs else float("nan")
                    for c in COLS}
            paper = PAPER.get((pr, pd))
            rows.append((pr, pd, "default" if w is None else f"{w:g}", f"{len(ok)}/{len(rs)}",
                         *(f"{mean[c]:.1f}" for c in COLS[:5]),
                         *(f"{mean[c]:.2f}" for c in COLS[5:]),
                         *((f"| {paper[0]}", *map(str, paper[1:])) if paper
                           else ("|", "", "", "", ""))))
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    for r in (head, *rows):
        print("  ".join(str(x).rjust(w) for x, w in zip(r, widths)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
