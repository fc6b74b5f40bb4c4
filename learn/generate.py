"""Dataset generation: dataset seed -> scene seeds -> labelling tasks -> shards -> manifest.

Scene seeds: scene i of a dataset with seed S has seed `S * SEED_STRIDE + i` (i < SEED_STRIDE),
so datasets with different seeds (train, validation, test) never share a scene, and a scene can
be re-created from the seed alone (`learn.scene_sampler.sample_scene`).

Shard k covers scenes [k * P, (k + 1) * P) with P = `scenes_per_shard`. Its scenes are labelled
in chunks of `chunk_size` scenes (one task each; one World per task) on a backend
(`learn.backends`), collected in the caller, and the shard is written once all of its scenes are
in. The manifest is rewritten (atomically) after every shard, so an interrupted run keeps every
finished shard and its timing; a rerun of the same command skips the shards that are already
there and valid, and finishes the rest. Same seed -> same shard bytes, whatever the backend, the
number of workers or the interruptions. Rerunning with more `--scenes` (and all else the same)
grows a dataset: it ends as the bigger dataset would have been generated from scratch.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from geometry.errors import InputError, Location
from learn import dataset as ds
from learn import shard_check
from learn.backends import Backend, LocalBackend
from learn.labels import LABELS_VERSION, PLACE_GRASPS, ShardPart, label_chunk
from learn.scene_sampler import DEFAULT_LAYOUT, LAYOUTS, SAMPLER_VERSION

log = logging.getLogger(__name__)

GENERATOR = "afp-pddl dataset generate"
GENERATOR_VERSION = 1
SEED_STRIDE = 1_000_000


@dataclass(frozen=True)
class GenerateConfig:
    """What defines a dataset (a rerun must give the same one to resume it)."""

    scenes: int
    seed: int
    n_boxes: int = 2
    image_size: int = 64
    scenes_per_shard: int = 50
    place_grasps: str = "all"  # or "one" (see learn.labels.label_scene)
    local_extent: float = 0.0  # half-extent of the zoomed channels (geometry.encoding.encode)
    layout: str = DEFAULT_LAYOUT  # scene distribution (learn.scene_sampler.LAYOUTS)

    def validate(self) -> None:
        if not 1 <= self.scenes < SEED_STRIDE:
            raise InputError(f"expected 1 to {SEED_STRIDE - 1} scenes, got {self.scenes}",
                             key="scenes")
        if not 0 <= self.seed < 2 ** 63 // SEED_STRIDE:
            raise InputError(f"expected a seed in 0..{2 ** 63 // SEED_STRIDE - 1}, got "
                             f"{self.seed}", key="seed")
        if self.n_boxes < 1:
            raise InputError(f"expected at least 1 box, got {self.n_boxes}", key="boxes")
        if self.image_size < 8:
            raise InputError(f"expected an image size of at least 8, got {self.image_size}",
                             key="image-size")
        if self.scenes_per_shard < 1:
            raise InputError("expected at least 1 scene per shard", key="scenes-per-shard")
        if self.place_grasps not in PLACE_GRASPS:
            raise InputError(f"expected one of {', '.join(PLACE_GRASPS)}, got "
                             f"{self.place_grasps!r}", key="place-grasps")
        if not 0.0 <= self.local_extent <= 1.0:
            raise InputError(f"expected a local zoom half-extent in 0..1 m, got "
                             f"{self.local_extent}", key="local-extent")
        if self.layout not in LAYOUTS:
            raise InputError(f"expected one of {', '.join(LAYOUTS)}, got {self.layout!r}",
                             key="layout")

    @property
    def n_shards(self) -> int:
        return math.ceil(self.scenes / self.scenes_per_shard)


def scene_seed(seed: int, index: int) -> int:
    """The seed of scene `index` of the dataset with seed `seed`."""
    return seed * SEED_STRIDE + index


def shard_seeds(cfg: GenerateConfig, shard: int) -> list[int]:
    lo = shard * cfg.scenes_per_shard
    hi = min(lo + cfg.scenes_per_shard, cfg.scenes)
    return [scene_seed(cfg.seed, i) for i in range(lo, hi)]


def _zoom(cfg: GenerateConfig) -> dict:
    """The local zoom's and the layout's record: absent for the paper's 10 channels and
    scenes, so that datasets made before either existed keep matching their configuration."""
    return ({"local_extent": cfg.local_extent} if cfg.local_extent > 0 else {}) | (
        {"layout": cfg.layout} if cfg.layout != DEFAULT_LAYOUT else {})


def recorded_layout(manifest: dict) -> str:
    """The scene layout a dataset was generated with ("paper" when not recorded)."""
    return str((manifest.get("config") or {}).get("layout", DEFAULT_LAYOUT))


def shard_meta(cfg: GenerateConfig, shard: int) -> dict:
    """What a shard records about itself (checked when a rerun decides to keep it)."""
    return {"dataset_seed": cfg.seed, "n_boxes": cfg.n_boxes, "image_size": cfg.image_size,
            "first_scene": shard * cfg.scenes_per_shard, "place_grasps": cfg.place_grasps,
            "generator_version": GENERATOR_VERSION,
            "sampler_version": SAMPLER_VERSION, "labels_version": LABELS_VERSION, **_zoom(cfg)}


def config_record(cfg: GenerateConfig) -> dict:
    """The manifest's `config`: what a rerun must match (`dataset reencode` writes it too)."""
    record = {k: v for k, v in asdict(cfg).items() if k not in ("local_extent", "layout")}
    return {**record, **_zoom(cfg), "generator_version": GENERATOR_VERSION,
            "sampler_version": SAMPLER_VERSION, "labels_version": LABELS_VERSION,
            "format": ds.FORMAT_VERSION}


