"""Read an AFP-Net checkpoint (`learn.checkpoint`'s torch file) into numpy arrays, without torch.

A torch file is a zip archive: `<name>/data.pkl`, a pickle whose tensors refer by key to raw
little-endian storages `<name>/data/<key>`. The pickle is read by an unpickler that knows only
the handful of names a checkpoint uses (the tensor rebuild function, the storage types,
OrderedDict) and refuses every other, so reading a file never runs code from it, as
`torch.load(weights_only=True)` does not.

Every check of `learn.checkpoint.read` holds here too, with the same messages: format and
version, the config, every weight present with its shape, finite, and equal to the file's
checksum (`learn.checkpoint.state_digest`, computed the same way over the same bytes).
"""

from __future__ import annotations

import hashlib
import io
import pickle
import zipfile
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from geometry.errors import InputError, Location
from learn.config import CLEARANCE_PER_GRASP, N_CLEARANCE, AFPNetConfig
from learn.numpy_net import N_POSE_FEATURES

FORMAT = "afp-net"
VERSION = 1

_DTYPES = {
    "FloatStorage": (np.float32, "torch.float32"),
    "DoubleStorage": (np.float64, "torch.float64"),
    "HalfStorage": (np.float16, "torch.float16"),
    "LongStorage": (np.int64, "torch.int64"),
    "IntStorage": (np.int32, "torch.int32"),
    "ShortStorage": (np.int16, "torch.int16"),
    "CharStorage": (np.int8, "torch.int8"),
    "ByteStorage": (np.uint8, "torch.uint8"),
    "BoolStorage": (np.bool_, "torch.bool"),
}


@dataclass(frozen=True)
class _StorageType:
    name: str


@dataclass(frozen=True)
class Weights:
    """A checkpoint read without torch: its config, weights (numpy, by name, with torch's
    dtype names for the checksum) and metadata."""

    config: AFPNetConfig
    state: dict[str, np.ndarray]
    meta: dict


class _Unpickler(pickle.Unpickler):
    """Builds numpy arrays where the pickle rebuilds tensors; refuses any other global."""

    def __init__(self, data: bytes, archive: zipfile.ZipFile, prefix: str) -> None:
        super().__init__(io.BytesIO(data))
        self.archive, self.prefix = archive, prefix
        self.storages: dict[str, np.ndarray] = {}
        self.torch_dtypes: dict[int, str] = {}

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return self._rebuild
        if (module, name) == ("collections", "OrderedDict"):
            return OrderedDict
        if module == "torch" and name in _DTYPES:
            return _StorageType(name)
        raise pickle.UnpicklingError(f"refusing to load {module}.{name}")

    def persistent_load(self, pid: Any) -> Any:
        if not (isinstance(pid, tuple) and len(pid) == 5 and pid[0] == "storage"
                and isinstance(pid[1], _StorageType)):
            raise pickle.UnpicklingError(f"unexpected persistent id {pid!r:.80}")
        kind, key, numel = pid[1], str(pid[2]), int(pid[4])
        if key not in self.storages:
            dtype = np.dtype(_DTYPES[kind.name][0]).newbyteorder("<")
            raw = self.archive.read(f"{self.prefix}data/{key}")
            if len(raw) < numel * dtype.itemsize:
                raise pickle.UnpicklingError(f"storage {key} holds {len(raw)} bytes, "
                                             f"{numel} values need {numel * dtype.itemsize}")
            self.storages[key] = np.frombuffer(raw, dtype, count=numel)
        return (kind.name, self.storages[key])

    def _rebuild(self, storage, offset, size, stride, *_rest) -> np.ndarray:
        kind, flat = storage
        item = flat.dtype.itemsize
        if not size:
            arr = flat[offset:offset + 1].reshape(())
        else:
            arr = np.lib.stride_tricks.as_strided(
                flat[offset:], tuple(size), tuple(s * item for s in stride), writeable=False)
        arr = np.array(arr, dtype=flat.dtype.newbyteorder("="))  # own, native, contiguous
        self.torch_dtypes[id(arr)] = _DTYPES[kind][1]
        return arr


def file_location(path: Path) -> Location:
    """The location of checkpoint `path` for messages; InputError if it is not a file."""
    where = Location(str(path))
    if not path.is_file():
        raise InputError("checkpoint file not found" if not path.exists()
                         else "checkpoint path is not a file", where)
    return where


