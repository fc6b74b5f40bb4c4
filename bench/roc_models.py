"""ROC curves of several AFP-Net checkpoints on one labelled dataset, side by side.

    python -m bench.roc_models --data test --models default,small --out roc.png
    python -m bench.roc_models --data test --models default,runs/E.pt,runs/F.pt --out roc.png

Three panels (every action, picks, places), one curve per model with its ROC-AUC in the legend,
the models' predictions made as `afp-pddl evaluate` makes them (the checkpoint's recommended
mirror averaging). Prints one line per model and panel: the AUC and the number of actions.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

PANELS = ("all", "pick", "place")


def model_probs(model_name: str, data, actions, source: str) -> tuple[np.ndarray, tuple, tuple]:
    """The predicted feasibility of every action of `actions` by the named model, with the
    model's grasp and action orders."""
    from learn import checkpoint
    from learn.mirror import recommended
    from learn.predictor import resolve_model
    from learn.train import predict_logits, sigmoid

    model, meta = checkpoint.load(resolve_model(model_name))
    cfg = model.config
    if actions.images.shape[1:] != (cfg.in_channels, cfg.image_size, cfg.image_size):
        raise SystemExit(f"{model_name}: the model takes {cfg.in_channels}x{cfg.image_size}x"
                         f"{cfg.image_size} images, {source} has "
                         f"{'x'.join(map(str, actions.images.shape[1:]))}")
    probs = sigmoid(predict_logits(model, actions, mirror=recommended(meta)))
    return np.asarray(probs), tuple(cfg.grasp_order), tuple(cfg.action_order)


def curves_of(probs: np.ndarray, labels: np.ndarray, action: np.ndarray, grasps: tuple,
              kinds: tuple) -> dict[str, tuple[np.ndarray, np.ndarray, float, int]]:
    """Per panel with both classes present: (fpr, tpr, auc, n)."""
    from learn.metrics import roc_auc, roc_curve

    out = {}
    for panel in PANELS:
        sel = np.ones(len(labels), bool) if panel == "all" else \
            (action // len(grasps)) == kinds.index(panel)
        try:
            fpr, tpr, _ = roc_curve(probs[sel], labels[sel])
        except ValueError:
            continue
        out[panel] = (fpr, tpr, roc_auc(probs[sel], labels[sel]), int(sel.sum()))
    return out


def plot(per_model: dict[str, dict], out: str | Path, title: str) -> Path:
    """Write the panels side by side as a PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.0 * len(PANELS), 4.2), dpi=100)
    FigureCanvasAgg(fig)
    for i, panel in enumerate(PANELS):
        ax = fig.add_subplot(1, len(PANELS), i + 1)
        n = 0
        for name, curves in per_model.items():
            if panel in curves:
                fpr, tpr, auc, n = curves[panel]
                ax.plot(fpr, tpr, linewidth=1.4, label=f"{name} (AUC {auc:.3f})")
        ax.plot([0, 1], [0, 1], color="grey", linestyle=":", linewidth=1)
        ax.set(xlim=(0, 1), ylim=(0, 1.01), title=f"{panel} ({n} actions)",
               xlabel="false-feasible rate (1 - TNR)")
        if i == 0:
            ax.set_ylabel("true-feasible rate (TPR)")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(out)
    fig.savefig(path, format="png")
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="a labelled dataset directory")
    ap.add_argument("--models", default="default,small",
                    help="comma-separated checkpoints or packaged names (default, small)")
    ap.add_argument("--out", type=Path, required=True, help="PNG to write")
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: all)")
    args = ap.parse_args(argv)
    import torch

    from learn import dataset
    from learn.train import ActionSet

    torch.set_num_threads(max(1, args.threads or os.cpu_count() or 1))
    data = dataset.load(args.data)
    actions = ActionSet.of(data, str(args.data))
    labels, action = np.asarray(actions.label), np.asarray(actions.action)
    per_model = {}
    for name in (m for m in args.models.split(",") if m):
        probs, grasps, kinds = model_probs(name, data, actions, str(args.data))
        per_model[name] = curves_of(probs, labels, action, grasps, kinds)
        for panel, (_, _, auc, n) in per_model[name].items():
            print(f"{name:<20} {panel:<6} AUC {auc:.4f}  n {n}")
    print(plot(per_model, args.out, f"AFP-Net ROC on {args.data.name}"), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
