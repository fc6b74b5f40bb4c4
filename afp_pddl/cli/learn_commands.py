"""`afp-pddl train` and `afp-pddl evaluate`: AFP-Net training and test-set evaluation.

`train --data DIR --out MODEL` trains on a dataset directory (`afp-pddl dataset generate`),
validating on `--val DIR` or on a seeded split of DIR by scene seed, writes the best model
(by validation AUC) to MODEL and the resumable state to MODEL's `.last.pt` sibling after every
epoch; `--resume` continues from that. Per-epoch lines and the progress bar go to stderr; the
summary table goes to stdout.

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
from geometry.errors import InputError, Location

log = logging.getLogger(__name__)


def _int_list(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers, got {text!r}") from None
    if not values or any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive integers, got {text!r}")
    return values


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``train``, ``evaluate`` and ``calibrate`` to the ``afp-pddl`` command line."""
    _add_train_parser(subparsers)
    _add_evaluate_parser(subparsers)
    _add_calibrate_parser(subparsers)


def _add_train_parser(subparsers: argparse._SubParsersAction) -> None:
    """``train``: the data, the optimisation and the network shape."""
    from learn.config import TrainOptions

    d_opt = TrainOptions()
    tr = subparsers.add_parser(
        "train", help="train AFP-Net on a labelled dataset",
        description="Train AFP-Net (weighted BCE, Adam) on a dataset directory; keep the model "
                    "with the best validation ROC-AUC; stop early when it stops improving.")
    tr.add_argument("--data", type=Path, required=True, nargs="+", metavar="DIR",
                    help="training dataset; several are trained on together (e.g. 2-box and "
                         "5-box scenes), with one image shape and no shared scene seeds")
    tr.add_argument("--val", type=Path, metavar="DIR",
                    help="validation dataset (default: a split of --data by scene seed)")
    tr.add_argument("--val-fraction", type=float, default=0.1, metavar="F",
                    help="share of --data's scenes used for validation when --val is not given "
                         "(default 0.1)")
    tr.add_argument("--out", type=Path, required=True, metavar="MODEL",
                    help="where the best model goes (the resumable state goes to MODEL.last.pt)")
    tr.add_argument("--resume", type=Path, metavar="CKPT",
                    help="continue an interrupted run from its .last.pt file")
    tr.add_argument("--init-from", type=Path, metavar="CKPT",
                    help="start from a trained model's weights with a fresh optimizer and "
                         "epoch count; the network's shape is the checkpoint's, except that "
                         "--blocks may add blocks to a stage (they start as the identity, so "
                         "the grown net computes what the checkpoint did)")
    tr.add_argument("--revive", action="store_true",
                    help="with --init-from: re-initialise the checkpoint's dead blocks and "
                         "channels (weights that coupled weight decay drove to ~0; "
                         "learn.grow.revive), best with --decoupled-decay")
    tr.add_argument("--epochs", type=int, default=d_opt.epochs)
    tr.add_argument("--patience", type=int, default=d_opt.patience,
                    help=f"epochs without a better validation AUC before stopping "
                         f"(default {d_opt.patience})")
    tr.add_argument("--batch-size", type=int, default=d_opt.batch_size,
                    help="labelled actions per batch (default 128)")
    tr.add_argument("--lr", type=float, default=d_opt.lr)
    tr.add_argument("--weight-decay", type=float, default=d_opt.weight_decay)
    tr.add_argument("--decoupled-decay", action="store_true",
                    help="AdamW: apply the weight decay to the weights directly; by default it "
                         "is added to the gradient (Adam, as in the paper), which drives weights "
                         "without a loss gradient to zero within a few hundred steps")
    tr.add_argument("--seed", type=int, default=d_opt.seed)
    tr.add_argument("--threads", type=int, metavar="N",
                    help="torch threads (default: all cores)")
    tr.add_argument("--device", default="cpu", help="torch device, e.g. cpu or cuda")
    tr.add_argument("--max-minutes", type=float, metavar="M",
                    help="stop after the epoch that passes this time budget")
    _add_network_arguments(tr)
    tr.add_argument("--restart-lr", type=float, metavar="LR",
                    help="with --resume: continue at this learning rate with a fresh patience "
                         "count (e.g. after growing the data with more --scenes)")
    tr.add_argument("--lr-drop", type=float, default=1.0, metavar="F",
                    help="multiply the learning rate by F after each epoch without a better "
                         "validation AUC (default 1: a constant rate, as in the paper)")
    tr.add_argument("--augment-mirror", action="store_true",
                    help="mirror half of the images across the robot's x-z plane (left/right "
                         "views and grasps swapped with them)")
    tr.add_argument("--no-progress", action="store_true", help="no progress bar")
    tr.set_defaults(func=run_train)


