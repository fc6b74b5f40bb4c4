"""`afp-pddl train`: AFP-Net training.

`train --data DIR --out MODEL` trains on a dataset directory (`afp-pddl dataset generate`),
validating on `--val DIR` or on a seeded split of DIR by scene seed, writes the best model
(by validation AUC) to MODEL and the resumable state to MODEL's `.last.pt` sibling after every
epoch; `--resume` continues from that. `--init-from CKPT` starts a new run from a trained
model, grown (`--blocks`), given the hand clearances (`--clearance-dim`) or with its dead
parts revived (`--revive`). Per-epoch lines and the progress bar go to stderr; the summary
table goes to stdout.
"""

from __future__ import annotations

import argparse
import logging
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


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``train`` to the ``afp-pddl`` command line."""
    _add_train_parser(subparsers)


def _int_list(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers, got {text!r}") from None
    if not values or any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive integers, got {text!r}")
    return values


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
    from learn.config import HEADS, AFPNetConfig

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
    tr.add_argument("--head", choices=HEADS, default=d_cfg.head,
                    help="the decoder: action (the paper's, one logit per action) or "
                         "grasp_types (one pass gives all 12 logits of a box at a pose); with "
                         "--init-from a model with the other head, a fresh head of that kind "
                         "on the model's encoder, everything trained")


def _small(manifest: dict) -> dict:
    """The scalar part of a dataset manifest (no per-scene lists), for checkpoint metadata."""
    out = {}
    for k, v in manifest.items():
        if isinstance(v, (str, int, float, bool)) or v is None or isinstance(v, dict) and all(
                isinstance(x, (str, int, float, bool)) or x is None for x in v.values()):
            out[k] = v
    return out


def train_manifest(data) -> dict:
    """What a checkpoint records of its training data's manifest (of each part, when several
    datasets were loaded together)."""
    parts = data.manifest.get("parts")
    return {"parts": [_small(m) for m in parts]} if parts is not None else _small(data.manifest)


def _initial_network(path: Path, blocks: tuple[int, ...] | None, clearance_dim: int = 0,
                     revive: bool = False, seed: int = 0, head: str | None = None,
                     hidden: tuple[int, ...] | None = None):
    """The network `--init-from` starts from (the checkpoint's, grown to `blocks` if given,
    given the hand clearances if `clearance_dim` > 0 and it takes none, its dead parts
    re-initialised with `revive`, a fresh grasp-type head of `hidden` on its encoder if
    `head` is "grasp_types" and the checkpoint's is the action head), the checkpoint's own
    blocks per stage and what `revive` re-initialised (None without it)."""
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
    if head is not None and head != model.config.head:
        if head != "grasp_types":
            raise InputError(f"a {model.config.head!r} head cannot become an action head",
                             Location(str(path)), key="--head")
        from learn.config import HeadOptions
        from learn.head_training import student_of

        model = student_of(model, HeadOptions(hidden_dims=tuple(hidden or (256, 128)),
                                              seed=seed))
        for p in model.parameters():
            p.requires_grad_(True)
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
                            dropout=args.dropout, head=args.head)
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
        head = args.head if args.head != "action" else None  # the default keeps the model's
        initial, init_blocks, revived = _initial_network(args.init_from, args.blocks,
                                                         args.clearance_dim, args.revive,
                                                         args.seed, head, args.hidden)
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
    meta = {"train_data": data_name, "train_manifest": train_manifest(data), **td.val_info,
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
