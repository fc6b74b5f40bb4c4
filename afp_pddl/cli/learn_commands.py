"""`afp-pddl evaluate` and `afp-pddl calibrate`: AFP-Net's test-set evaluation and its
calibration (`afp-pddl train` is `afp_pddl.cli.train_command`).

`evaluate --data DIR [--model M] [--out DIR]` prints the quality table (all actions, per action
kind, per grasp type, per placement type of the place targets, and the share of each
infeasibility reason that is caught) and the expected calibration error on stdout; with `--out`
it also writes `metrics.json`, `roc.png` and `reliability.png`. Without `--model` it uses the
packaged default weights. It applies the checkpoint's calibration (Platt or temperature), as the
planner does.

`calibrate --model M --data VAL --out M2 [--method platt|temperature]` fits a calibration on
validation data (`learn.calibrate`; Platt scaling by default) and writes M with it in its
metadata.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.outputs import check_output
from afp_pddl.cli.train_command import _small
from geometry.errors import InputError, Location

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``evaluate`` and ``calibrate`` to the ``afp-pddl`` command line."""
    _add_evaluate_parser(subparsers)
    _add_calibrate_parser(subparsers)


def _add_evaluate_parser(subparsers: argparse._SubParsersAction) -> None:
    """``evaluate``: the model, the test data and where the metrics go."""
    ev = subparsers.add_parser(
        "evaluate", help="test-set quality of an AFP-Net model",
        description="F1, ROC-AUC, TPR (true-feasible rate), TNR (true-infeasible rate) and the "
                    "confusion matrix at a threshold, per action kind, grasp type and placement "
                    "type; optionally metrics.json and roc.png.")
    ev.add_argument("--model", metavar="M",
                    help="checkpoint, or a packaged name: default (the default) or small "
                         "(faster, slightly less accurate)")
    ev.add_argument("--data", type=Path, required=True, metavar="DIR", help="test dataset")
    ev.add_argument("--out", type=Path, metavar="DIR", help="write metrics.json and roc.png here")
    ev.add_argument("--threshold", type=float, default=0.5)
    ev.add_argument("--threads", type=int, metavar="N", help="torch threads (default: all)")
    _add_mirror_argument(ev)
    ev.add_argument("--calibration", action=argparse.BooleanOptionalAction, default=True,
                    help="apply the checkpoint's calibration (Platt or temperature) to the "
                         "logits, as the planner's predictor does (default: yes, when it has "
                         "one)")
    ev.set_defaults(func=run_evaluate)


def _add_mirror_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mirror", action=argparse.BooleanOptionalAction, default=None,
                   help="average each logit with the mirrored scene's, as the planner's "
                        "predictor does (default: yes for a model trained with "
                        "--augment-mirror)")


def _add_calibrate_parser(subparsers: argparse._SubParsersAction) -> None:
    """``calibrate``: the model, the validation data and the calibrated checkpoint."""
    ca = subparsers.add_parser(
        "calibrate", help="fit a calibration to an AFP-Net model's probabilities",
        description="Fit Platt scaling (p = sigmoid(a logit + b)) or one temperature T "
                    "(p = sigmoid(logit / T)) that minimises the negative log-likelihood of a "
                    "validation dataset's labels, and write the model with it in its "
                    "metadata; the planner's predictor and `evaluate` apply it. The weights "
                    "are not changed.")
    ca.add_argument("--model", metavar="M",
                    help="checkpoint, or a packaged name (default: the default weights)")
    ca.add_argument("--data", type=Path, required=True, metavar="DIR",
                    help="validation dataset (not the test set, not the training data)")
    ca.add_argument("--out", type=Path, required=True, metavar="MODEL",
                    help="the calibrated checkpoint (may be --model itself)")
    ca.add_argument("--method", choices=("platt", "temperature"), default="platt",
                    help="platt: a scale and an offset (default; corrects a bias towards one "
                         "class too); temperature: a scale only")
    ca.add_argument("--threads", type=int, metavar="N", help="torch threads (default: all)")
    _add_mirror_argument(ca)
    ca.set_defaults(func=run_calibrate)


