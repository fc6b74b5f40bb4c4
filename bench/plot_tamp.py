"""A picture of a TAMP benchmark: per problem, the rejected task plans and where the time went.

    python -m bench.tamp --predictors none,oracle,afpnet --plot tamp.png   # measure and plot
    python -m bench.plot_tamp runs.json --out tamp.png                    # from bench.tamp --json

Two panels side by side, one group of bars per problem and one bar per predictor (and search
variant, when several were run): left, the mean number of rejected task plans (task plans the
motion planner found infeasible) with the range over the seeds as a line; right, the mean time
per run stacked as prediction, motion planning and the rest (search, loading the scene,
verifying). A run that did not end as expected (a time limit; "no plan" for a feasible
problem) is counted above its bar ("2 unsolved"), since its numbers are those of a run cut off.
Reads the per-run dicts that `bench.tamp.run_one` returns (the rows of its `--json` file).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

PREDICTOR_COLORS = {"none": "#9e9e9e", "oracle": "#4c72b0", "afpnet": "#dd8452"}
TIME_PARTS = (("prediction", "#8172b3"), ("motion planning", "#55a868"), ("other", "#d0d0d0"))


def _mean(rs: Sequence[dict], key: str) -> float:
    xs = [float(r[key]) for r in rs if r.get(key) is not None]
    return float(np.mean(xs)) if xs else math.nan


def _series(runs: Sequence[dict]) -> tuple[list[str], list[str], dict]:
    """The problems (in first-seen order), the bar names (predictor, or predictor/search when
    several searches were run) and the runs of each (problem, bar)."""
    problems = list(dict.fromkeys(r["problem"] for r in runs))
    searches = list(dict.fromkeys(r.get("search", "default") for r in runs))

    def bar(r: dict) -> str:
        s = r.get("search", "default")
        return r["predictor"] if len(searches) == 1 else f"{r['predictor']}/{s}"

    bars = list(dict.fromkeys(bar(r) for r in runs))
    cells: dict[tuple[str, str], list[dict]] = {}
    for r in runs:
        cells.setdefault((r["problem"], bar(r)), []).append(r)
    return problems, bars, cells


def _unsolved(rs: Sequence[dict]) -> int:
    def expected(r: dict) -> str:
        return "solved" if r.get("feasible", True) else "unsolvable"
    return sum(1 for r in rs if r.get("status") != expected(r))


def plot_runs(runs: Sequence[dict], out: str | Path, title: str = "TAMP benchmark") -> Path:
    """Write the two-panel bar chart of `runs` (see the module docstring) as a PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    runs = [r for r in runs if r.get("status") != "error"]
    if not runs:
        raise ValueError("no runs to plot (every run failed with an error, or none was given)")
    problems, bars, cells = _series(runs)
    width = 0.8 / len(bars)
    x = np.arange(len(problems))
    fig = Figure(figsize=(max(8.0, 1.1 * len(problems) * max(1, len(bars)) / 1.5 + 3), 4.2),
                 dpi=100)
    FigureCanvasAgg(fig)
    rej, tim = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for j, name in enumerate(bars):
        xs = x - 0.4 + width * (j + 0.5)
        pred = name.split("/")[0]
        color = PREDICTOR_COLORS.get(pred, f"C{j}")
        for i, prob in enumerate(problems):
            rs = cells.get((prob, name), [])
            if not rs:
                continue
            vals = [float(r.get("infeasible_task_plans") or 0) for r in rs]
            mean = float(np.mean(vals))
            rej.bar(xs[i], mean, width, color=color, edgecolor="black", linewidth=0.4)
            if len(vals) > 1:
                rej.vlines(xs[i], min(vals), max(vals), color="black", linewidth=0.8)
            total, p, m = (_mean(rs, k) for k in ("time_total", "time_prediction", "time_motion"))
            parts = (p, m, max(0.0, total - p - m))
            bottom = 0.0
            for (_, c), v in zip(TIME_PARTS, parts, strict=True):
                v = 0.0 if math.isnan(v) else v
                tim.bar(xs[i], v, width, bottom=bottom, color=c, edgecolor="black",
                        linewidth=0.4)
                bottom += v
            bad = _unsolved(rs)
            if bad:
                for ax, top in ((rej, max(vals)), (tim, bottom)):
                    ax.annotate(f"{bad} unsolved", (xs[i], top), ha="center", va="bottom",
                                fontsize=6, rotation=90, color="firebrick")
    ticks = [x - 0.4 + width * (j + 0.5) for j in range(len(bars))]
    for ax, label in ((rej, "rejected task plans (mean; line: range over seeds)"),
                      (tim, "seconds per run (mean)")):
        ax.set_xticks(np.concatenate(ticks), [b for b in bars for _ in problems], rotation=90,
                      fontsize=6)
        for i, prob in enumerate(problems):
            ax.text(x[i], -0.2, prob, transform=ax.get_xaxis_transform(), ha="center",
                    va="top", fontsize=8)
        ax.set_ylabel(label, fontsize=8)
        ax.set_ylim(0, ax.get_ylim()[1] * 1.18)
        ax.grid(axis="y", alpha=0.3)
        ax.set_axisbelow(True)
    tim.legend(handles=[Patch(color=c, label=n) for n, c in TIME_PARTS], fontsize=7, ncols=3,
               loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    n_seeds = max(len(v) for v in cells.values())
    fig.suptitle(f"{title}: {len(problems)} problems, up to {n_seeds} seeds each", fontsize=10)
    fig.tight_layout()
    fig.subplots_adjust(bottom=0.24, top=0.84)
    path = Path(out)
    fig.savefig(path, format="png")
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, help="the --json file of bench.tamp")
    ap.add_argument("--out", type=Path, required=True, help="PNG to write")
    ap.add_argument("--title", default="TAMP benchmark")
    args = ap.parse_args(argv)
    try:
        runs = json.loads(args.runs.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        print(f"{args.runs}: cannot read the runs: {exc}", file=sys.stderr)
        return 2
    if not isinstance(runs, list) or not all(isinstance(r, dict) and "problem" in r
                                             and "predictor" in r for r in runs):
        print(f"{args.runs}: expected the list of runs that bench.tamp --json writes",
              file=sys.stderr)
        return 2
    print(plot_runs(runs, args.out, args.title))
    return 0


if __name__ == "__main__":
    sys.exit(main())
