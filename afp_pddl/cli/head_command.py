"""`afp-pddl train-head`: a grasp-type head on a trained AFP-Net's frozen encoder.

`train-head --teacher CKPT --data DIR... --val DIR --out MODEL` fits the one-pass head of
`learn.head_training` (all 12 logits of a (box, pose) at once) on the teacher's encoders,
against the labels and the teacher's own probabilities, keeps the epoch with the best
validation AUC and writes MODEL. Fit its calibration afterwards with `afp-pddl calibrate`.
Per-epoch lines go to stderr; the summary goes to stdout.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict
from pathlib import Path

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.outputs import check_output
from afp_pddl.cli.train_command import _int_list, _small, train_manifest
from geometry.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``train-head`` to the ``afp-pddl`` command line."""
    from learn.config import HeadOptions

    d = HeadOptions()
    p = subparsers.add_parser(
        "train-head", help="fit a one-pass grasp-type head on a trained model's encoder",
        description="Fit a grasp-type head (all 12 logits of a box at a pose in one pass) on "
                    "a trained AFP-Net's frozen encoder, against the labels of the data and "
                    "the teacher's own probabilities; keep the epoch with the best validation "
                    "ROC-AUC (mirror-averaged, as the planner predicts).")
    p.add_argument("--teacher", default=None, metavar="M",
                   help="the trained checkpoint whose encoder the head uses, or a packaged "
                        "name (default: the default weights)")
    p.add_argument("--data", type=Path, required=True, nargs="+", metavar="DIR",
                   help="training datasets (`afp-pddl dataset generate`)")
    p.add_argument("--val", type=Path, required=True, metavar="DIR",
                   help="validation dataset (not the test set, not the training data)")
    p.add_argument("--out", type=Path, required=True, metavar="MODEL",
                   help="where the model with the fitted head goes")
    p.add_argument("--hidden", type=_int_list, default=d.hidden_dims, metavar="H,H",
                   help="the head's hidden layer widths (default "
                        f"{','.join(map(str, d.hidden_dims))})")
    p.add_argument("--distill", type=float, default=d.distill, metavar="W",
                   help="weight of the cross entropy against the teacher's probabilities of "
                        f"all 12 actions (default {d.distill:g}; 0: the labels alone)")
    p.add_argument("--epochs", type=int, default=d.epochs)
    p.add_argument("--patience", type=int, default=d.patience,
                   help=f"epochs without a better validation AUC before stopping "
                        f"(default {d.patience})")
    p.add_argument("--lr", type=float, default=d.lr)
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--threads", type=int, metavar="N", help="torch threads (default: all)")
    p.set_defaults(func=run_train_head)


def run_train_head(args: argparse.Namespace) -> int:
    import torch

    from learn import checkpoint, dataset
    from learn.config import HeadOptions
    from learn.head_training import fit_head
    from learn.predictor import resolve_model
    from learn.train import ActionSet

    check_output("--out", args.out)
    for name in ("epochs", "patience"):
        if getattr(args, name) < 1:
            raise InputError(f"must be at least 1, got {getattr(args, name)}", key=f"--{name}")
    if not args.distill >= 0:
        raise InputError(f"must be >= 0, got {args.distill}", key="--distill")
    if args.threads is not None:
        torch.set_num_threads(max(1, args.threads))
    teacher_path = resolve_model(args.teacher)
    teacher, teacher_meta = checkpoint.load(teacher_path)
    if teacher.config.head != "action":
        raise InputError("the teacher must have the paper's action head, not "
                         f"{teacher.config.head!r}", key="--teacher")
    data = dataset.load_many(args.data)
    val = dataset.load(args.val)
    name = ",".join(map(str, args.data))
    train_set, val_set = ActionSet.of(data, name), ActionSet.of(val, str(args.val))
    opts = HeadOptions(hidden_dims=tuple(args.hidden), distill=args.distill,
                       epochs=args.epochs, patience=args.patience, lr=args.lr, seed=args.seed)
    print(f"fitting a grasp-type head on {teacher_path}'s encoder: {len(train_set)} actions "
          f"({train_set.n_items()} images, and their mirror images), validating on "
          f"{len(val_set)}", file=sys.stderr)

    def on_epoch(e, improved: bool) -> None:
        print(f"epoch {e.epoch:3d}  loss {e.loss:.4f}  val loss {e.val_loss:.4f}  "
              f"AUC {e.val_auc:.4f}  F1 {e.val_f1:.4f}  {e.seconds:5.1f} s"
              f"{'  *' if improved else ''}", file=sys.stderr, flush=True)

    fit = fit_head(teacher, train_set, val_set, opts, on_epoch)
    meta = {
        "train_data": name,
        "train_manifest": train_manifest(data),
        "val_data": str(args.val), "val_manifest": _small(val.manifest),
        "teacher": {"path": str(teacher_path),
                    "state_dict_sha256": checkpoint.read(teacher_path).get("checksum", {})
                    .get("sha256"),
                    "trained_on": teacher_meta.get("train_data")},
        # the head saw every image and its mirror image, as --augment-mirror trains
        "options": {"augment_mirror": True,
                    "head": {k: list(v) if isinstance(v, tuple) else v
                             for k, v in asdict(opts).items()}},
        "best_epoch_by_val_auc": fit.best_epoch,
        "history": [asdict(e) for e in fit.history],
        "latent_seconds": fit.latent_seconds, "seconds": fit.seconds,
    }
    checkpoint.save(fit.model, args.out, meta)
    print(f"best epoch {fit.best_epoch} (val AUC {fit.best_auc:.4f}); {fit.seconds:.0f} s "
          f"({fit.latent_seconds:.0f} s of them computing the latents)")
    print(f"model: {args.out} (fit its calibration with `afp-pddl calibrate --model {args.out} "
          f"--data VAL --out ...`)")
    return ExitCode.OK
