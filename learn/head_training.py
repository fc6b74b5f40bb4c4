"""A grasp-type head (`AFPNetConfig.head = "grasp_types"`) fitted on a trained AFP-Net's frozen
encoder.

The head gives the 12 logits of a (box, pose) in one MLP pass (`learn.model`), where the paper's
head runs once per action. The encoder (images, pose and clearance codes) is the teacher's,
unchanged, so every latent is computed once per image and once per mirror image before the
first epoch, and an epoch of the head takes seconds on a CPU, where an epoch of the whole
network takes tens of minutes.

Targets: the labels, and the teacher's own probabilities for all 12 actions of every image
(knowledge distillation, Hinton et al. 2015): a dataset labels one to six actions of an image,
while the teacher's head, trained on far more data than a fine-tuning set holds (its manifest
says which), has a calibrated opinion on all of them. The loss is the mean binary cross entropy
on the labelled actions plus `HeadOptions.distill` times the mean cross entropy against the
teacher's probabilities on all 12. Training rows are the images and their mirror images (the
left and right grasps swapped, `learn.mirror`), as the teacher was trained; validation scores
mirror-averaged logits, as the planner predicts, and keeps the epoch with the best AUC.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import torch

from learn.config import HeadOptions
from learn.metrics import binary_metrics, roc_auc
from learn.mirror import mirror_actions, mirror_clearance, mirror_images, mirror_poses
from learn.model import AFPNet
from learn.train import ActionSet, sigmoid


@dataclass
class HeadEpoch:
    epoch: int
    loss: float
    val_loss: float
    val_auc: float
    val_f1: float
    seconds: float


@dataclass
class HeadFit:
    model: AFPNet
    history: list[HeadEpoch] = field(default_factory=list)
    best_epoch: int = 0
    best_auc: float = float("nan")
    latent_seconds: float = 0.0
    seconds: float = 0.0


def student_of(teacher: AFPNet, opts: HeadOptions) -> AFPNet:
    """A network with `teacher`'s encoders (weights copied, frozen) and a fresh grasp-type
    head of `opts.hidden_dims`."""
    cfg = replace(teacher.config, head="grasp_types", hidden_dims=tuple(opts.hidden_dims),
                  dropout=opts.dropout)
    torch.manual_seed(opts.seed)
    student = AFPNet(cfg)
    shared = {k: v for k, v in teacher.state_dict().items()
              if not k.startswith(("head.", "action_encoder."))}
    missing, unexpected = student.load_state_dict(shared, strict=False)
    fresh = {k for k in student.state_dict() if k.startswith("head.")} | (
        {"own_weight"} if student.own_weight is not None else set())
    if unexpected or set(missing) != fresh:
        raise ValueError(f"the teacher's encoders do not fit the student: missing {missing}, "
                         f"unexpected {unexpected}")
    for name, p in student.named_parameters():
        p.requires_grad_(name in fresh)
    return student


def latents(model: AFPNet, data: ActionSet, items: np.ndarray, mirror: bool,
            batch: int = 512) -> np.ndarray:
    """float32 (len(items), code_dim): `model.encode` of images `items` of `data` (their
    mirror images with `mirror`), eval mode, no grad."""
    c = model.config
    out = np.empty((items.size, c.code_dim), np.float32)
    model.eval()
    with torch.no_grad():
        for s in range(0, items.size, batch):
            chunk = items[s:s + batch]
            images = data.images[chunk]
            poses = data.poses(chunk) if c.pose_dim > 0 else None
            clear = data.clearances(chunk) if c.clearance_dim > 0 else None
            if mirror:
                images = mirror_images(images)
                poses = None if poses is None else mirror_poses(poses)
                clear = None if clear is None else mirror_clearance(clear)
            x = torch.from_numpy(np.ascontiguousarray(images)).float().div_(255.0)
            out[s:s + chunk.size] = model.encode(
                x, None if poses is None else torch.from_numpy(poses),
                None if clear is None else torch.from_numpy(clear)).numpy()
    return out


@dataclass
class _Rows:
    """Training rows: latents (N, code_dim), the teacher's probabilities (N, 12), labels and
    which of them are known (N, 12)."""

    z: torch.Tensor
    teacher: torch.Tensor
    label: torch.Tensor
    known: torch.Tensor


def _label_table(data: ActionSet, n_actions: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The distinct images of `data`, and per image (n, 12) labels and whether each is known."""
    items, inv = np.unique(data.item, return_inverse=True)
    label = np.zeros((items.size, n_actions), np.float32)
    known = np.zeros((items.size, n_actions), bool)
    a = data.action.astype(np.int64)
    label[inv, a] = data.label
    known[inv, a] = True
    return items, label, known


