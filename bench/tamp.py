"""TAMP benchmark: the paper's Table I columns and the time split, per problem and predictor.

    python -m bench.tamp                       # the whole set x 10 seeds x (none, afpnet)
    python -m bench.tamp --problems bundled    # the six bundled problems of domains/pick-place
    python -m bench.tamp --seeds 3 --predictors none,oracle,afpnet --problems reorder-5,swap-5
    python -m bench.tamp --json out.json       # also every run's statistics
    python -m bench.tamp --plot out.png        # also a bar chart (bench/plot_tamp.py)
    python -m bench.tamp --predictors afpnet --searches default,paper,thresholds,memory,w=0.1
    python -m bench.tamp --layouts mirror,forward --seeds 1   # the set's layouts perturbed

The problems are those of the benchmark set, `benchmarks/tamp/set.yaml` (paths in it are
relative to the repository root; `benchmarks/tamp/INDEX.md` describes each problem). Prints one
markdown table, a row per (problem, predictor, search): how the runs ended (solved, "no plan"
i.e. the symbolic space was exhausted, or a time or node limit) out of all runs, then means over
the seeds of infeasible task plans, motion-planning calls (actions checked by the motion
planner), infeasible motion plans, expanded nodes, plan length, and seconds spent in total,
search, prediction and motion planning. `--searches` compares search variants (`SEARCHES`:
the planner's default, the paper's, and each of its mechanisms alone). Beside the 5-box rows,
the paper's (Table I and, for the total time, the AGFP-Net paper's AFP-Net planner).
`--layouts` runs the selected problems as they are (`set`) and/or mirrored or moved away from
the robot (`bench.layouts`), written to a temporary folder for the run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
SET_FILE = ROOT / "benchmarks" / "tamp" / "set.yaml"
BUNDLED = ("reorder-2", "unpack-2", "swap-2", "reorder-5", "unpack-5", "swap-5")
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
        "time_motion", "time_screen")
HEAD = ("problem", "feasible", "predictor", "search", "runs", "inf.TP", "MP calls", "inf.MP",
        "expanded", "length", "total s", "search s", "pred. s", "motion s", "screen s",
        "pred. %", "paper: inf.TP",
        "paper: MP calls", "paper: inf.MP", "paper: expanded", "paper: total s")
# How a run ended, as the table names it (keys: the search's status values).
OUTCOME_NAMES = {"solved": "solved", "unsolvable": "no plan", "time limit": "time limit",
                 "node limit": "node limit", "error": "error"}


@dataclass(frozen=True)
class Entry:
    """One problem of the benchmark set; paths are relative to the repository root."""

    name: str
    domain: str
    problem: str
    feasible: bool
    bridge: str | None = None


@dataclass(frozen=True)
class Job:
    """One run: a problem, a predictor, a seed and the search settings."""

    entry: Entry
    predictor: str
    seed: int
    time_limit: float
    model: str | None
    search: str


SEARCHES: dict[str, dict] = {
    "default": {},
    "paper": {"thresholds": (0.0,), "failure_memory": False, "feasibility_weight": 0.0},
    "weight": {"thresholds": (0.0,), "failure_memory": False, "feasibility_weight": 0.1},
    "thresholds": {"failure_memory": False},
    "memory": {"thresholds": (0.0,)},
    "eager": {"lazy": False},
    "nomirror": {"mirror": False},
    "goals": {"heuristic": "goals", "w_goal": 3.0},
    "ff": {"heuristic": "ff", "w_goal": 1.0},
    "ff2": {"heuristic": "ff", "w_goal": 2.0},
    "ff-depth": {"heuristic": "ff", "w_goal": 1.0, "depth_ties": True},
    "ff2-depth": {"heuristic": "ff", "w_goal": 2.0, "depth_ties": True},
    "goals-depth": {"depth_ties": True},
    "global": {"local_levels": False},
    "noprecheck": {"precheck": False},
    "noscreen": {"screen": False},
    "r2last": {"later_rounds_last_level": True},
}
"""Search variants by name, as `solve` keyword arguments: `default` is the planner's own
(thresholds and failure memory with a predictor), `paper` the paper's search (p only breaks
ties), `weight` a cost of 0.1 * -log p per action, `thresholds` and `memory` one mechanism
each, `eager` the default predicting every child at its parent's expansion (not lazily),
`nomirror` the default without AFP-Net's mirror averaging (one encoder pass, not two);
`w=X` is the paper's search with a cost of X * -log p; `share=R` the default with AFP-Net
sharing latents across states that differ only beyond R metres of an item (`share=0`: exact
keys; the default is `afp_pddl.tamp.predictors.SHARE_RADIUS`; `learn.predictor`, "Shared
latents"); `lps=X` the default with each threshold level given at least X expansions per
step of the initial state's goal distance (`TampConfig.level_per_step`); `tau=A/B/../0` the
default with the threshold levels A, B, .., 0 (`TampConfig.thresholds`); `fw=X` the default
with a cost of X * -log p per action besides its thresholds. Goal distances of
the cost
(`afp_pddl.tamp.goal_distance`): `goals` is the goal count with weight 3 (the default before
h_FF), `ff` and `ff2` h_FF with weight 1 (A*) and 2 (the default), `-depth` the same with the
deeper node first among equal costs and p only among equal depths. `global`: the default
without local levels (a rejected plan lowers no node's own threshold). `noprecheck`: the
default with the verifier planning every step's motion at once, without first checking the
local parts of the whole plan. `noscreen`: the default without the screen that drops the
steps no state makes feasible before the search (`afp_pddl.tamp.screen`). `lastpred` and
`nolastpred`: the children made at the last threshold level predicted or given p = 1
(`TampConfig.last_level_prediction`; AFP-Net's default is not to predict them); `lrej=N`: a
threshold level gives way after N rejected plans (`TampConfig.level_rejections`); `rounds=N`:
the default with at most N sampling rounds (`TampConfig.rounds`; 1: one search); `r2last`:
the default with the rounds after the first starting at the last threshold level
(`TampConfig.later_rounds_last_level`)."""


def search_kwargs(name: str) -> dict:
    """`solve` keyword arguments of a search variant (see `SEARCHES`)."""
    if name.startswith("w="):
        return {**SEARCHES["paper"], "feasibility_weight": float(name[2:])}
    if name.startswith("share="):
        return {"share_radius": float(name[6:])}
    if name == "nolastpred":
        return {"last_level_prediction": False}
    if name == "lastpred":
        return {"last_level_prediction": True}
    if name.startswith("lrej="):
        return {"level_rejections": int(name[5:])}
    if name.startswith("lps="):
        return {"level_per_step": float(name[4:])}
    if name.startswith("llw="):
        return {"last_level_weight": float(name[4:])}
    if name.startswith("rounds="):
        return {"rounds": int(name[7:])}
    if name.startswith("fw="):
        return {"feasibility_weight": float(name[3:])}
    if name.startswith("tau="):
        return {"thresholds": tuple(float(t) for t in name[4:].split("/"))}
    if name not in SEARCHES:
        raise SystemExit(f"unknown search {name!r}; expected one of {', '.join(SEARCHES)}, "
                         "w=X, fw=X, share=R, lps=X, rounds=N or tau=A/B/../0")
    return SEARCHES[name]


def load_set(path: Path = SET_FILE) -> list[Entry]:
    """The problems that the benchmark set's manifest lists, in its order."""
    data = yaml.safe_load(path.read_text())
    return [Entry(name=e["name"], domain=e["domain"], problem=e["problem"],
                  feasible=bool(e["feasible"]), bridge=e.get("bridge"))
            for e in data["problems"]]


def select(entries: list[Entry], spec: str) -> list[Entry]:
    """The problems named by `spec`: `all`, `bundled` (the six of domains/pick-place) or a
    comma list of names, in the order given."""
    by_name = {e.name: e for e in entries}
    if spec == "all":
        return list(entries)
    names = list(BUNDLED) if spec == "bundled" else [n for n in spec.split(",") if n]
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise SystemExit(f"unknown problem(s) {', '.join(unknown)}; the set has: "
                         f"{', '.join(by_name)}")
    return [by_name[n] for n in names]


def with_layouts(entries: list[Entry], spec: str, out: Path) -> list[Entry]:
    """The entries for `--layouts spec`: `set` (the problems as they are) and the kinds of
    `bench.layouts.KINDS`, comma-separated; a variant is named PROBLEM-KIND and its files are
    written under `out`."""
    from afp_pddl.tamp.binding import default_scene_path
    from bench.layouts import KINDS, write_variant

    kinds = [k for k in spec.split(",") if k]
    unknown = [k for k in kinds if k != "set" and k not in KINDS]
    if unknown or not kinds:
        raise SystemExit(f"unknown layout(s) {', '.join(unknown) or spec!r}; expected set, "
                         f"{', '.join(KINDS)}")
    result = []
    for e in entries:
        for kind in kinds:
            if kind == "set":
                result.append(e)
                continue
            problem = ROOT / e.problem
            new = write_variant(problem, default_scene_path(problem), kind, out / kind)
            result.append(dataclasses.replace(e, name=f"{e.name}-{kind}", problem=str(new)))
    return result


def _one_torch_thread() -> None:
    """One torch thread per worker process: with 2 workers of 2 threads each on 2 cores,
    AFP-Net's prediction time in the planner was measured 25x longer (Swap-5: 86 s against
    3.4 s alone), which made the time columns meaningless."""
    import torch

    torch.set_num_threads(1)


def run_one(job: Job) -> dict:
    """Load and plan one problem; the run's statistics with what identifies it. A run that
    raises is recorded with status `error` so that one broken problem does not lose the rest."""
    from afp_pddl.tamp.solve import load_problem, solve

    e = job.entry
    d: dict = {"problem": e.name, "predictor": job.predictor, "seed": job.seed,
               "feasible": e.feasible, "domain": e.domain}
    t0 = time.perf_counter()
    try:
        tp = load_problem(ROOT / e.domain, ROOT / e.problem,
                          bridge=ROOT / e.bridge if e.bridge else None)
        load_time = time.perf_counter() - t0
        t1 = time.perf_counter()
        run = solve(tp, predictor=job.predictor, seed=job.seed, time_limit=job.time_limit,
                    model=job.model, **search_kwargs(job.search))
        stats = run.result.stats
        d.update(stats.as_dict() if hasattr(stats, "as_dict") else dataclasses.asdict(stats))
        d.update(getattr(run, "extra", None) or {})
        status = run.result.status
        d.update(status=getattr(status, "value", status), load_time=load_time,
                 wall=time.perf_counter() - t1)
    except Exception as exc:  # noqa: BLE001 - recorded in the run's statistics
        d.update(status="error", error=f"{type(exc).__name__}: {exc}",
                 wall=time.perf_counter() - t0)
    d["search"] = job.search
    return d


def run_all(jobs: list[Job], workers: int) -> list[dict]:
    """Every job's statistics, in the jobs' order; `workers` > 1 runs them in a process pool."""
    if workers > 1:
        with ProcessPoolExecutor(workers, initializer=_one_torch_thread) as ex:
            return list(ex.map(run_one, jobs))
    return [run_one(j) for j in jobs]


def _mean(values: list) -> float:
    xs = [v for v in values if v is not None]
    return float(np.mean(xs)) if xs else math.nan


def _fmt(x: float, digits: int) -> str:
    return "-" if math.isnan(x) else f"{x:.{digits}f}"


def outcome(runs: list[dict], feasible: bool) -> str:
    """How the runs ended, the expected ending first: e.g. `solved 9/10, time limit 1` or, for a
    problem without a feasible plan, `no plan 10/10`."""
    if not runs:
        return "0 runs"
    counts: dict[str, int] = {}
    for r in runs:
        name = OUTCOME_NAMES.get(r["status"], r["status"])
        counts[name] = counts.get(name, 0) + 1
    first = "solved" if feasible else "no plan"
    parts = [f"{first} {counts.pop(first, 0)}/{len(runs)}"]
    parts += [f"{k} {v}" for k, v in sorted(counts.items())]
    return ", ".join(parts)


def table_rows(entries: list[Entry], predictors: list[str], searches: list[str],
               runs: list[dict]) -> list[tuple]:
    """One row per (problem, predictor, search), in HEAD's columns."""
    rows = []
    for e in entries:
        for pd in predictors:
            for w in searches:
                rs = [r for r in runs if r["problem"] == e.name and r["predictor"] == pd
                      and r["search"] == w]
                mean = {c: _mean([r.get(c) for r in rs]) for c in COLS}
                paper = PAPER.get((e.name, pd))
                rows.append((e.name, "yes" if e.feasible else "no", pd,
                             w, outcome(rs, e.feasible),
                             *(_fmt(mean[c], 1) for c in COLS[:5]),
                             *(_fmt(mean[c], 2) for c in COLS[5:]),
                             _share(mean["time_prediction"], mean["time_total"]),
                             *(map(str, paper) if paper else ("",) * 5)))
    return rows


def _share(part: float, whole: float) -> str:
    """`part` as a percentage of `whole` (the mean prediction time of the mean total: issue
    14's measure), or "-" when either is unknown or the whole is 0."""
    if not (math.isfinite(part) and math.isfinite(whole)) or whole <= 0:
        return "-"
    return f"{100.0 * part / whole:.0f}"


def markdown(head: tuple, rows: list[tuple]) -> str:
    """A markdown table with the columns padded to a common width."""
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows, strict=False)]

    def line(cells) -> str:
        padded = (str(x).ljust(w) for x, w in zip(cells, widths, strict=False))
        return "| " + " | ".join(padded) + " |"

    sep = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(head), sep, *(line(r) for r in rows)])


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--predictors", default="none,afpnet",
                    help="comma-separated: none, oracle, afpnet")
    ap.add_argument("--problems", default="all",
                    help="all (benchmarks/tamp/set.yaml), bundled (the six of "
                         "domains/pick-place) or comma-separated names from the set")
    ap.add_argument("--set", type=Path, default=SET_FILE, metavar="SET.yaml",
                    help="another set file of the same format, e.g. the random problems of "
                         "bench.random_problems (default benchmarks/tamp/set.yaml)")
    ap.add_argument("--time-limit", type=float, default=300.0, help="seconds per run")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="worker processes, one torch thread each")
    ap.add_argument("--model", default=None, help="AFP-Net checkpoint (default: packaged)")
    ap.add_argument("--searches", default="default",
                    help="comma-separated search variants: " + ", ".join(SEARCHES)
                         + ", or w=X (see SEARCHES)")
    ap.add_argument("--layouts", default="set",
                    help="comma-separated: set (the problems as they are), mirror, forward "
                         "(bench.layouts: the scene mirrored in y, or moved 4 cm away)")
    ap.add_argument("--json", default=None, help="write every run's statistics here")
    ap.add_argument("--plot", default=None, metavar="OUT.png",
                    help="also draw rejected plans and the time split per problem "
                         "(bench.plot_tamp)")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    entries = select(load_set(args.set), args.problems)
    if args.layouts != "set":
        import tempfile

        tmp = tempfile.TemporaryDirectory(prefix="afp-layouts-")
        entries = with_layouts(entries, args.layouts, Path(tmp.name))
    predictors = [p for p in args.predictors.split(",") if p]
    searches = [w for w in args.searches.split(",") if w]
    for w in searches:
        search_kwargs(w)
    jobs = [Job(e, pd, s, args.time_limit, args.model, w)
            for e in entries for pd in predictors for w in searches for s in range(args.seeds)]
    t0 = time.perf_counter()
    runs = run_all(jobs, args.workers)
    print(f"# {len(runs)} runs in {time.perf_counter() - t0:.0f} s, {args.workers} workers, "
          f"time limit {args.time_limit:g} s per run", file=sys.stderr)
    for r in runs:
        if r["status"] == "error":
            print(f"# error: {r['problem']} {r['predictor']} seed {r['seed']}: {r['error']}",
                  file=sys.stderr)
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1, default=float))
    print(markdown(HEAD, table_rows(entries, predictors, searches, runs)))
    if args.plot:
        from bench.plot_tamp import plot_runs
        print(f"# wrote {plot_runs(runs, args.plot)}", file=sys.stderr)
    return 1 if any(r["status"] == "error" for r in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