def read_arrays(path: str | Path) -> Weights:
    """The checked config, weights and metadata of a checkpoint; InputError naming the file
    and what is wrong otherwise."""
    path = Path(path)
    where = file_location(path)
    try:
        with zipfile.ZipFile(path) as archive:
            pkl = [n for n in archive.namelist() if n.endswith("/data.pkl") or n == "data.pkl"]
            if len(pkl) != 1:
                raise pickle.UnpicklingError("no single data.pkl in the archive")
            prefix = pkl[0][:-len("data.pkl")]
            unpickler = _Unpickler(archive.read(pkl[0]), archive, prefix)
            payload = unpickler.load()
    except zipfile.BadZipFile as exc:
        if "CRC" not in str(exc):
            raise InputError("not a readable AFP-Net checkpoint (truncated, corrupt or not a "
                             f"torch file): {exc}", where) from None
        raise InputError(f"the weights do not match their checksum ({exc}): the file is "
                         "corrupt", where, key="checksum") from None
    except Exception as exc:  # noqa: BLE001 - zip, zlib, pickle and I/O errors alike
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(
            f"not a readable AFP-Net checkpoint (truncated, corrupt or not a torch file): "
            f"{reason}", where) from None
    check_payload(payload, where)
    try:
        config = AFPNetConfig.from_dict(payload["config"])
    except (TypeError, ValueError) as exc:
        raise InputError(f"invalid network config: {exc}", where, key="config") from None
    state = payload["state_dict"]
    dtypes = {}
    for name, arr in state.items():
        if not isinstance(arr, np.ndarray):
            raise InputError(f"weight {name!r} is a {type(arr).__name__}, not a tensor", where,
                             key="state_dict")
        dtypes[name] = unpickler.torch_dtypes[id(arr)]
    _check_weights(payload, dtypes, where)
    check_names(config, {k: tuple(v.shape) for k, v in state.items()}, where)
    return Weights(config, {k: _flush_subnormal(v) for k, v in state.items()}, payload["meta"])


def check_payload(payload: Any, where: Location) -> None:
    """InputError unless `payload` is a dict of this format and version with a config, a
    state dict and metadata (shared with `learn.checkpoint.read`)."""
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        got = (f"a {type(payload).__name__}" if not isinstance(payload, dict)
               else f"a dict with keys {sorted(map(str, payload))[:6]}")
        raise InputError(
            f"not an AFP-Net checkpoint: expected a dict with format={FORMAT!r}, got {got}",
            where, key="format")
    if payload.get("version") != VERSION:
        raise InputError(
            f"unsupported checkpoint version {payload.get('version')!r}; this code reads "
            f"version {VERSION}", where, key="version")
    for key in ("config", "state_dict", "meta"):
        if not isinstance(payload.get(key), dict):
            raise InputError(f"missing or malformed {key!r} (expected a dict)", where, key=key)


