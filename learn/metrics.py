"""Classifier quality, in numpy only: F1, ROC-AUC (ties handled), TPR, TNR, confusion matrix,
broken down per action kind and per grasp type; calibration (ECE, MCE); a printable table, an
ROC curve PNG and a reliability diagram PNG.

Conventions: label 1 = feasible (the positive class), 0 = infeasible. TPR is the paper's
"true-feasible rate" (recall of feasible actions), TNR its "true-infeasible rate". A metric that
is undefined on the given data (AUC with one class only, TPR without positives, ...) is NaN,
shown as "-" in tables; it is never silently 0 or 1.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np


def _as_arrays(scores, labels) -> tuple[np.ndarray, np.ndarray]:
    s = np.asarray(scores, dtype=np.float64).ravel()
    y = np.asarray(labels).ravel()
    if s.shape != y.shape:
        raise ValueError(f"{s.size} scores but {y.size} labels")
    if y.size and not np.isin(y, (0, 1)).all():
        raise ValueError("labels must be 0 or 1")
    return s, y.astype(bool)


def _midranks(x: np.ndarray) -> np.ndarray:
    """1-based ranks of `x` in ascending order, tied values sharing the mean of their ranks."""
    order = np.argsort(x, kind="mergesort")
    xs = x[order]
    # Start index of each run of equal values, and the run each sorted element belongs to.
    starts = np.flatnonzero(np.r_[True, xs[1:] != xs[:-1]])
    ends = np.r_[starts[1:], xs.size]
    run_rank = (starts + 1 + ends) / 2.0  # mean of ranks starts+1 .. ends
    run_of = np.repeat(np.arange(starts.size), ends - starts)
    ranks = np.empty(x.size, dtype=np.float64)
    ranks[order] = run_rank[run_of]
    return ranks


def roc_auc(scores, labels) -> float:
    """Probability that a random positive scores above a random negative, ties counting 1/2.

    Computed from midranks (the Mann-Whitney U statistic) in O(n log n). NaN when one class is
    missing.
    """
    s, y = _as_arrays(scores, labels)
    n_pos = int(y.sum())
    n_neg = y.size - n_pos
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    ranks = _midranks(s)
    u = ranks[y].sum() - n_pos * (n_pos + 1) / 2.0
    return float(u / (n_pos * n_neg))


def roc_curve(scores, labels) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(fpr, tpr, thresholds): one point per distinct score (predict positive if score >=
    threshold), from (0, 0) at threshold +inf to (1, 1). The trapezoidal area under it equals
    `roc_auc` (tied scores give a diagonal segment). Raises ValueError if a class is missing."""
    s, y = _as_arrays(scores, labels)
    n_pos = int(y.sum())
    n_neg = y.size - n_pos
    if n_pos == 0 or n_neg == 0:
        raise ValueError("an ROC curve needs both feasible and infeasible examples")
    order = np.argsort(-s, kind="mergesort")
    s_sorted, y_sorted = s[order], y[order]
    last_of_run = np.r_[s_sorted[1:] != s_sorted[:-1], True]
    tp = np.cumsum(y_sorted)[last_of_run]
    fp = np.cumsum(~y_sorted)[last_of_run]
    fpr = np.r_[0.0, fp / n_neg]
    tpr = np.r_[0.0, tp / n_pos]
    thresholds = np.r_[np.inf, s_sorted[last_of_run]]
    return fpr, tpr, thresholds


def _ratio(num: float, den: float) -> float:
    return float(num / den) if den else float("nan")


@dataclass(frozen=True)
class BinaryMetrics:
    """Quality on one set of labelled actions; `confusion` is [[TN, FP], [FN, TP]]
    (rows: true infeasible/feasible, columns: predicted infeasible/feasible)."""

    n: int
    n_pos: int
    f1: float
    auc: float
    tpr: float
    tnr: float
    precision: float
    accuracy: float
    confusion: tuple[tuple[int, int], tuple[int, int]]

    def to_dict(self) -> dict:
        d = asdict(self)
        d["confusion"] = [list(r) for r in self.confusion]
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}


def binary_metrics(probs, labels, threshold: float = 0.5) -> BinaryMetrics:
    """All metrics at `threshold` (predicted feasible iff prob >= threshold), plus AUC."""
    p, y = _as_arrays(probs, labels)
    pred = p >= threshold
    tp = int((pred & y).sum())
    fp = int((pred & ~y).sum())
    fn = int((~pred & y).sum())
    tn = int((~pred & ~y).sum())
    return BinaryMetrics(
        n=int(y.size),
        n_pos=int(y.sum()),
        f1=_ratio(2 * tp, 2 * tp + fp + fn),
        auc=roc_auc(p, y),
        tpr=_ratio(tp, tp + fn),
        tnr=_ratio(tn, tn + fp),
        precision=_ratio(tp, tp + fp),
        accuracy=_ratio(tp + tn, y.size),
        confusion=((tn, fp), (fn, tp)),
    )


def breakdown(
    probs,
    labels,
    actions,
    grasp_order: tuple[str, ...],
    action_order: tuple[str, ...] = ("pick", "place"),
    threshold: float = 0.5,
) -> dict[str, BinaryMetrics]:
    """Metrics on all actions, per action kind ("pick", "place") and per grasp type, keyed by
    name in that order. `actions` are indices in the kind-major 12-action order."""
    p, y = _as_arrays(probs, labels)
    a = np.asarray(actions).ravel()
    if a.shape != p.shape:
        raise ValueError(f"{a.size} actions but {p.size} scores")
    n_g = len(grasp_order)
    rows = {"all": binary_metrics(p, y, threshold)}
    for k, kind in enumerate(action_order):
        sel = a // n_g == k
        rows[kind] = binary_metrics(p[sel], y[sel], threshold)
    for g, grasp in enumerate(grasp_order):
        sel = a % n_g == g
        rows[grasp] = binary_metrics(p[sel], y[sel], threshold)
    return rows


