"""Training AFP-Net: weighted BCE, Adam, validation AUC each epoch, best checkpoint, early
stopping, seeded, resumable.

Batching: a batch is `batch_size` (128) labelled actions. Each epoch the *items* (one image per
(scene, box, pose)) are shuffled, their actions are laid out item after item, and the sequence
is cut into batches of 128 actions. Inside a batch every distinct image is encoded once and its
latent is decoded for each of its actions, so the encoder (the expensive part) runs ~128/k times
per batch for k actions per image, not 128 times. An item whose actions straddle two batches is
encoded in both, which is harmless.

Augmentation (opt-in, `augment_mirror`): half of each batch's images are replaced by the
mirror image of their scene across the robot's x-z plane, with their poses and actions
(`learn.mirror` says why that keeps the labels). Other flips (x -> -x) and rotations about z are
not used: the Panda's first joint does not turn all the way round and its base is not
front-back symmetric, so they do not preserve labels.

Determinism: the model is initialised from `torch.manual_seed(seed)`, the item order of epoch e
comes from `numpy.random.default_rng([seed, e])` (so it needs no saved state), and the torch RNG
(dropout) is saved with each resumable checkpoint. Same seed, same data, same thread count ->
same weights, also across an interruption and `resume`.
"""

from __future__ import annotations

import logging
import math
import os
import resource
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from geometry.errors import InputError, Location
from learn import checkpoint
from learn.config import N_CLEARANCE, TrainOptions
from learn.metrics import binary_metrics
from learn.mirror import mirror_actions, mirror_clearance, mirror_images, mirror_poses
from learn.model import AFPNet, AFPNetConfig

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ActionSet:
    """Labelled actions over an image array that is shared, never copied: action k asks
    whether `action[k]` is feasible for the scene-object image `images[item[k]]`."""

    images: np.ndarray  # uint8 (M, C, H, W), float value = x / 255
    item: np.ndarray    # int (K,) index into images
    action: np.ndarray  # int (K,) 0..11
    label: np.ndarray   # uint8 (K,) 1 feasible, 0 infeasible
    source: str = "<data>"
    pose: np.ndarray | None = None  # float32 (M, 4) box pose per image (x, y, z, yaw), if known
    clearance: np.ndarray | None = None  # float32 (M, 24) hand clearances per image, if known

    @classmethod
    def of(cls, data, source: str = "<data>") -> ActionSet:
        """From a `learn.dataset.LabelledSet` (or anything with the same four arrays, and
        optionally `item_pose` and `item_clearance`); checks dtypes, shapes and ranges and
        raises InputError naming `source` and the bad array."""
        pose = getattr(data, "item_pose", None)
        clearance = getattr(data, "item_clearance", None)
        s = cls(np.asarray(data.images), np.asarray(data.item), np.asarray(data.action),
                np.asarray(data.label), source,
                None if pose is None else np.asarray(pose, np.float32),
                None if clearance is None else np.asarray(clearance, np.float32))
        s.validate()
        return s

    def clearances(self, items: np.ndarray) -> np.ndarray:
        """float32 (n, 24): the hand clearances of images `items`; InputError when the data
        predates them."""
        if self.clearance is None:
            raise InputError("the model needs the hand clearances of every image "
                             "(item_clearance), and this data was made before them: add them "
                             "with `afp-pddl dataset reencode SRC OUT` (no action is checked "
                             "again)", Location(self.source), key="item_clearance")
        return self.clearance[items]

    def poses(self, items: np.ndarray) -> np.ndarray:
        """float32 (n, 4): the box poses of images `items`; InputError when the data has none."""
        if self.pose is None:
            raise InputError("the model needs the box pose of every image (item_pose), and "
                             "this data has none", Location(self.source), key="item_pose")
        return self.pose[items]

    def validate(self) -> None:
        where = Location(self.source)
        if self.images.dtype != np.uint8 or self.images.ndim != 4:
            raise InputError(f"images must be uint8 (M, C, H, W), got {self.images.dtype} "
                             f"{self.images.shape}", where, key="images")
        k = self.item.shape
        for name in ("item", "action", "label"):
            arr = getattr(self, name)
            if arr.ndim != 1 or arr.shape != k:
                raise InputError(f"{name} must be a 1-D array of {k[0]} entries, got shape "
                                 f"{arr.shape}", where, key=name)
        if k[0] == 0:
            raise InputError("no labelled actions", where, key="label")
        if self.item.min() < 0 or self.item.max() >= self.images.shape[0]:
            raise InputError(f"item indices must lie in [0, {self.images.shape[0]})", where,
                             key="item")
        if self.action.min() < 0 or self.action.max() > 11:
            raise InputError("action indices must lie in [0, 11]", where, key="action")
        if not np.isin(self.label, (0, 1)).all():
            raise InputError("labels must be 0 or 1", where, key="label")
        if self.pose is not None and self.pose.shape != (self.images.shape[0], 4):
            raise InputError(f"item_pose must be ({self.images.shape[0]}, 4), got "
                             f"{self.pose.shape}", where, key="item_pose")
        if self.clearance is not None and self.clearance.shape != (self.images.shape[0],
                                                                   N_CLEARANCE):
            raise InputError(f"item_clearance must be ({self.images.shape[0]}, {N_CLEARANCE}),"
                             f" got {self.clearance.shape}", where, key="item_clearance")

    def __len__(self) -> int:
        return int(self.item.shape[0])

    def select(self, rows: np.ndarray) -> ActionSet:
        """The actions `rows` (a boolean mask or indices), over the same image array."""
        return ActionSet(self.images, self.item[rows], self.action[rows], self.label[rows],
                         self.source, self.pose, self.clearance)

    @property
    def n_pos(self) -> int:
        return int(self.label.sum())

    def n_items(self) -> int:
        return int(np.unique(self.item).size)