def _shard_ok(path: Path, cfg: GenerateConfig, index: int, info: dict | None) -> bool:
    """Whether shard `index` on disk is intact (its recorded checksum, or its structure when
    none is recorded) and of this configuration; a shard to redo is logged with the reason."""
    if not path.is_file():
        return False
    problem = ds.shard_problem(path, info)
    if problem is not None:
        log.warning("redoing %s: %s", path.name, problem)
        return False
    try:
        data = ds.read_shard(path, with_images=False)
    except InputError as exc:
        log.warning("redoing %s: %s", path.name, exc.message)
        return False
    meta = data["meta_dict"]
    want = {**shard_meta(cfg, index), "format": ds.FORMAT_VERSION, "shard": index}
    if meta != want or data["scene_seeds"].tolist() != shard_seeds(cfg, index):
        log.warning("redoing %s: it belongs to another configuration", path.name)
        return False
    return True


def _shard_summary(data: dict) -> dict:
    s = ds.summarize_arrays(data["label"], data["reason"], [str(r) for r in data["reasons"]],
                            data["action"])
    return {"scenes": int(data["scene_seeds"].shape[0]), "items": int(data["images_shape"][0]),
            "labels": s["labels"], "feasible": s["feasible"]}


def generate(cfg: GenerateConfig, out: Path, backend: Backend | None = None, *,
             chunk_size: int = 2, progress: Callable[[int], None] | None = None,
             on_shard: Callable[[int, Path], None] | None = None,
             task_fn: Callable[..., list[ShardPart]] = label_chunk) -> dict:
    """Generate (or finish) the dataset `cfg` in directory `out`; returns the final manifest.

    progress(n) is called with the number of scenes finished (first with those already on disk);
    on_shard(index, path) after each shard is written. `task_fn(seeds, n_boxes, image_size,
    place_grasps, local_extent, layout)`
    labels a chunk of scenes (the default is the real labeller; tests may pass another).
    KeyboardInterrupt propagates after the finished shards and the manifest are safely written.
    """
    cfg.validate()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("expected a directory", Location(str(out)))
    out.mkdir(parents=True, exist_ok=True)
    backend = backend or LocalBackend(1)
    manifest_path = out / ds.MANIFEST
    manifest = _start_manifest(cfg, out, manifest_path)
    shards_info: dict = manifest.setdefault("shards", {})
    todo = _shards_to_do(cfg, out, shards_info)
    ds.write_json(manifest_path, manifest)
    if progress:
        progress(sum(len(shard_seeds(cfg, k)) for k in range(cfg.n_shards) if k not in todo))

    tasks, task_shard = [], []
    for k in todo:
        seeds = shard_seeds(cfg, k)
        for j in range(0, len(seeds), chunk_size):
            tasks.append((seeds[j:j + chunk_size], cfg.n_boxes, cfg.image_size,
                          cfg.place_grasps, cfg.local_extent, cfg.layout))
            task_shard.append(k)
    pending = {k: len(shard_seeds(cfg, k)) for k in todo}
    parts: dict[int, dict[int, ShardPart]] = {k: {} for k in todo}
    t_run = time.perf_counter()
    n_done_run = 0
    for ti, result in backend.map_unordered(task_fn, tasks):
        k = task_shard[ti]
        for part in result:
            parts[k][part.scene_seed] = part
        pending[k] -= len(result)
        n_done_run += len(result)
        if progress:
            progress(len(result))
        if pending[k] == 0:
            ordered = [parts[k][s] for s in shard_seeds(cfg, k)]
            path = ds.write_shard(out, k, ordered, shard_meta(cfg, k))
            del parts[k]
            shards_info[path.name] = {**_shard_summary(ds.read_shard(path, with_images=False)),
                                      "seconds": float(sum(p.seconds for p in ordered)),
                                      "cpu_seconds": float(sum(p.cpu_seconds for p in ordered)),
                                      **shard_check.record(path)}
            ds.write_json(manifest_path, manifest)
            if on_shard:
                on_shard(k, path)
    wall = time.perf_counter() - t_run
    return _finish(cfg, out, manifest, backend, wall, n_done_run)