def format_table(rows: dict[str, BinaryMetrics]) -> str:
    """A fixed-width text table, one line per row of `breakdown`."""

    def f(x: float) -> str:
        return "    -" if math.isnan(x) else f"{x:5.3f}"

    w = max([8, *(len(name) for name in rows)])
    head = (f"{'subset':<{w}} {'n':>7} {'feas%':>6} {'F1':>5} {'AUC':>5} {'TPR':>5} {'TNR':>5} "
            f"{'prec':>5} {'acc':>5}   TN / FP / FN / TP")
    lines = [head, "-" * len(head)]
    for name, m in rows.items():
        (tn, fp), (fn, tp) = m.confusion
        share = 100.0 * m.n_pos / m.n if m.n else float("nan")
        share_s = "     -" if math.isnan(share) else f"{share:6.1f}"
        lines.append(
            f"{name:<{w}} {m.n:>7} {share_s} {f(m.f1)} {f(m.auc)} {f(m.tpr)} {f(m.tnr)} "
            f"{f(m.precision)} {f(m.accuracy)}   {tn} / {fp} / {fn} / {tp}"
        )
    return "\n".join(lines)


def plot_roc(curves: dict[str, tuple[np.ndarray, np.ndarray]], path: str | Path,
             title: str = "AFP-Net ROC") -> Path:
    """Write an ROC plot (one line per named (fpr, tpr) curve) as PNG, with the Agg backend."""
    # The Agg canvas directly, without pyplot: no global backend switch, no display needed.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 5), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for name, (fpr, tpr) in curves.items():
        ax.plot(fpr, tpr, label=name, linewidth=1.5)
    ax.plot([0, 1], [0, 1], color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel("false-feasible rate (1 - TNR)")
    ax.set_ylabel("true-feasible rate (TPR)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.01)
    ax.set_title(title)
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path


@dataclass(frozen=True)
class Calibration:
    """How far predicted probabilities are from observed frequencies, over equal-width bins of
    the predicted probability of "feasible" (bin b holds p in [b/k, (b+1)/k), the last one
    also p = 1).

    `ece`: the expected calibration error, sum over bins of (share of actions in the bin) x
    |fraction feasible - mean p|; `mce`: the largest such gap over non-empty bins. Per bin:
    `count`, `mean_p` and `frac_pos` (NaN where a bin is empty)."""

    ece: float
    mce: float
    edges: np.ndarray
    count: np.ndarray
    mean_p: np.ndarray
    frac_pos: np.ndarray


def calibration(probs, labels, n_bins: int = 15) -> Calibration:
    """ECE and MCE of probabilities `probs` of the positive class against 0/1 `labels`, in
    `n_bins` equal-width bins (15 by default, the usual choice). NaN without data; a
    probability outside [0, 1] raises ValueError."""
    if n_bins < 1:
        raise ValueError("n_bins must be at least 1")
    p, y = _as_arrays(probs, labels)
    if p.size and not ((p >= 0.0) & (p <= 1.0)).all():
        raise ValueError("probabilities must lie in [0, 1]")
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    which = np.minimum((p * n_bins).astype(np.int64), n_bins - 1)
    count = np.bincount(which, minlength=n_bins).astype(np.int64)
    sum_p = np.bincount(which, weights=p, minlength=n_bins)
    sum_y = np.bincount(which, weights=y.astype(np.float64), minlength=n_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_p = np.where(count > 0, sum_p / np.maximum(count, 1), np.nan)
        frac_pos = np.where(count > 0, sum_y / np.maximum(count, 1), np.nan)
    if not p.size:
        return Calibration(float("nan"), float("nan"), edges, count, mean_p, frac_pos)
    # |sum_y - sum_p| / n per bin: the share of the bin times its gap, without a division
    gap = np.abs(sum_y - sum_p)
    filled = count > 0
    ece = float(gap.sum() / p.size)
    mce = float((gap[filled] / count[filled]).max())
    return Calibration(min(ece, 1.0), min(mce, 1.0), edges, count, mean_p, frac_pos)


def expected_calibration_error(probs, labels, n_bins: int = 15) -> float:
    """`calibration(probs, labels, n_bins).ece`."""
    return calibration(probs, labels, n_bins).ece


def plot_reliability(curves: dict[str, Calibration], path: str | Path,
                     title: str = "AFP-Net reliability") -> Path:
    """Write a reliability diagram as PNG: for each named `Calibration`, the fraction of
    feasible actions against the mean predicted p per non-empty bin (the diagonal is perfect
    calibration), and below it how many actions fall in each bin (log scale)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 6.5), dpi=100)
    FigureCanvasAgg(fig)
    ax, hist = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    ax.plot([0, 1], [0, 1], color="grey", linestyle=":", linewidth=1)
    for name, c in curves.items():
        ok = c.count > 0
        ax.plot(c.mean_p[ok], c.frac_pos[ok], marker="o", markersize=3, linewidth=1.5,
                label=f"{name} (ECE {c.ece:.3f})")
        centers = 0.5 * (c.edges[:-1] + c.edges[1:])
        hist.step(centers, np.maximum(c.count, 0.5), where="mid", linewidth=1)
    ax.set_ylabel("fraction feasible")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.01)
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    hist.set_yscale("log")
    hist.set_xlabel("predicted p (feasible)")
    hist.set_ylabel("actions")
    hist.grid(alpha=0.3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path
