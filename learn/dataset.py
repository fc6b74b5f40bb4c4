"""Dataset files: shards of labelled scenes and the reader that training and evaluation use.

A dataset directory holds `manifest.json` and shards `shard-00000.npz`, `shard-00001.npz`, ...
Each shard covers a fixed run of scenes and is an ordinary `.npz` (readable with `numpy.load`,
no pickles) whose members, in this fixed order, are:

    images          uint8 (M, 10, H, W)  encodings (`geometry.encoding.encode`), float = x / 255
    item            int32 (K,)   per label: index into this shard's images
    action          int8  (K,)   0..11, `geometry.grasp_types.action_index` order
    label           uint8 (K,)   1 feasible, 0 infeasible
    reason          int8  (K,)   index into `reasons`, -1 for feasible
    reasons         str   (R,)   the infeasibility reasons of this shard, sorted
    item_scene      int64 (M,)   scene seed of each image
    item_box        int8  (M,)   index of the box in its scene
    item_kind       int8  (M,)   0 pick (box at its current pose), 1 place (box at a target)
    item_placement  int8  (M,)   target's placement type (`learn.scene_sampler.PLACEMENT_ORDER`
                                 index), -1 for a pick item
    item_pose       float32 (M, 4)  the box pose the masks show: x, y, z, yaw
    scene_seeds     int64 (S,)   every scene of the shard (also those without labels)
    meta            uint8 (B,)   UTF-8 JSON: format version, dataset seed, shard index, n_boxes,
                                 image size, first scene index

Shards are byte-reproducible: the zip is written by hand with fixed member order, a fixed date
and fixed attributes (what `np.savez` does not give), and nothing time-dependent goes into a
shard (timings live in the manifest). Every file is written atomically (a temporary file in the
same directory, then `os.replace`), so a reader or a rerun never sees half a shard.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import tempfile
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geometry.errors import InputError, Location
from learn.config import N_CLEARANCE
from learn.labels import ShardPart
from learn.shard_check import (
    SHARD_NAME,
    Damage,
    ShardCheck,
    checksum_problem,
    has_checksum,
    zip_problem,
)

log = logging.getLogger(__name__)

FORMAT_VERSION = 1
MANIFEST = "manifest.json"
ZIP_DATE = (1980, 1, 1, 0, 0, 0)

# member name -> (dtype, number of dimensions)
MEMBERS: dict[str, tuple[str, int]] = {
    "images": ("uint8", 4),
    "item": ("int32", 1),
    "action": ("int8", 1),
    "label": ("uint8", 1),
    "reason": ("int8", 1),
    "reasons": ("U", 1),
    "item_scene": ("int64", 1),
    "item_box": ("int8", 1),
    "item_kind": ("int8", 1),
    "item_placement": ("int8", 1),
    "item_pose": ("float32", 2),
    "scene_seeds": ("int64", 1),
    "meta": ("uint8", 1),
}
OPTIONAL: dict[str, tuple[str, int]] = {
    "item_clearance": ("float32", 2),
}
"""Members that datasets made before them lack (`dataset reencode` adds them)."""
READ_ERRORS = (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError, zlib.error)
"""What numpy and zipfile raise on a truncated, garbled or deflate-corrupt shard."""


@dataclass
class LabelledSet:
    """A whole dataset in memory (all shards concatenated). The contract training codes against.

    images: uint8 (M, 10, H, W), one per (scene, box, pose) item, float = x / 255; item: int32
    (K,) index into images per labelled action; action: int8 (K,) 0..11; label: uint8 (K,);
    reason: int8 (K,) index into `reasons` (-1 for feasible); item_scene: int64 (M,) scene seed
    of each item. The extra per-item arrays (box index, pick/place, placement type, box pose,
    and the hand clearances of `geometry.clearance` unless the data predates them) are kept
    too.
    """

    images: np.ndarray
    item: np.ndarray
    action: np.ndarray
    label: np.ndarray
    reason: np.ndarray
    reasons: list[str]
    item_scene: np.ndarray
    manifest: dict
    item_box: np.ndarray | None = None
    item_kind: np.ndarray | None = None
    item_placement: np.ndarray | None = None
    item_pose: np.ndarray | None = None
    item_clearance: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.item.shape[0])


# ---------------------------------------------------------------- atomic, deterministic files

def _atomic_write(path: Path, write) -> None:
    """Call write(file) on a temporary file beside `path`, then rename it over `path`."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """An `.npz` with members in the given order, deflated, with a fixed date: the same arrays
    always give the same bytes. Written atomically."""
    def write(f):
        with zipfile.ZipFile(f, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for name, arr in arrays.items():
                info = zipfile.ZipInfo(f"{name}.npy", date_time=ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                info.create_system = 3
                with zf.open(info, "w", force_zip64=True) as member:
                    np.lib.format.write_array(member, np.ascontiguousarray(arr),
                                              allow_pickle=False)
    _atomic_write(path, write)


def write_json(path: Path, data: dict) -> None:
    """JSON (sorted keys, indented, final newline), written atomically."""
    text = json.dumps(data, indent=2, sort_keys=True) + "\n"
    _atomic_write(path, lambda f: f.write(text.encode("utf-8")))


# ---------------------------------------------------------------- shards

def shard_name(index: int) -> str:
    return f"shard-{index:05d}.npz"


def shard_arrays(parts: list[ShardPart], meta: dict) -> dict[str, np.ndarray]:
    """The members of one shard from the labelled scenes it covers, in scene order."""
    if not parts:
        raise ValueError("a shard needs at least one scene")
    size = parts[0].images.shape[-1]
    reasons = sorted({r for p in parts for r in p.reason if r})
    code = {r: i for i, r in enumerate(reasons)}
    offsets = np.cumsum([0] + [p.n_items for p in parts])
    cat = np.concatenate
    images = [p.images for p in parts if p.n_items]
    extra = {}
    if all(p.item_clearance is not None for p in parts):
        extra["item_clearance"] = cat([p.item_clearance for p in parts]).astype(np.float32)
    return {
        "images": cat(images) if images else np.zeros((0, 10, size, size), np.uint8),
        "item": cat([p.item.astype(np.int64) + off for p, off in zip(parts, offsets, strict=False)]
                    ).astype(np.int32),
        "action": cat([p.action for p in parts]).astype(np.int8),
        "label": cat([p.label for p in parts]).astype(np.uint8),
        "reason": np.array([code[r] if r else -1 for p in parts for r in p.reason], np.int8),
        "reasons": np.array(reasons, dtype="U64"),
        "item_scene": cat([np.full(p.n_items, p.scene_seed, np.int64) for p in parts]),
        "item_box": cat([p.item_box for p in parts]).astype(np.int8),
        "item_kind": cat([p.item_kind for p in parts]).astype(np.int8),
        "item_placement": cat([p.item_placement for p in parts]).astype(np.int8),
        "item_pose": cat([p.item_pose for p in parts]).astype(np.float32).reshape(-1, 4),
        "scene_seeds": np.array([p.scene_seed for p in parts], np.int64),
        "meta": meta_bytes(meta),
        **extra,
    }


def meta_bytes(meta: dict) -> np.ndarray:
    """A shard's `meta` member: its JSON, sorted keys, as uint8."""
    return np.frombuffer(json.dumps(meta, sort_keys=True).encode("utf-8"), np.uint8)