def _start_manifest(cfg: GenerateConfig, out: Path, manifest_path: Path) -> dict:
    """The manifest of a run (not yet complete): the one on disk when it is of this dataset
    (or of the same dataset with fewer scenes), else a new one; InputError when `out` holds
    another dataset."""
    record = config_record(cfg)
    manifest: dict = {}
    if manifest_path.exists():
        old = ds.read_manifest(out)
        grown = {**(old.get("config") or {}), "scenes": cfg.scenes} == record
        if grown and old["config"]["scenes"] < cfg.scenes:
            # more scenes of the same dataset: scene i's seed does not depend on the count, so
            # every full shard already there is kept (`_shards_to_do`) and only new scenes
            # are labelled
            log.info("growing %s from %d to %d scenes", out, old["config"]["scenes"], cfg.scenes)
        elif old.get("config") != record:
            was = old.get("config") or {}
            diff = ", ".join(f"{k} {was.get(k)!r} (now {v!r})" for k, v in record.items()
                             if was.get(k) != v)
            raise InputError(
                f"directory holds another dataset ({diff}); use an empty directory or the "
                f"same options", Location(str(manifest_path)))
        manifest = old
    manifest.update({"generator": GENERATOR, "config": record, "n_shards": cfg.n_shards,
                     "scene_seeds": {"rule": f"seed * {SEED_STRIDE} + i",
                                     "first": scene_seed(cfg.seed, 0),
                                     "last": scene_seed(cfg.seed, cfg.scenes - 1)},
                     "complete": False})
    return manifest


def _shards_to_do(cfg: GenerateConfig, out: Path, shards_info: dict) -> list[int]:
    """The shards still to label (missing, damaged, or of another configuration); the
    summaries and checksums of those kept are added to `shards_info` (where missing) and those
    of the others removed."""
    todo = []
    for k in range(cfg.n_shards):
        path = out / ds.shard_name(k)
        if _shard_ok(path, cfg, k, shards_info.get(path.name)):
            if path.name not in shards_info:
                shards_info[path.name] = {**_shard_summary(ds.read_shard(path)),
                                          "seconds": None, "cpu_seconds": None}
            if "sha256" not in shards_info[path.name]:  # kept from before checksums
                shards_info[path.name].update(shard_check.record(path))
        else:
            shards_info.pop(path.name, None)
            todo.append(k)
    return todo


def _finish(cfg: GenerateConfig, out: Path, manifest: dict, backend: Backend, wall: float,
            n_done_run: int) -> dict:
    labels, reasons_all, actions, reason_names = [], [], [], []
    items = scenes = 0
    for path in ds.shard_paths(out):
        data = ds.read_shard(path, with_images=False)
        names = [str(r) for r in data["reasons"]]
        labels.append(data["label"])
        actions.append(data["action"])
        reasons_all.append(np.array([names[i] if i >= 0 else "" for i in data["reason"]],
                                    dtype=object))
        reason_names.extend(names)
        items += int(data["images_shape"][0])
        scenes += int(data["scene_seeds"].shape[0])
    names = sorted(set(reason_names))
    code = {r: i for i, r in enumerate(names)}
    reason = np.array([code[r] if r else -1 for arr in reasons_all for r in arr], np.int64)
    summary = ds.summarize_arrays(np.concatenate(labels), reason, names, np.concatenate(actions))
    secs = [v["seconds"] for v in manifest["shards"].values()]
    cpu = [v.get("cpu_seconds") for v in manifest["shards"].values()
           if v.get("cpu_seconds") is not None]
    known = [s for s in secs if s is not None]
    labelled_scenes = sum(v["scenes"] for v in manifest["shards"].values()
                          if v["seconds"] is not None)
    manifest.update({
        "complete": scenes == cfg.scenes,
        "counts": {"scenes": scenes, "items": items, "labels": summary["labels"],
                   "feasible": summary["feasible"], "infeasible": summary["infeasible"],
                   "picks": summary["picks"], "places": summary["places"]},
        "balance": {"feasible_fraction": summary["feasible_fraction"],
                    "pick_feasible_fraction": summary["pick_feasible_fraction"],
                    "place_feasible_fraction": summary["place_feasible_fraction"]},
        "reasons": summary["reasons"],
        "time": {"labelling_seconds": float(sum(known)), "timed_scenes": labelled_scenes,
                 "seconds_per_scene_per_core": (sum(known) / labelled_scenes
                                                if labelled_scenes else None),
                 "cpu_seconds": float(sum(cpu)),
                 "cpu_seconds_per_scene": sum(cpu) / labelled_scenes if labelled_scenes and cpu
                 else None,
                 "last_run_wall_seconds": wall, "last_run_scenes": n_done_run,
                 "last_run_backend": backend.name, "last_run_workers": backend.workers},
        "rate": {"scenes_per_second": n_done_run / wall if wall > 0 and n_done_run else None,
                 "scenes_per_second_per_core": (labelled_scenes / sum(known)
                                                if known and sum(known) > 0 else None)},
    })
    ds.write_json(out / ds.MANIFEST, manifest)
    return manifest