@dataclass
class _Logits:
    """A model's logits on a dataset's labelled actions, as the planner's predictor computes
    them (mirror averaging as asked), before any calibration."""

    model_path: Path
    model: Any
    meta: dict
    data: Any
    actions: Any
    mirror: bool
    logits: np.ndarray
    seconds: float


def _model_logits(args: argparse.Namespace) -> _Logits:
    """Load --model and --data (checked to fit each other) and compute the logits."""
    import torch

    from learn import checkpoint, dataset
    from learn.dataset import recorded_local_extent
    from learn.mirror import recommended
    from learn.predictor import resolve_model
    from learn.train import ActionSet, predict_logits

    model_path = resolve_model(args.model)
    model, meta = checkpoint.load(model_path)
    data = dataset.load(args.data)
    s = ActionSet.of(data, str(args.data))
    cfg = model.config
    if s.images.shape[1:] != (cfg.in_channels, cfg.image_size, cfg.image_size):
        raise InputError(f"the model takes {cfg.in_channels}x{cfg.image_size}x{cfg.image_size} "
                         f"images, the data has {'x'.join(map(str, s.images.shape[1:]))}",
                         key="--data")
    data_local = recorded_local_extent(data.manifest, args.data)
    if data_local != cfg.local_extent:
        raise InputError(f"the model's images have a local zoom of {cfg.local_extent:g} m, the "
                         f"data's {data_local:g} m", key="--data")
    before = torch.get_num_threads()
    torch.set_num_threads(max(1, args.threads or os.cpu_count() or 1))
    try:
        t0 = time.perf_counter()
        mirror = recommended(meta) if args.mirror is None else args.mirror
        logits = predict_logits(model, s, mirror=mirror)
        seconds = time.perf_counter() - t0
    finally:
        torch.set_num_threads(before)
    return _Logits(model_path, model, meta, data, s, mirror, logits, seconds)