def write_shard(directory: Path, index: int, parts: list[ShardPart], meta: dict) -> Path:
    """Write shard `index` of `directory` atomically; returns its path."""
    path = Path(directory) / shard_name(index)
    write_npz(path, shard_arrays(parts, {**meta, "format": FORMAT_VERSION, "shard": index}))
    return path


def _header(z, name: str) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype of an npz member from its .npy header, without reading its data."""
    with z.zip.open(f"{name}.npy") as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(f)
        else:
            shape, _, dtype = np.lib.format.read_array_header_2_0(f)
    return tuple(shape), dtype


def read_shard(path: Path, with_images: bool = True) -> dict[str, np.ndarray]:
    """All members of a shard, checked for presence, dtype and consistent lengths; a missing,
    truncated or malformed file raises InputError naming it. `with_images=False` leaves the
    images out (only their shape is read, as "images_shape"): for cheap scans."""
    path = Path(path)
    loc = Location(str(path))
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [n for n in MEMBERS if n not in z.files]
            if missing:
                raise InputError(f"shard has no member {missing[0]!r}", loc, key=missing[0])
            shape, dtype = _header(z, "images")
            data = {name: z[name] for name in MEMBERS if with_images or name != "images"}
            data.update({name: z[name] for name in OPTIONAL if name in z.files})
    except FileNotFoundError:
        raise InputError("no such shard", loc) from None
    except READ_ERRORS as exc:
        raise InputError(f"not a readable dataset shard ({exc})", loc) from None
    data["images_shape"] = shape
    if dtype != np.uint8 or len(shape) != 4:
        raise InputError(f"expected uint8 with 4 dimension(s), got {dtype} {shape}", loc,
                         key="images")
    for name, (dtype, ndim) in (*MEMBERS.items(), *OPTIONAL.items()):
        if name == "images" or name not in data:
            continue
        arr = data[name]
        ok = arr.dtype.kind == "U" if dtype == "U" else arr.dtype == np.dtype(dtype)
        if not ok or arr.ndim != ndim:
            raise InputError(f"expected {dtype} with {ndim} dimension(s), got {arr.dtype} "
                             f"{arr.shape}", loc, key=name)
    m, k = shape[0], data["item"].shape[0]
    for name in ("action", "label", "reason"):
        if data[name].shape[0] != k:
            raise InputError(f"has {data[name].shape[0]} entries, expected {k} (one per label)",
                             loc, key=name)
    for name in ("item_scene", "item_box", "item_kind", "item_placement", "item_pose"):
        if data[name].shape[0] != m:
            raise InputError(f"has {data[name].shape[0]} entries, expected {m} (one per image)",
                             loc, key=name)
    if data["item_pose"].shape[1:] != (4,):
        raise InputError("expected (M, 4) poses", loc, key="item_pose")
    clearance = data.get("item_clearance")
    if clearance is not None and clearance.shape != (m, N_CLEARANCE):
        raise InputError(f"expected ({m}, {N_CLEARANCE}) hand clearances, got "
                         f"{clearance.shape}", loc, key="item_clearance")
    if k and (data["item"].min() < 0 or data["item"].max() >= m):
        raise InputError("label refers to an image that is not in the shard", loc, key="item")
    if k and (data["action"].min() < 0 or data["action"].max() > 11):
        raise InputError("action index outside 0..11", loc, key="action")
    if k and data["reason"].max() >= len(data["reasons"]):
        raise InputError("reason index outside the reasons list", loc, key="reason")
    try:
        data["meta_dict"] = json.loads(bytes(data["meta"]).decode("utf-8"))
    except ValueError:
        raise InputError("meta is not JSON", loc, key="meta") from None
    return data


def shard_paths(directory: Path) -> list[Path]:
    return sorted(Path(directory).glob("shard-[0-9][0-9][0-9][0-9][0-9].npz"))


def read_manifest(directory: Path) -> dict:
    path = Path(directory) / MANIFEST
    if not path.is_file():
        raise InputError("not a dataset directory (no manifest.json)", Location(str(directory)))
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except ValueError as exc:
        raise InputError(f"manifest is not valid JSON ({exc})", Location(str(path))) from None
    if not isinstance(manifest, dict):
        raise InputError("manifest is not a JSON object", Location(str(path)))
    return manifest


def shard_problem(path: Path, info: object) -> str | None:
    """What is wrong with one shard, given the manifest's entry for it (None: nothing): missing,
    or unlike its recorded size and SHA-256, or, with none recorded, a broken zip or arrays
    (`learn.shard_check`)."""
    path = Path(path)
    if not path.is_file():
        return "missing"
    if isinstance(info, dict) and has_checksum(info):
        return checksum_problem(path, info)
    problem = zip_problem(path)
    if problem is None:
        try:
            read_shard(path, with_images=False)
        except InputError as exc:
            problem = exc.message
    return problem


def check_shards(directory: Path, manifest: dict) -> ShardCheck:
    """`shard_problem` of every shard the manifest lists, of all `n_shards` shards of a
    complete dataset, and of every shard file in the directory."""
    directory = Path(directory)
    shards = manifest.get("shards")
    shards = shards if isinstance(shards, dict) else {}
    names = set(shards) | {p.name for p in shard_paths(directory)}
    n = manifest.get("n_shards")
    if manifest.get("complete") and isinstance(n, int) and n >= 0:
        names |= {shard_name(k) for k in range(n)}
    check = ShardCheck(directory)
    for name in sorted(n for n in names if isinstance(n, str) and SHARD_NAME.fullmatch(n)):
        problem = shard_problem(directory / name, shards.get(name))
        if problem is not None:
            check.damaged.append(Damage(name, problem))
        elif not has_checksum(shards.get(name)):
            check.unchecked.append(name)
    return check


def _checked_shards(directory: Path, allow_partial: bool) -> tuple[dict, list[Path]]:
    """The manifest and shard paths of one dataset directory, after the completeness and
    integrity checks (`learn.shard_check`)."""
    manifest = read_manifest(directory)
    paths = shard_paths(directory)
    if not allow_partial and not manifest.get("complete", False):
        raise InputError("dataset is incomplete (generation was interrupted; rerun the same "
                         "`dataset generate` command to finish it)", Location(str(directory)))
    check = check_shards(directory, manifest)
    check.raise_if_damaged()
    if check.unchecked:
        log.warning("%s", check.unchecked_note())
    expected = manifest.get("n_shards")
    if not allow_partial and expected is not None and len(paths) != expected:
        raise InputError(f"expected {expected} shards, found {len(paths)}",
                         Location(str(directory)))
    if not paths:
        raise InputError("dataset has no shards", Location(str(directory)))
    return manifest, paths


def load(directory, allow_partial: bool = False) -> LabelledSet:
    """All shards of a dataset directory, concatenated (item indices and reason codes remapped
    to the whole set). An unfinished dataset (a generation that was interrupted) raises
    InputError unless `allow_partial`."""
    return load_many([directory], allow_partial)


def load_many(directories, allow_partial: bool = False) -> LabelledSet:
    """Several dataset directories as one set, in the order given (e.g. 2-box and 5-box
    scenes trained together). Their images must have one shape; a directory given twice, or
    scene seeds that two of them share, raise InputError (the same scenes would be counted
    twice). With one directory the manifest is that directory's; with several it is
    `{"directories": [...], "parts": [manifest, ...]}` and keeps `config` only where all parts
    agree on it."""
    dirs = [Path(d) for d in directories]
    if not dirs:
        raise InputError("no dataset directory given")
    _refuse_repeats(dirs)
    checked = [_checked_shards(d, allow_partial) for d in dirs]
    owner = [d for d, (_, ps) in zip(dirs, checked, strict=True) for _ in ps]
    paths = [p for _, ps in checked for p in ps]
    shards = [read_shard(p, with_images=False) for p in paths]
    sizes = {s["images_shape"][1:] for s in shards if s["images_shape"][0]}
    _refuse_mismatches(dirs, checked, owner, shards, sizes)
    reasons = sorted({str(r) for s in shards for r in s["reasons"]})
    code = {r: i for i, r in enumerate(reasons)}
    items, labels_reason, offset = [], [], 0
    for s in shards:
        items.append(s["item"].astype(np.int64) + offset)
        remap = np.array([code[str(r)] for r in s["reasons"]] + [-1], np.int8)
        labels_reason.append(remap[s["reason"]])  # -1 indexes the appended -1
        offset += s["images_shape"][0]
    if offset >= 2 ** 31:
        raise InputError("dataset too large for int32 item indices", Location(str(dirs[0])))
    shape = next(iter(sizes)) if sizes else tuple(shards[0]["images_shape"][1:])
    images = _read_images(paths, shards, (offset, *shape))

    def cat(name):
        return np.concatenate([s[name] for s in shards])

    clearance = None
    if all("item_clearance" in s for s in shards):
        clearance = cat("item_clearance")
    return LabelledSet(
        images=images, item=np.concatenate(items).astype(np.int32),
        action=cat("action"), label=cat("label"), reason=np.concatenate(labels_reason),
        reasons=reasons, item_scene=cat("item_scene"),
        manifest=_merged_manifest(dirs, [m for m, _ in checked]),
        item_box=cat("item_box"), item_kind=cat("item_kind"),
        item_placement=cat("item_placement"), item_pose=cat("item_pose"),
        item_clearance=clearance)


def _refuse_repeats(dirs: list[Path]) -> None:
    """InputError when one dataset directory is given twice (under any spelling)."""
    seen: dict[Path, Path] = {}
    for d in dirs:
        key = d.resolve()
        if key in seen:
            raise InputError(f"the same dataset is given twice (also as {seen[key]})",
                             Location(str(d)))
        seen[key] = d


def _refuse_mismatches(dirs: list[Path], checked: list, owner: list[Path], shards: list[dict],
                       sizes: set) -> None:
    """InputError when the shards disagree on the image shape or, across several datasets, on
    the local zoom, or when two datasets share a scene seed."""
    if len(sizes) > 1:
        shapes = [(d, tuple(s["images_shape"][1:])) for d, s in zip(owner, shards, strict=True)
                  if s["images_shape"][0]]
        where = next(d for d, shape in shapes if shape != shapes[0][1])  # the first odd one
        what = "shards" if len(dirs) == 1 else "datasets"
        raise InputError(f"{what} disagree on the image shape: {sorted(sizes)}",
                         Location(str(where)))
    if len(dirs) > 1:
        zooms = [recorded_local_extent(m, d) for d, (m, _) in zip(dirs, checked, strict=True)]
        for d, z in zip(dirs, zooms, strict=True):
            if z != zooms[0]:
                raise InputError(f"encoded with local zoom {z:g} m, {dirs[0]} with "
                                 f"{zooms[0]:g} m", Location(str(d)))
        first: dict[int, Path] = {}
        for d, s in zip(owner, shards, strict=True):
            for seed in np.unique(s["item_scene"]).tolist():
                other = first.setdefault(seed, d)
                if other != d:
                    raise InputError(f"scene seed {seed} is also in {other}: the same scene "
                                     "would be counted twice", Location(str(d)))


def _read_images(paths: list[Path], shards: list[dict], shape: tuple) -> np.ndarray:
    """The shards' images in one preallocated array, filled shard by shard (no second copy at
    the end)."""
    images = np.empty(shape, np.uint8)
    at = 0
    for path, s in zip(paths, shards, strict=True):
        m = s["images_shape"][0]
        if m:
            try:
                with np.load(path, allow_pickle=False) as z:
                    images[at:at + m] = z["images"]
            except READ_ERRORS as exc:
                raise InputError(f"not a readable dataset shard ({exc})",
                                 Location(str(path))) from None
        at += m
    return images


def _merged_manifest(dirs: list[Path], manifests: list[dict]) -> dict:
    """The one directory's manifest, or for several the parts and the config they share."""
    if len(dirs) == 1:
        return manifests[0]
    manifest = {"directories": [str(d) for d in dirs], "parts": manifests}
    configs = [m.get("config") for m in manifests]
    if all(c == configs[0] for c in configs):
        manifest["config"] = configs[0]
    else:
        shared = {k: v for k, v in (configs[0] or {}).items()
                  if all(isinstance(c, dict) and c.get(k) == v for c in configs)}
        manifest["config"] = shared
    return manifest