def _add_network_arguments(tr: argparse.ArgumentParser) -> None:
    """The shape of the network `train` builds (ignored with --init-from or --resume)."""
    from learn.config import AFPNetConfig

    d_cfg = AFPNetConfig()
    tr.add_argument("--widths", type=_int_list, default=d_cfg.widths, metavar="W1,W2,...",
                    help=f"channels per ResNet stage (default "
                         f"{','.join(map(str, d_cfg.widths))})")
    tr.add_argument("--blocks", type=_int_list, default=None, metavar="B1,B2,...",
                    help="BasicBlocks per stage (default 1 each; with --init-from, the "
                         "checkpoint's)")
    tr.add_argument("--stem-width", type=int, default=d_cfg.stem_width)
    tr.add_argument("--stem-pool", action=argparse.BooleanOptionalAction,
                    default=d_cfg.stem_pool,
                    help="ResNet's 3x3/2 max-pool after the stem (default on: about 2x faster "
                         "training)")
    tr.add_argument("--coord-channels", action=argparse.BooleanOptionalAction,
                    default=d_cfg.coord_channels,
                    help="CoordConv: give the stem the pixel coordinates as 2 extra inputs")
    tr.add_argument("--latent-dim", type=int, default=d_cfg.latent_dim)
    tr.add_argument("--pose-dim", type=int, default=d_cfg.pose_dim, metavar="D",
                    help="also give the network the box pose (x, y, z, yaw) through an FC "
                         "layer of D units joined to the image latent (default 0: images "
                         "only, as in the paper)")
    tr.add_argument("--clearance-dim", type=int, default=d_cfg.clearance_dim, metavar="D",
                    help="also give the network the hand clearances of each grasp type "
                         "(geometry.clearance: how far the fingers, palm and wrist of its "
                         "nominal grasp are from anything) through an FC layer of D units "
                         "(default 0: none, as in the paper); with --init-from, a model "
                         "without them gets them, starting as the identity")
    tr.add_argument("--hidden", type=_int_list, default=d_cfg.hidden_dims, metavar="H1,H2",
                    help="MLP hidden sizes after the concatenation")
    tr.add_argument("--dropout", type=float, default=d_cfg.dropout)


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


def _small(manifest: dict) -> dict:
    """The scalar part of a dataset manifest (no per-scene lists), for checkpoint metadata."""
    out = {}
    for k, v in manifest.items():
        if isinstance(v, (str, int, float, bool)) or v is None or isinstance(v, dict) and all(
                isinstance(x, (str, int, float, bool)) or x is None for x in v.values()):
            out[k] = v
    return out


def _initial_network(path: Path, blocks: tuple[int, ...] | None, clearance_dim: int = 0,
                     revive: bool = False, seed: int = 0):
    """The network `--init-from` starts from (the checkpoint's, grown to `blocks` if given,
    given the hand clearances if `clearance_dim` > 0 and it takes none, its dead parts
    re-initialised with `revive`), the checkpoint's own blocks per stage and what `revive`
    re-initialised (None without it)."""
    from learn import checkpoint
    from learn.grow import add_clearance, grow

    model, _ = checkpoint.load(path)
    old = model.config.blocks
    if blocks is not None and tuple(blocks) != tuple(old):
        try:
            model = grow(model, tuple(blocks))
        except ValueError as exc:
            raise InputError(str(exc), Location(str(path)), key="--blocks") from None
    have = model.config.clearance_dim
    if clearance_dim > 0 and have == 0:
        model = add_clearance(model, clearance_dim)
    elif clearance_dim > 0 and clearance_dim != have:
        raise InputError(f"the model already takes hand clearances through {have} units, "
                         f"not {clearance_dim}", Location(str(path)), key="--clearance-dim")
    revived = None
    if revive:
        from learn.grow import revive as revive_dead

        model, revived = revive_dead(model, seed)
    return model, old, revived