def run_evaluate(args: argparse.Namespace) -> int:
    from learn.calibrate import NO_CALIBRATION, calibration_of
    from learn.metrics import (
        breakdown,
        calibration,
        format_table,
        plot_reliability,
        plot_roc,
        roc_curve,
    )

    check_output("--out", args.out, directory=True)
    ev = _model_logits(args)
    model_path, meta, data, s, mirror, seconds = (ev.model_path, ev.meta, ev.data, ev.actions,
                                                  ev.mirror, ev.seconds)
    cfg = ev.model.config
    calib = calibration_of(meta, model_path) if args.calibration else NO_CALIBRATION
    probs = calib.probabilities(ev.logits)
    rows = breakdown(probs, s.label, s.action, cfg.grasp_order, cfg.action_order,
                     args.threshold)
    rows.update(_placement_rows(data, s, probs, args.threshold))
    cal = calibration(probs, s.label)
    print(f"model {model_path}  data {args.data}  threshold {args.threshold:g}  "
          f"mirror {'on' if mirror else 'off'}  calibration {calib.describe()}  {len(s)} "
          f"actions, {s.n_items()} images, {seconds:.1f} s")
    print(format_table(rows))
    print(f"\ncalibration (15 bins): ECE {cal.ece:.4f}  MCE {cal.mce:.4f}")
    caught = _reason_recall(data, probs, args.threshold)
    if caught:
        print("\ninfeasible actions predicted infeasible, per reason:")
        width = max(len(r) for r in caught)
        for r, (n, share) in caught.items():
            print(f"  {r:<{width}}  {n:>7}  {share:6.3f}")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        report = {
            "model": str(model_path), "data": str(args.data), "threshold": args.threshold,
            "mirror": mirror, "seconds": seconds, "rows": {k: m.to_dict() for k, m in rows.items()},
            "calibration": calib.to_dict(),
            "temperature": calib.temperature if calib.method != "platt" else None,
            **{k: None if math.isnan(v) else v
                                           for k, v in (("ece", cal.ece), ("mce", cal.mce))},
            "reason_recall": {r: {"n": n, "tnr": v} for r, (n, v) in caught.items()},
            "model_meta": {k: v for k, v in meta.items() if k != "history"},
        }
        (args.out / "metrics.json").write_text(json.dumps(report, indent=2, default=_json_default)
                                               + "\n", encoding="utf-8")
        curves = {}
        for name in ("all", *cfg.action_order):
            sel = slice(None) if name == "all" else \
                (s.action // len(cfg.grasp_order)) == cfg.action_order.index(name)
            try:
                fpr, tpr, _ = roc_curve(probs[sel], s.label[sel])
            except ValueError:
                continue
            auc = rows[name].auc
            curves[f"{name} (AUC {auc:.3f})"] = (fpr, tpr)
        if curves:
            plot_roc(curves, args.out / "roc.png", title=f"AFP-Net ROC: {args.data.name}")
        plot_reliability({f"calibration {calib.describe()}": cal},
                         args.out / "reliability.png",
                         title=f"AFP-Net reliability: {args.data.name}")
        print(f"\nwrote {args.out / 'metrics.json'}, {args.out / 'roc.png'} and "
              f"{args.out / 'reliability.png'}", file=sys.stderr)
    return ExitCode.OK


def run_calibrate(args: argparse.Namespace) -> int:
    """`afp-pddl calibrate`: fit `--method` on the raw logits (any calibration the model has
    is replaced), print it with the NLL, ECE and MCE before and after, write the checkpoint."""
    from learn.calibrate import calibration_meta, fit_report, write_calibrated

    check_output("--out", args.out)
    ev = _model_logits(args)
    try:
        fit = fit_report(ev.logits, ev.actions.label, args.method)
    except ValueError as exc:
        raise InputError(str(exc), Location(str(args.data)), key="--data") from None
    meta = calibration_meta(fit, str(args.data), _small(ev.data.manifest), ev.mirror)
    write_calibrated(ev.model_path, args.out, meta)
    print(f"model {ev.model_path}  data {args.data}  mirror {'on' if ev.mirror else 'off'}  "
          f"{fit.n} actions, {ev.seconds:.1f} s")
    c = fit.calibration
    print(f"temperature {c.temperature:.4f}" if c.method == "temperature" else
          f"platt a {c.a:.4f}  b {c.b:.4f}  (p = sigmoid(a logit + b))")
    print(f"{'':8} {'NLL':>7} {'ECE':>7} {'MCE':>7}")
    print(f"{'before':8} {fit.nll_before:7.4f} {fit.ece_before:7.4f} {fit.mce_before:7.4f}")
    print(f"{'after':8} {fit.nll_after:7.4f} {fit.ece_after:7.4f} {fit.mce_after:7.4f}")
    print(f"wrote {args.out}", file=sys.stderr)
    return ExitCode.OK


def _placement_rows(data, s, probs, threshold: float) -> dict:
    """Place actions per placement type of their target (random, near, under), when the data
    set records it."""
    from learn.metrics import binary_metrics

    placement = getattr(data, "item_placement", None)
    if placement is None:
        return {}
    try:
        from learn.scene_sampler import PLACEMENT_ORDER
        names = [getattr(p, "value", str(p)) for p in PLACEMENT_ORDER]
    except ImportError:
        names = []
    per_action = np.asarray(placement)[s.item]
    rows = {}
    for code in sorted(set(per_action.tolist()) - {-1}):
        sel = per_action == code
        name = names[code] if code < len(names) else f"placement {code}"
        rows[f"place:{name}"] = binary_metrics(probs[sel], s.label[sel], threshold)
    return rows


def _reason_recall(data, probs, threshold: float) -> dict[str, tuple[int, float]]:
    """For each infeasibility reason: how many labels have it, and the share predicted
    infeasible (the TNR restricted to that reason)."""
    reason = np.asarray(data.reason)
    out = {}
    for i, r in enumerate(data.reasons):
        sel = reason == i
        n = int(sel.sum())
        if n:
            out[r] = (n, float((probs[sel] < threshold).mean()))
    return out


def _json_default(x):
    if isinstance(x, float) and math.isnan(x):
        return None
    if isinstance(x, np.generic):
        return x.item()
    return str(x)