def split_by_scene(data, val_fraction: float, seed: int, source: str = "<data>"
                   ) -> tuple[ActionSet, ActionSet]:
    """Train/validation split of a LabelledSet by scene seed (no scene on both sides): a
    seeded random `val_fraction` of the distinct scenes goes to validation."""
    if not 0.0 < val_fraction < 1.0:
        raise ValueError("val_fraction must lie strictly between 0 and 1")
    full = ActionSet.of(data, source)
    item_scene = np.asarray(data.item_scene)
    scenes = np.unique(item_scene)
    if scenes.size < 2:
        raise InputError(f"need at least 2 scenes to split by scene, found {scenes.size}",
                         Location(source), key="item_scene")
    n_val = min(max(1, round(val_fraction * scenes.size)), scenes.size - 1)
    rng = np.random.default_rng([seed, 0x5E7])
    val_scenes = rng.permutation(scenes)[:n_val]
    in_val = np.isin(item_scene[full.item], val_scenes)
    return full.select(~in_val), full.select(in_val)


@dataclass
class EpochLog:
    epoch: int  # 1-based
    loss: float
    val_loss: float
    val_auc: float
    val_f1: float
    val_tpr: float
    val_tnr: float
    seconds: float
    images_per_s: float

    def to_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict) -> EpochLog:
        return cls(**{k: (float("nan") if v is None else v) for k, v in d.items()})


@dataclass
class TrainResult:
    best_path: Path
    last_path: Path
    best_epoch: int
    best_auc: float
    history: list[EpochLog] = field(default_factory=list)
    stop_reason: str = ""
    seconds: float = 0.0
    peak_rss_mb: float = 0.0


def last_path_for(out: str | Path) -> Path:
    """Where the resumable state of a run writing `out` goes: `model.pt` -> `model.last.pt`."""
    out = Path(out)
    return out.with_name(out.stem + ".last" + (out.suffix or ".pt"))


def pos_weight_of(labels: np.ndarray) -> float:
    """Weight of the positive (feasible) class in the BCE: negatives / positives."""
    n_pos = int(np.sum(labels))
    n_neg = int(labels.size - n_pos)
    if n_pos == 0 or n_neg == 0:
        raise InputError(f"training data needs both classes, got {n_pos} feasible and "
                         f"{n_neg} infeasible actions", key="label")
    return n_neg / n_pos


def epoch_order(data: ActionSet, seed: int, epoch: int) -> np.ndarray:
    """Action rows of one epoch: items in a seeded random order, each item's actions together."""
    rng = np.random.default_rng([seed, epoch])
    rank = rng.permutation(data.images.shape[0])
    return np.argsort(rank[data.item], kind="stable")


def _tensor(a: np.ndarray | None, device) -> torch.Tensor | None:
    return None if a is None else torch.from_numpy(np.ascontiguousarray(a)).to(device)