def run_train(args: argparse.Namespace) -> int:
    """`afp-pddl train`, computing with subnormal floats flushed to zero.

    Weight decay drives many values into the subnormal range, where x86 arithmetic is many
    times slower (training steps from the default weights' last state ran 2.3x faster; see
    learn.checkpoint.flush_subnormal). The flag is per thread and reaches only the threads
    started after it is set, so it is set before anything else runs; it has no getter and is
    put back to torch's default (off) afterwards. (The training loop also zeroes subnormal
    weights and optimizer moments itself, which does not depend on the threads.)"""
    import torch

    torch.set_flush_denormal(True)
    try:
        return _run_train(args)
    finally:
        torch.set_flush_denormal(False)


@dataclass
class _TrainData:
    """The training and validation actions of `afp-pddl train`, and what the checkpoint
    records about where they came from."""

    data: Any
    name: str
    train_set: Any
    val_set: Any
    val_info: dict
    load_seconds: float
    local_extent: float


def _check_train_options(args: argparse.Namespace) -> None:
    """Reject option values that `train` cannot run with, before any data is loaded."""
    check_output("--out", args.out)
    if args.clearance_dim < 0:
        raise InputError(f"must be >= 0, got {args.clearance_dim}", key="--clearance-dim")
    for name in ("epochs", "patience", "batch_size"):
        if getattr(args, name) < 1:
            raise InputError(f"must be at least 1, got {getattr(args, name)}",
                             key="--" + name.replace("_", "-"))
    if not 0.0 < args.lr_drop <= 1.0:
        raise InputError(f"must lie in (0, 1], got {args.lr_drop}", key="--lr-drop")
    if args.restart_lr is not None and (args.resume is None or not args.restart_lr > 0):
        raise InputError("needs --resume and a positive learning rate, got "
                         f"{args.restart_lr}", key="--restart-lr")
    if args.revive and args.init_from is None:
        raise InputError("needs --init-from (the checkpoint whose dead parts to revive)",
                         key="--revive")
    if args.init_from is not None and args.resume is not None:
        raise InputError("--init-from starts a new run and --resume continues one: give one "
                         "of them", key="--init-from")


def _load_train_data(args: argparse.Namespace) -> _TrainData:
    """--data and --val (or a split of --data by scene seed), checked to share one local
    zoom."""
    from learn import dataset
    from learn.dataset import recorded_local_extent
    from learn.train import ActionSet, split_by_scene

    t0 = time.perf_counter()
    data = dataset.load_many(args.data)
    data_name = ",".join(map(str, args.data))
    val_data = None
    if args.val is not None:
        val_data = dataset.load(args.val)
        train_set = ActionSet.of(data, data_name)
        val_set = ActionSet.of(val_data, str(args.val))
        overlap = np.intersect1d(np.unique(data.item_scene), np.unique(val_data.item_scene))
        if overlap.size:
            log.warning("%d scene seeds are in both the training and the validation data",
                        overlap.size)
        val_info = {"val_data": str(args.val), "val_manifest": _small(val_data.manifest)}
    else:
        if not 0.0 < args.val_fraction < 1.0:
            raise InputError(f"must lie strictly between 0 and 1, got {args.val_fraction}",
                             key="--val-fraction")
        train_set, val_set = split_by_scene(data, args.val_fraction, args.seed, data_name)
        val_info = {"val_data": f"{args.val_fraction:g} of {data_name} by scene seed"}
    load_s = time.perf_counter() - t0
    local = recorded_local_extent(data.manifest, data_name)
    if val_data is not None and recorded_local_extent(val_data.manifest, args.val) != local:
        raise InputError(f"the validation data's local zoom differs from the training data's "
                         f"({local:g} m)", key="--val")
    return _TrainData(data, data_name, train_set, val_set, val_info, load_s, local)


def _network_config(args: argparse.Namespace, image_size: int, in_channels: int,
                    local: float):
    """The shape of a network trained from scratch, from the command line."""
    from learn.model import AFPNetConfig

    try:
        return AFPNetConfig(image_size=image_size, in_channels=in_channels, local_extent=local,
                            stem_width=args.stem_width,
                            stem_pool=args.stem_pool, coord_channels=args.coord_channels,
                            widths=args.widths, blocks=args.blocks or AFPNetConfig().blocks,
                            latent_dim=args.latent_dim, pose_dim=args.pose_dim,
                            clearance_dim=args.clearance_dim, hidden_dims=args.hidden,
                            dropout=args.dropout)
    except ValueError as exc:
        raise InputError(f"invalid network shape: {exc}", key="--widths") from None