def _rows(teacher: AFPNet, data: ActionSet, batch: int) -> _Rows:
    """Every image of `data` and its mirror image, with the teacher's probabilities."""
    c = teacher.config
    items, label, known = _label_table(data, c.n_actions)
    swap = mirror_actions(np.arange(c.n_actions), c.grasp_order)
    z = np.concatenate([latents(teacher, data, items, False, batch),
                        latents(teacher, data, items, True, batch)])
    with torch.no_grad():
        t = torch.sigmoid(teacher.decode_all(torch.from_numpy(z)))
    # the mirror image's action swap[a] is the original's action a (swap is an involution)
    return _Rows(torch.from_numpy(z), t, torch.from_numpy(np.concatenate([label, label[:, swap]])),
                 torch.from_numpy(np.concatenate([known, known[:, swap]])))


def _mirror_averaged(student: AFPNet, z: torch.Tensor, zm: torch.Tensor,
                     swap: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        return (0.5 * (student.decode_all(z) + student.decode_all(zm)[:, swap])).numpy()


def fit_head(teacher: AFPNet, train: ActionSet, val: ActionSet, opts: HeadOptions | None = None,
             on_epoch: Callable[[HeadEpoch, bool], None] | None = None) -> HeadFit:
    """Fit a grasp-type head on `teacher`'s frozen encoders (see the module docstring); the
    returned model holds the weights of the epoch with the best validation AUC."""
    opts = opts or HeadOptions()
    t0 = time.perf_counter()
    teacher.eval()
    student = student_of(teacher, opts)
    rows = _rows(teacher, train, opts.eval_batch)
    c = teacher.config
    swap = mirror_actions(np.arange(c.n_actions), c.grasp_order)
    v_items, v_label, v_known = _label_table(val, c.n_actions)
    vz = torch.from_numpy(latents(teacher, val, v_items, False, opts.eval_batch))
    vzm = torch.from_numpy(latents(teacher, val, v_items, True, opts.eval_batch))
    fit = HeadFit(student, latent_seconds=time.perf_counter() - t0)
    params = [p for p in student.parameters() if p.requires_grad]
    optimizer = torch.optim.AdamW(params, lr=opts.lr, weight_decay=opts.weight_decay)
    bce = torch.nn.functional.binary_cross_entropy_with_logits
    best_state, since_best = None, 0
    n = rows.z.shape[0]
    for epoch in range(1, opts.epochs + 1):
        te = time.perf_counter()
        student.train()
        student.encoder.eval()  # frozen: its batch norms keep the teacher's statistics
        order = np.random.default_rng((opts.seed, epoch)).permutation(n)
        total, count = 0.0, 0
        for s in range(0, n, opts.batch_size):
            idx = torch.from_numpy(order[s:s + opts.batch_size])
            out = student.decode_all(rows.z[idx])
            known = rows.known[idx]
            loss = bce(out[known], rows.label[idx][known]) if known.any() else out.sum() * 0
            if opts.distill > 0:
                loss = loss + opts.distill * bce(out, rows.teacher[idx])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item() * len(idx)
            count += len(idx)
        student.eval()
        logits = _mirror_averaged(student, vz, vzm, swap)[v_known]
        labels = v_label[v_known]
        auc = roc_auc(logits, labels)
        m = binary_metrics(sigmoid(logits), labels)
        val_loss = float(bce(torch.from_numpy(logits), torch.from_numpy(labels)))
        e = HeadEpoch(epoch, total / max(count, 1), val_loss, auc, m.f1,
                      time.perf_counter() - te)
        fit.history.append(e)
        improved = not np.isfinite(fit.best_auc) or auc > fit.best_auc + 1e-5
        if improved:
            fit.best_epoch, fit.best_auc, since_best = epoch, auc, 0
            best_state = {k: v.clone() for k, v in student.state_dict().items()}
        else:
            since_best += 1
        if on_epoch is not None:
            on_epoch(e, improved)
        if since_best >= opts.patience:
            break
    if best_state is not None:
        student.load_state_dict(best_state)
    student.eval()
    for p in student.parameters():
        p.requires_grad_(True)
    fit.seconds = time.perf_counter() - t0
    return fit