def _batch_tensors(data: ActionSet, rows: np.ndarray, device: torch.device,
                   mirror_rng: np.random.Generator | None = None,
                   grasp_order: tuple[str, ...] = (), with_poses: bool = False,
                   with_clearance: bool = False):
    """Images (each distinct one once), their box poses and hand clearances (None unless
    asked for), the index of each action's image, actions, labels; with `mirror_rng`, each
    image is mirrored with probability 1/2 (its pose, clearances and actions with it)."""
    uniq, inv = np.unique(data.item[rows], return_inverse=True)
    inv = inv.reshape(-1)
    images = data.images[uniq]
    poses = data.poses(uniq) if with_poses else None
    clearance = data.clearances(uniq) if with_clearance else None
    actions = data.action[rows].astype(np.int64)
    if mirror_rng is not None:
        flip = mirror_rng.random(uniq.size) < 0.5
        images = images.copy()
        images[flip] = mirror_images(images[flip])
        if poses is not None:
            poses = np.where(flip[:, None], mirror_poses(poses), poses)
        if clearance is not None:
            clearance = np.where(flip[:, None], mirror_clearance(clearance), clearance)
        actions = np.where(flip[inv], mirror_actions(actions, grasp_order), actions)
    x = torch.from_numpy(images).to(device).float().div_(255.0)
    a = torch.from_numpy(actions).to(device)
    y = torch.from_numpy(data.label[rows].astype(np.float32)).to(device)
    return (x, _tensor(poses, device), _tensor(clearance, device),
            torch.from_numpy(inv).to(device), a, y)


@torch.no_grad()
def predict_logits(model: AFPNet, data: ActionSet, batch_images: int = 512,
                   device: str | torch.device = "cpu", mirror: bool = False) -> np.ndarray:
    """One logit per labelled action; every distinct image is encoded exactly once and
    decoded for all 12 actions (eval mode, no grad). The model's train/eval mode is restored.

    `mirror`: the mean of the logits of each image and of its mirror image (`learn.mirror`),
    with the mirrored image's left and right grasps swapped back; twice the encoder work."""
    was_training = model.training
    model.eval()
    try:
        items, inv = np.unique(data.item, return_inverse=True)
        table = np.empty((items.size, model.config.n_actions), dtype=np.float32)
        swap = mirror_actions(np.arange(model.config.n_actions), model.config.grasp_order)
        for start in range(0, items.size, batch_images):
            chunk = items[start:start + batch_images]
            images = data.images[chunk]
            poses = data.poses(chunk) if model.config.pose_dim > 0 else None
            clear = data.clearances(chunk) if model.config.clearance_dim > 0 else None
            table[start:start + chunk.size] = _logit_table(model, images, poses, clear, device)
            if mirror:
                m = _logit_table(model, mirror_images(images),
                                 None if poses is None else mirror_poses(poses),
                                 None if clear is None else mirror_clearance(clear), device)
                table[start:start + chunk.size] += m[:, swap]
                table[start:start + chunk.size] *= 0.5
        return table[inv.reshape(-1), data.action.astype(np.int64)]
    finally:
        model.train(was_training)


def _logit_table(model: AFPNet, images: np.ndarray, poses: np.ndarray | None,
                 clearance: np.ndarray | None, device: str | torch.device) -> np.ndarray:
    """(n, n_actions) logits of uint8 images (n, C, H, W), their float32 poses and hand
    clearances."""
    x = torch.from_numpy(images).to(device).float().div_(255.0)
    return model.decode_all(model.encode(x, _tensor(poses, device),
                                         _tensor(clearance, device))).cpu().numpy()


def sigmoid(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-np.asarray(x, dtype=np.float64)))


def _weighted_bce(logits: np.ndarray, labels: np.ndarray, pos_weight: float) -> float:
    z = torch.from_numpy(np.asarray(logits, dtype=np.float32))
    y = torch.from_numpy(labels.astype(np.float32))
    return float(torch.nn.functional.binary_cross_entropy_with_logits(
        z, y, pos_weight=torch.tensor(pos_weight)))