def digest(state: dict[str, np.ndarray], dtypes: dict[str, str]) -> str:
    """`learn.checkpoint.state_digest` of the same weights: names sorted, each with its torch
    dtype name, shape and raw bytes."""
    h = hashlib.sha256()
    for name in sorted(state):
        arr = state[name]  # tobytes() is C order; ascontiguousarray would make a 0-d array 1-d
        h.update(f"{name}\0{dtypes[name]}\0{tuple(arr.shape)}\0".encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def _check_weights(payload: dict, dtypes: dict[str, str], where: Location) -> None:
    state = payload["state_dict"]
    for name, arr in state.items():
        if arr.dtype.kind == "f":
            bad = int(np.count_nonzero(~np.isfinite(arr)))
            if bad:
                raise InputError(f"weight {name!r} has {bad} value(s) that are nan or "
                                 "infinite: the file is corrupt", where, key="state_dict")
    check_checksum(payload, lambda: digest(state, dtypes), where)


def check_checksum(payload: dict, compute: Callable[[], str], where: Location) -> None:
    """InputError unless the payload's checksum (if it has one: older files do not) equals
    `compute()`, the digest of its weights (shared with `learn.checkpoint`)."""
    if "checksum" not in payload:
        return
    want = payload["checksum"]
    if not isinstance(want, dict) or not isinstance(want.get("sha256"), str):
        raise InputError("malformed checksum (expected {'sha256': hex digest})", where,
                         key="checksum")
    got = compute()
    if got != want["sha256"]:
        raise InputError(f"the weights do not match their checksum (sha256 {got[:16]}..., "
                         f"the file says {want['sha256'][:16]}...): the file is corrupt",
                         where, key="checksum")


def expected_shapes(c: AFPNetConfig) -> dict[str, tuple[int, ...]]:
    """The name and shape of every weight and buffer of `AFPNet(c)`'s state dict."""
    shapes: dict[str, tuple[int, ...]] = {}

    def conv(name: str, c_out: int, c_in: int, k: int) -> None:
        shapes[f"{name}.weight"] = (c_out, c_in, k, k)

    def bn(name: str, n: int) -> None:
        for w in ("weight", "bias", "running_mean", "running_var"):
            shapes[f"{name}.{w}"] = (n,)
        shapes[f"{name}.num_batches_tracked"] = ()

    def dense(name: str, n_in: int, n_out: int) -> None:
        shapes[f"{name}.weight"], shapes[f"{name}.bias"] = (n_out, n_in), (n_out,)

    conv("encoder.stem.0", c.stem_width, c.in_channels + (2 if c.coord_channels else 0),
         c.stem_kernel)
    bn("encoder.stem.1", c.stem_width)
    i, width = 0, c.stem_width
    for s, (out, n) in enumerate(zip(c.widths, c.blocks, strict=True)):
        for j in range(n):
            p, stride = f"encoder.stages.{i}", 2 if (s > 0 and j == 0) else 1
            conv(f"{p}.conv1", out, width, 3)
            bn(f"{p}.bn1", out)
            conv(f"{p}.conv2", out, out, 3)
            bn(f"{p}.bn2", out)
            if stride != 1 or width != out:
                conv(f"{p}.shortcut.0", out, width, 1)
                bn(f"{p}.shortcut.1", out)
            i, width = i + 1, out
    dense("encoder.fc", width * c.feature_map_size() ** 2, c.latent_dim)
    if c.pose_dim > 0:
        dense("pose_encoder.0", N_POSE_FEATURES, c.pose_dim)
    if c.clearance_dim > 0:
        dense("clearance_encoder.0", N_CLEARANCE, c.clearance_dim)
    if c.head == "action":
        dense("action_encoder.0", c.n_actions, c.action_dim)
    elif c.clearance_dim > 0:
        shapes["own_weight"] = (c.n_actions, 2 * CLEARANCE_PER_GRASP)
    width, n_out = c.head_widths
    for k, h in enumerate((*c.hidden_dims, n_out)):
        dense(f"head.{3 * k + 1}", width, h)
        width = h
    return shapes


def check_names(c: AFPNetConfig, shapes: dict[str, tuple[int, ...]], where: Location) -> None:
    """InputError unless the weights' names and `shapes` are those of `AFPNet(c)` (shared
    with `learn.checkpoint.build`)."""
    expected = expected_shapes(c)
    missing = [k for k in expected if k not in shapes]
    unexpected = [k for k in shapes if k not in expected]
    if missing or unexpected:
        parts = []
        if missing:
            parts.append(f"missing weights {_names(missing)}")
        if unexpected:
            parts.append(f"unexpected weights {_names(unexpected)}")
        raise InputError("weights do not match the config: " + "; ".join(parts), where,
                         key="state_dict")
    for k, shape in expected.items():
        if tuple(shapes[k]) != shape:
            raise InputError(f"weight {k!r} has shape {tuple(shapes[k])}, the config "
                             f"needs {shape}", where, key="state_dict")


def _flush_subnormal(arr: np.ndarray) -> np.ndarray:
    """`arr` with subnormal floats set to 0 (`learn.checkpoint.flush_subnormal` says why)."""
    if arr.dtype.kind != "f":
        return arr
    small = (arr != 0) & (np.abs(arr) < np.finfo(arr.dtype).tiny)
    if small.any():
        arr = arr.copy()
        arr[small] = 0
    return arr


def _names(keys: list[str], limit: int = 4) -> str:
    shown = ", ".join(repr(k) for k in keys[:limit])
    return shown + (f" and {len(keys) - limit} more" if len(keys) > limit else "")