# ---------------------------------------------------------------- summaries

def summarize_arrays(label: np.ndarray, reason: np.ndarray, reasons: list[str],
                     action: np.ndarray) -> dict:
    """Counts, class balance and the reasons' shares (of the infeasible labels)."""
    k = int(label.shape[0])
    feasible = int(label.sum())
    n_inf = k - feasible
    picks = int((action < 6).sum())
    out = {
        "labels": k, "feasible": feasible, "infeasible": n_inf,
        "feasible_fraction": feasible / k if k else 0.0,
        "picks": picks, "places": k - picks,
        "pick_feasible_fraction": float(label[action < 6].mean()) if picks else 0.0,
        "place_feasible_fraction": float(label[action >= 6].mean()) if k - picks else 0.0,
        "reasons": {},
    }
    for i, r in enumerate(reasons):
        n = int((reason == i).sum())
        if n:
            out["reasons"][r] = {"count": n, "share": n / n_inf if n_inf else 0.0}
    return out


def read_label_arrays(path: Path) -> dict[str, np.ndarray]:
    """The per-label members of a shard (action, label, reason, reasons, item, item_placement)
    without the images: cheap summaries of big datasets."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {n: z[n] for n in ("item", "action", "label", "reason", "reasons",
                                      "item_placement", "scene_seeds")}
    except READ_ERRORS as exc:
        raise InputError(f"not a readable dataset shard ({exc})", Location(str(path))) from None
    return data


def breakdown(directory: Path) -> dict:
    """Counts and feasible shares per (action kind, grasp type) and per target placement type,
    plus the overall summary, from the shards' label arrays (images are not read)."""
    from geometry.grasp_types import GRASP_ORDER
    from learn.scene_sampler import PLACEMENT_ORDER

    n_grasps = len(GRASP_ORDER)
    per_action = np.zeros((2 * n_grasps, 2), np.int64)     # [n, feasible]
    per_place = np.zeros((len(PLACEMENT_ORDER), 2), np.int64)
    labels, actions, reasons_txt = [], [], []
    for path in shard_paths(directory):
        d = read_label_arrays(path)
        np.add.at(per_action[:, 0], d["action"].astype(np.int64), 1)
        np.add.at(per_action[:, 1], d["action"].astype(np.int64), d["label"].astype(np.int64))
        place = d["item_placement"][d["item"]]
        sel = place >= 0
        np.add.at(per_place[:, 0], place[sel].astype(np.int64), 1)
        np.add.at(per_place[:, 1], place[sel].astype(np.int64), d["label"][sel].astype(np.int64))
        names = [str(r) for r in d["reasons"]]
        reasons_txt.extend(names[i] if i >= 0 else "" for i in d["reason"])
        labels.append(d["label"])
        actions.append(d["action"])
    names = sorted({r for r in reasons_txt if r})
    code = {r: i for i, r in enumerate(names)}
    reason = np.array([code[r] if r else -1 for r in reasons_txt], np.int64)
    label = np.concatenate(labels) if labels else np.zeros(0, np.uint8)
    action = np.concatenate(actions) if actions else np.zeros(0, np.int8)
    return {
        "summary": summarize_arrays(label, reason, names, action),
        "per_action": {
            ("pick" if a < n_grasps else "place", GRASP_ORDER[a % n_grasps].value):
                (int(per_action[a, 0]), int(per_action[a, 1])) for a in range(2 * n_grasps)},
        "per_placement": {t.value: (int(per_place[i, 0]), int(per_place[i, 1]))
                          for i, t in enumerate(PLACEMENT_ORDER)},
    }


def recorded_local_extent(manifest: dict, where: str = "<manifest>") -> float:
    """The local zoom a dataset was encoded with, from its manifest (0 when not recorded)."""
    try:
        return float((manifest.get("config") or {}).get("local_extent", 0.0))
    except (TypeError, ValueError):
        raise InputError("manifest config.local_extent is not a number", Location(str(where)),
                         key="config.local_extent") from None