def _print_history(res) -> None:
    """The epochs of a finished run as a table, its best epoch and where the files went."""
    print(f"{'epoch':>5} {'loss':>7} {'val_loss':>8} {'val_AUC':>7} {'val_F1':>6} "
          f"{'TPR':>5} {'TNR':>5} {'sec':>6} {'img/s':>6}")
    for e in res.history:
        mark = " *" if e.epoch == res.best_epoch else ""
        print(f"{e.epoch:>5} {e.loss:7.4f} {e.val_loss:8.4f} {e.val_auc:7.4f} {e.val_f1:6.4f} "
              f"{e.val_tpr:5.3f} {e.val_tnr:5.3f} {e.seconds:6.1f} {e.images_per_s:6.0f}{mark}")
    print(f"best epoch {res.best_epoch} (val AUC {res.best_auc:.4f}); {res.stop_reason}; "
          f"{res.seconds:.0f} s, peak RSS {res.peak_rss_mb:.0f} MB")
    print(f"model: {res.best_path}\nstate: {res.last_path}")


def _run_train(args: argparse.Namespace) -> int:
    from learn.train import TrainOptions, train

    _check_train_options(args)
    td = _load_train_data(args)
    data, data_name, train_set, val_set = td.data, td.name, td.train_set, td.val_set
    _, c, h, _ = train_set.images.shape
    local = td.local_extent
    initial = None
    if args.init_from is not None:
        initial, init_blocks, revived = _initial_network(args.init_from, args.blocks,
                                                         args.clearance_dim, args.revive,
                                                         args.seed)
        if revived is not None:
            print(f"revived blocks {revived['blocks']} and first-convolution channels "
                  f"{revived['channels']} (encoder stage index: count)", file=sys.stderr)
        if initial.config.local_extent != local:
            raise InputError(f"the model's local zoom is {initial.config.local_extent:g} m, "
                             f"{data_name}'s {local:g} m", Location(str(args.init_from)),
                             key="--init-from")
    config = None  # with --init-from or --resume the network's shape is the checkpoint's
    if initial is None and args.resume is None:
        config = _network_config(args, h, c, local)
    opts = TrainOptions(
        epochs=args.epochs, batch_size=args.batch_size, lr=args.lr,
        weight_decay=args.weight_decay, patience=args.patience, seed=args.seed,
        threads=args.threads, device=args.device, max_minutes=args.max_minutes,
        progress=not args.no_progress, augment_mirror=args.augment_mirror,
        lr_drop=args.lr_drop, restart_lr=args.restart_lr, decoupled_decay=args.decoupled_decay)
    parts = data.manifest.get("parts")
    train_manifest = ({"parts": [_small(m) for m in parts]} if parts is not None
                      else _small(data.manifest))
    meta = {"train_data": data_name, "train_manifest": train_manifest, **td.val_info,
            "load_seconds": td.load_seconds, "flush_denormal": True}
    if initial is not None:
        meta["init_from"] = {"path": str(args.init_from),
                             "blocks": list(init_blocks)}
        if revived is not None:
            meta["init_from"]["revived"] = {"blocks": revived["blocks"],
                                            "channels": {str(k): v for k, v
                                                         in revived["channels"].items()}}

    print(f"training on {len(train_set)} actions ({train_set.n_items()} images, "
          f"{100.0 * train_set.n_pos / len(train_set):.1f}% feasible), validating on "
          f"{len(val_set)} ({val_set.n_items()} images); threads "
          f"{opts.threads or os.cpu_count()}", file=sys.stderr)

    def on_epoch(e, improved: bool) -> None:
        print(f"epoch {e.epoch:3d}  loss {e.loss:.4f}  val loss {e.val_loss:.4f}  "
              f"AUC {e.val_auc:.4f}  F1 {e.val_f1:.4f}  TPR {e.val_tpr:.3f}  "
              f"TNR {e.val_tnr:.3f}  {e.seconds:6.1f} s  {e.images_per_s:6.0f} img/s"
              f"{'  *' if improved else ''}", file=sys.stderr, flush=True)

    try:
        res = train(train_set, val_set, args.out, config, opts, resume=args.resume, meta=meta,
                    on_epoch=on_epoch, initial=initial)
    except KeyboardInterrupt:
        from learn.train import last_path_for
        print(f"interrupted; resume with --resume {last_path_for(args.out)}", file=sys.stderr)
        raise
    _print_history(res)
    return ExitCode.OK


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