def train(train_set: ActionSet, val_set: ActionSet, out: str | Path,
          config: AFPNetConfig | None = None, options: TrainOptions | None = None,
          resume: str | Path | None = None, meta: dict | None = None,
          on_epoch: Callable[[EpochLog, bool], None] | None = None,
          initial: AFPNet | None = None) -> TrainResult:
    """Train on `train_set`, validate on `val_set` each epoch, write the best model (by
    validation AUC) to `out` and the resumable state to `last_path_for(out)` after every epoch.

    `config` defaults to AFPNetConfig with the image size and channels of the data. With
    `resume` (a `.last.pt` written by an earlier run) the model, optimizer, epoch counter, best
    so far and RNG state come from that file and `config` is ignored. `on_epoch(log, improved)`
    is called after each epoch (the CLI prints a line). Returns where things went and the
    per-epoch history.

    `initial`: start from this network's weights (for example a trained model, or one grown
    deeper by `learn.grow`) with a fresh optimizer and epoch count; `config` is then ignored.
    """
    if initial is not None and resume is not None:
        raise InputError("start either from a network or from a run's state, not both",
                         Location(str(resume)), key="resume")
    opts = options or TrainOptions()
    out = Path(out)
    last = last_path_for(out)
    device = torch.device(opts.device)
    old_threads = torch.get_num_threads()
    torch.set_num_threads(max(1, opts.threads or os.cpu_count() or 1))
    try:
        return _train(train_set, val_set, out, last, config, opts, resume, meta or {},
                      on_epoch, device, initial)
    finally:
        torch.set_num_threads(old_threads)


def _train(train_set, val_set, out, last, config, opts, resume, meta, on_epoch, device,
           initial) -> TrainResult:
    t_start = time.perf_counter()
    c, h, w = _image_shape(train_set, val_set)
    model, state, seed, meta = _start_model(train_set, config, opts, resume, meta, initial, c, h)
    cfg = model.config
    if (cfg.in_channels, cfg.image_size) != (c, h):
        raise InputError(f"the model takes {cfg.in_channels}x{cfg.image_size}x{cfg.image_size} "
                         f"images, the data has {c}x{h}x{w}", Location(train_set.source),
                         key="images")
    for part in (train_set, val_set):   # before any work: the data has what the model takes
        if cfg.pose_dim > 0:
            part.poses(part.item[:1])
        if cfg.clearance_dim > 0:
            part.clearances(part.item[:1])
    model.to(device)
    adam = torch.optim.AdamW if opts.decoupled_decay else torch.optim.Adam
    optimizer = adam(model.parameters(), lr=opts.lr, weight_decay=opts.weight_decay)
    pos_weight = pos_weight_of(train_set.label)
    if val_set.n_pos in (0, len(val_set)):
        log.warning("validation data has only one class: AUC is undefined")
    pw = torch.tensor(pos_weight, device=device)
    counts = {
        "train_actions": len(train_set), "train_feasible": train_set.n_pos,
        "train_images": train_set.n_items(), "val_actions": len(val_set),
        "val_feasible": val_set.n_pos, "val_images": val_set.n_items(),
    }
    run = _Run(seed, {**meta, "seed": seed, "options": asdict(opts), "pos_weight": pos_weight,
                      "counts": counts})
    if state is not None:
        run.resume(state, optimizer, opts)
        log.info("resuming %s at epoch %d (best AUC %.4f at epoch %d)", resume,
                 run.start_epoch + 1, run.best_auc, run.best_epoch)
    if run.start_epoch >= opts.epochs:
        run.stop_reason = "already trained for the requested epochs"
    elif run.bad_epochs >= opts.patience:
        run.stop_reason = "early stopping (already reached in the resumed run)"
    for epoch in range(run.start_epoch, opts.epochs):
        if run.bad_epochs >= opts.patience:
            break
        entry, improved = _epoch(model, optimizer, train_set, val_set, run, epoch, opts,
                                 device, pw, pos_weight)
        elapsed = run.elapsed0 + time.perf_counter() - t_start
        if improved:
            _save_state(model, run.best_state, out, run.best_meta(elapsed))
        checkpoint.save(model, last, extra=run.run_meta,
                        train_state=run.train_state(optimizer, epoch + 1, elapsed))
        log.info("epoch %d: loss %.4f, val loss %.4f, AUC %.4f, F1 %.4f, %.1f s%s",
                 entry.epoch, entry.loss, entry.val_loss, entry.val_auc, entry.val_f1,
                 entry.seconds, " (best)" if improved else "")
        if on_epoch is not None:
            on_epoch(entry, improved)
        if run.bad_epochs >= opts.patience:
            run.stop_reason = ("early stopping: no better validation AUC for "
                               f"{opts.patience} epochs")
            break
        if opts.max_minutes is not None and elapsed > 60.0 * opts.max_minutes:
            run.stop_reason = f"time budget of {opts.max_minutes} min reached"
            break
    elapsed = run.elapsed0 + time.perf_counter() - t_start
    if run.best_state is None:
        raise InputError("no epoch was trained (epochs must be at least 1)", key="epochs")
    _save_state(model, run.best_state, out, run.best_meta(elapsed))
    return TrainResult(best_path=out, last_path=last, best_epoch=run.best_epoch,
                       best_auc=run.best_auc, history=run.history, stop_reason=run.stop_reason,
                       seconds=elapsed, peak_rss_mb=_peak_rss_mb())


