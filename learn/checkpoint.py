"""AFP-Net checkpoints: a dict of tensors plus the network config and metadata as plain types,
written with `torch.save` and read back with `torch.load(weights_only=True)`, so loading a file
never runs code from it.

Layout of the saved dict:
    format: "afp-net"          version: 1
    config: AFPNetConfig.to_dict()
    state_dict: {name: tensor}
    meta: {...}                (plain types: what it was trained on, metrics, timings)
    checksum: {"sha256": hex}  (`state_digest` of state_dict, written by `save`)
    train_state: {...}         (optional: optimizer, epoch, RNG, for `train --resume`)

Every way a file can be wrong (missing, truncated, corrupt, not a checkpoint, another format
version, a config this code cannot build, missing/unexpected/mis-shaped weights, a weight that
is nan or infinite, weights whose bytes differ from their checksum) raises `InputError` naming
the file and what is wrong. A torch file's zip records carry no check that torch verifies, so
flipped bytes in a tensor would otherwise load silently; the checksum catches them. Files
written before the checksum existed load without it, their weights still checked to be finite.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import torch

from geometry.errors import InputError, Location
from learn.model import AFPNet, AFPNetConfig
from learn.weights_reader import (
    FORMAT,
    VERSION,
    check_checksum,
    check_names,
    check_payload,
    file_location,
)


def save(model: AFPNet, path: str | Path, extra: dict | None = None,
         train_state: dict | None = None) -> Path:
    """Write `model` (weights on CPU, its config) and `extra` metadata to `path` atomically.

    `extra` must hold plain types (str, int, float, bool, None, lists, dicts, tensors) so that it
    loads with `weights_only=True`. `train_state` is the resumable training state, kept apart
    from `meta` so that a deployed model need not carry it.
    """
    path = Path(path)
    payload: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "config": model.config.to_dict(),
        "state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "meta": dict(extra or {}),
    }
    payload["checksum"] = {"sha256": state_digest(payload["state_dict"])}
    if train_state is not None:
        payload["train_state"] = train_state
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(payload, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read(path: str | Path) -> dict:
    """The validated raw dict of a checkpoint (config, state_dict, meta, maybe train_state)."""
    path = Path(path)
    where = file_location(path)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    # torch raises RuntimeError, UnpicklingError, EOFError, ValueError, ... for bad files
    except Exception as exc:  # noqa: BLE001
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(
            f"not a readable AFP-Net checkpoint (truncated, corrupt or not a torch file): "
            f"{reason}", where) from None
    check_payload(payload, where)
    check_weights(payload, where)
    return payload


def state_digest(state_dict: dict) -> str:
    """The sha256 (hex) of a state dict's tensors: names in sorted order, each with its dtype,
    shape and raw bytes, so that any changed byte, shape or name changes it."""
    h = hashlib.sha256()
    for name in sorted(state_dict):
        t = state_dict[name].detach().cpu().contiguous()
        h.update(f"{name}\0{t.dtype}\0{tuple(t.shape)}\0".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes())
    return h.hexdigest()


def _non_finite(t: torch.Tensor) -> int:
    """How many of float tensor `t`'s values are nan or infinite. Counted with numpy: a torch op
    per tensor waits for torch's thread pool each time, which on a loaded machine made this
    check alone take 0.4 s for the packaged weights (numpy: 5 ms)."""
    t = t.detach().cpu().contiguous()
    if t.dtype in (torch.float16, torch.float32, torch.float64):
        return int(np.count_nonzero(~np.isfinite(t.numpy())))
    if t.dtype == torch.bfloat16:  # all exponent bits set: nan or inf
        return int(np.count_nonzero((t.view(torch.int16).numpy() & 0x7F80) == 0x7F80))
    return int((~torch.isfinite(t)).sum())


def check_weights(payload: dict, where: Location) -> None:
    """InputError unless every weight is a tensor, every float weight is finite and the
    tensors match the payload's checksum (when it has one: older files do not)."""
    state = payload["state_dict"]
    for name, t in state.items():
        if not isinstance(t, torch.Tensor):
            raise InputError(f"weight {name!r} is a {type(t).__name__}, not a tensor", where,
                             key="state_dict")
        if t.is_floating_point():
            bad = _non_finite(t)
            if bad:
                raise InputError(f"weight {name!r} has {bad} value(s) that are nan or "
                                 "infinite: the file is corrupt", where, key="state_dict")
    check_checksum(payload, lambda: state_digest(state), where)


def build(payload: dict, path: str | Path) -> AFPNet:
    """An AFPNet in eval mode with the weights of a `read` payload; strict about every key and
    shape."""
    where = Location(str(path))
    try:
        cfg = AFPNetConfig.from_dict(payload["config"])
    except (TypeError, ValueError) as exc:
        raise InputError(f"invalid network config: {exc}", where, key="config") from None
    model = AFPNet(cfg)
    given = payload["state_dict"]  # tensors: `read` checked them
    check_names(cfg, {k: tuple(t.shape) for k, t in given.items()}, where)
    for k, ref in model.state_dict().items():
        t = given[k]
        if not (t.dtype == ref.dtype or (t.is_floating_point() and ref.is_floating_point())):
            raise InputError(f"weight {k!r} has dtype {t.dtype}, expected {ref.dtype}", where,
                             key="state_dict")
    model.load_state_dict(given, strict=True)
    model.eval()
    return model


def load(path: str | Path) -> tuple[AFPNet, dict]:
    """(model in eval mode, meta) from a checkpoint file, for inference (subnormal weights are
    flushed to zero: `flush_subnormal`); InputError if anything is wrong."""
    payload = read(path)
    model = build(payload, path)
    flush_subnormal(model)
    return model, payload["meta"]


@torch.no_grad()
def flush_subnormal(model: torch.nn.Module) -> int:
    """Set every subnormal float (|x| < 1.2e-38) in the model's parameters and buffers to 0;
    returns how many there were.

    Weight decay drives unused weights into the subnormal range, and x86 CPUs compute with
    subnormal operands many times more slowly (bench/RESULTS.md, "Subnormal floats"). Zeroing
    them changes no output by more than about 1e-30. Done per model, not with
    `torch.set_flush_denormal`, which is process-wide state that a library cannot restore (and
    that reaches only threads started after it is set). `build` does not do it, so that a
    resumed run continues exactly."""
    return flush_subnormal_tensors((*model.parameters(), *model.buffers()))


@torch.no_grad()
def flush_subnormal_tensors(tensors) -> int:
    """`flush_subnormal` for any tensors (training also applies it to Adam's moments)."""
    n = 0
    for t in tensors:
        if t.is_floating_point():
            small = (t != 0) & (t.abs() < torch.finfo(t.dtype).tiny)
            k = int(small.sum())
            if k:
                t[small] = 0
                n += k
    return n