def _image_shape(train_set: ActionSet, val_set: ActionSet) -> tuple[int, int, int]:
    """(channels, height, width) of the training images, which must be square and the same
    as the validation images'."""
    _, c, h, w = train_set.images.shape
    if h != w:
        raise InputError(f"images must be square, got {h}x{w}", Location(train_set.source),
                         key="images")
    if val_set.images.shape[1:] != train_set.images.shape[1:]:
        raise InputError(f"validation images are {val_set.images.shape[1:]}, training images "
                         f"{train_set.images.shape[1:]}", Location(val_set.source), key="images")
    return c, h, w


def _start_model(train_set, config, opts, resume, meta, initial, c, h):
    """(model, training state to resume or None, seed, metadata) at the start of a run: from
    `resume`'s checkpoint (its RNG state restored), else a fresh or `initial`-weighted network
    built after seeding torch with the run's seed."""
    if resume is None:
        seed = opts.seed
        torch.manual_seed(seed)
        if initial is not None:
            model = AFPNet(initial.config)
            model.load_state_dict(initial.state_dict())
        else:
            model = AFPNet(config or AFPNetConfig(image_size=h, in_channels=c))
        return model, None, seed, meta
    payload = checkpoint.read(resume)
    state = payload.get("train_state")
    if not isinstance(state, dict):
        raise InputError("checkpoint has no training state to resume from (use the "
                         "'.last.pt' file that training writes beside the model)",
                         Location(str(resume)), key="train_state")
    model = checkpoint.build(payload, resume)
    # where the run's network came from stays recorded across resumes
    earlier = payload.get("meta") or {}
    meta = {**{k: earlier[k] for k in RUN_ORIGIN if k in earlier}, **meta}
    seed = int(state["seed"])
    if seed != opts.seed:
        log.warning("resuming with the checkpoint's seed %d, not %d", seed, opts.seed)
    torch.set_rng_state(state["torch_rng"])
    return model, state, seed, meta


@dataclass
class _Run:
    """What a training run carries from epoch to epoch (and saves to be resumed)."""

    seed: int
    run_meta: dict
    history: list[EpochLog] = field(default_factory=list)
    start_epoch: int = 0
    best_auc: float = -math.inf
    best_epoch: int = 0
    bad_epochs: int = 0
    elapsed0: float = 0.0
    best_state: dict | None = None
    stop_reason: str = "max epochs"

    def resume(self, state: dict, optimizer: torch.optim.Optimizer, opts: TrainOptions) -> None:
        """Continue from a saved `train_state` (a new `restart_lr` resets the patience)."""
        optimizer.load_state_dict(state["optimizer"])
        self.start_epoch = int(state["epoch"])
        self.best_auc = float(state["best_auc"])
        self.best_epoch = int(state["best_epoch"])
        self.bad_epochs = int(state["bad_epochs"])
        self.elapsed0 = float(state["elapsed"])
        self.history = [EpochLog.from_dict(d) for d in state["history"]]
        self.best_state = state["best_state_dict"]
        if opts.restart_lr is not None:
            for group in optimizer.param_groups:
                group["lr"] = opts.restart_lr
            self.bad_epochs = 0

    def train_state(self, optimizer: torch.optim.Optimizer, epoch_done: int,
                    elapsed: float) -> dict:
        return {
            "epoch": epoch_done, "seed": self.seed, "optimizer": optimizer.state_dict(),
            "torch_rng": torch.get_rng_state(), "best_auc": self.best_auc,
            "best_epoch": self.best_epoch, "bad_epochs": self.bad_epochs, "elapsed": elapsed,
            "history": [e.to_dict() for e in self.history], "best_state_dict": self.best_state,
        }

    def best_meta(self, elapsed: float) -> dict:
        best_log = next((e for e in self.history if e.epoch == self.best_epoch), None)
        return {**self.run_meta, "best_epoch": self.best_epoch, "best_val": best_log.to_dict()
                if best_log else None, "history": [e.to_dict() for e in self.history],
                "training_seconds": elapsed, "peak_rss_mb": _peak_rss_mb(),
                "stop_reason": self.stop_reason}


def _epoch(model, optimizer, train_set, val_set, run: _Run, epoch: int, opts: TrainOptions,
           device, pw: torch.Tensor, pos_weight: float) -> tuple[EpochLog, bool]:
    """Train one epoch, validate, and record it in `run` (the best weights when it improved,
    else one more bad epoch and the learning-rate drop). Returns its log and whether it
    improved."""
    t0 = time.perf_counter()
    model.train()
    total, n_images = _train_batches(model, optimizer, train_set, run.seed, epoch, opts, device,
                                     pw)
    train_seconds = time.perf_counter() - t0
    val_logits = predict_logits(model, val_set, opts.eval_batch, device)
    m = binary_metrics(sigmoid(val_logits), val_set.label)
    entry = EpochLog(
        epoch=epoch + 1, loss=total / len(train_set),
        val_loss=_weighted_bce(val_logits, val_set.label, pos_weight),
        val_auc=m.auc, val_f1=m.f1, val_tpr=m.tpr, val_tnr=m.tnr,
        seconds=time.perf_counter() - t0, images_per_s=n_images / max(train_seconds, 1e-9))
    run.history.append(entry)
    score = m.auc if not math.isnan(m.auc) else -entry.val_loss
    improved = score > run.best_auc + opts.min_delta
    if improved:
        run.best_auc, run.best_epoch, run.bad_epochs = score, epoch + 1, 0
        run.best_state = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
    else:
        run.bad_epochs += 1
        if opts.lr_drop != 1.0:  # the new lr is in the optimizer's state: resumes with it
            for group in optimizer.param_groups:
                group["lr"] *= opts.lr_drop
            log.info("learning rate now %.3g", optimizer.param_groups[0]["lr"])
    return entry, improved


def _train_batches(model, optimizer, train_set, seed: int, epoch: int, opts: TrainOptions,
                   device, pw: torch.Tensor) -> tuple[float, int]:
    """One pass over the training rows in the epoch's order: (sum of the per-row losses,
    images encoded)."""
    cfg = model.config
    order = epoch_order(train_set, seed, epoch)
    n_batches = math.ceil(len(train_set) / opts.batch_size)
    total, n_images = 0.0, 0
    bar = tqdm(range(n_batches), desc=f"epoch {epoch + 1}/{opts.epochs}", unit="batch",
               file=sys.stderr, disable=not opts.progress, leave=False, dynamic_ncols=True)
    for b in bar:
        rows = order[b * opts.batch_size:(b + 1) * opts.batch_size]
        mirror_rng = (np.random.default_rng([seed, epoch, b, 0x313])
                      if opts.augment_mirror else None)
        x, p, cl, inv, a, y = _batch_tensors(train_set, rows, device, mirror_rng,
                                             cfg.grasp_order, cfg.pose_dim > 0,
                                             cfg.clearance_dim > 0)
        logits = model.decode(model.encode(x, p, cl)[inv], a)
        loss = torch.nn.functional.binary_cross_entropy_with_logits(logits, y, pos_weight=pw)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        if b % FLUSH_EVERY == 0:
            _flush_subnormal(model, optimizer)
        batch_loss = float(loss.detach())
        total += batch_loss * rows.size
        n_images += x.shape[0]
        if b % 20 == 0:
            bar.set_postfix(loss=f"{batch_loss:.4f}")
    bar.close()
    return total, n_images


# Metadata of a run's first start that a resumed run keeps (its own options are its own).
RUN_ORIGIN = ("init_from",)

# Batches between two zeroings of the subnormal floats in the weights and in Adam's moments.
# Weight decay and Adam's decaying averages drive unused values there, and x86 CPUs compute
# with subnormal operands many times more slowly (bench/RESULTS.md, "Subnormal floats").
# `afp-pddl train` turns on `torch.set_flush_denormal`, but that reaches only threads started
# after it is set; zeroing them here works whatever the threads' floating-point state. It is
# part of the seeded, deterministic step sequence, so a resumed run still continues exactly.
FLUSH_EVERY = 20


def _flush_subnormal(model: AFPNet, optimizer: torch.optim.Optimizer) -> int:
    moments = (v for st in optimizer.state.values() for v in st.values()
               if isinstance(v, torch.Tensor) and v.dim() > 0)
    return (checkpoint.flush_subnormal_tensors(model.parameters())
            + checkpoint.flush_subnormal_tensors(moments))


def _save_state(model: AFPNet, state_dict: dict, path: Path, meta: dict) -> None:
    """Save `state_dict` (for example the best epoch's) under `model`'s config."""
    snapshot = AFPNet(model.config)
    snapshot.load_state_dict(state_dict)
    checkpoint.save(snapshot, path, extra=meta)


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
