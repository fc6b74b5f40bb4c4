"""Re-encode a labelled dataset: the same scenes, items and labels, with new images (and the
hand clearances of `geometry.clearance`, which datasets made before them lack).

Labels cost nearly all of a dataset's time (motion checks); images are cheap (about 1 ms
each). A scene and all of its items are re-created from the scene seed alone
(`learn.labels.scene_items`), so a dataset can be given another encoding (image size, the local
zoom of `geometry.encoding.encode`) without checking a single action again. The result is the
dataset that `afp-pddl dataset generate` with the new options would have written (same bytes,
shown by a test), so it trains, evaluates and resumes like one.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from geometry.errors import InputError, Location
from learn import dataset as ds
from learn import shard_check
from learn.backends import Backend, LocalBackend
from learn.generate import (
    GenerateConfig,
    config_record,
    recorded_layout,
    shard_meta,
)
from learn.labels import encode_scene
from learn.scene_sampler import DEFAULT_LAYOUT

log = logging.getLogger(__name__)


def encode_chunk(seeds: list[int], n_boxes: int, image_size: int, local: float,
                 layout: str = DEFAULT_LAYOUT
                 ) -> list[tuple[int, tuple[np.ndarray, np.ndarray]]]:
    """(seed, (images, clearances)) per scene: the backend task of a re-encoding."""
    return [(s, encode_scene(s, n_boxes, image_size, local, layout)) for s in seeds]


def source_config(manifest: dict, where: Path) -> GenerateConfig:
    """The generation options recorded in a dataset's manifest."""
    rec = manifest.get("config")
    if not isinstance(rec, dict):
        raise InputError("manifest has no generation config", Location(str(where)), key="config")
    try:
        return GenerateConfig(scenes=int(rec["scenes"]), seed=int(rec["seed"]),
                              n_boxes=int(rec["n_boxes"]), image_size=int(rec["image_size"]),
                              scenes_per_shard=int(rec["scenes_per_shard"]),
                              place_grasps=str(rec["place_grasps"]),
                              local_extent=ds.recorded_local_extent(manifest, str(where)),
                              layout=recorded_layout(manifest))
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"manifest config lacks or garbles {exc}", Location(str(where)),
                         key="config") from None


def reencode(src: Path, out: Path, image_size: int | None = None,
             local_extent: float | None = None, backend: Backend | None = None, *,
             chunk_size: int = 10, progress: Callable[[int], None] | None = None) -> dict:
    """Write `src` re-encoded to directory `out` (None keeps an option); returns the manifest.

    Shards already in `out` with the new options are kept (a rerun finishes an interrupted
    run); every shard is written atomically.
    """
    src, out = Path(src), Path(out)
    manifest = ds.read_manifest(src)
    if not manifest.get("complete", False):
        raise InputError("dataset is incomplete: finish its generation first", Location(str(src)))
    ds.check_shards(src, manifest).raise_if_damaged()
    old = source_config(manifest, src / ds.MANIFEST)
    new = GenerateConfig(old.scenes, old.seed, old.n_boxes,
                         old.image_size if image_size is None else image_size,
                         old.scenes_per_shard, old.place_grasps,
                         old.local_extent if local_extent is None else local_extent,
                         old.layout)
    new.validate()
    if out.resolve() == src.resolve():
        raise InputError("re-encode into another directory, not the source",
                         Location(str(out)))
    out.mkdir(parents=True, exist_ok=True)
    backend = backend or LocalBackend(1)
    paths = ds.shard_paths(src)
    t0 = time.perf_counter()
    todo: dict[int, dict] = {}
    for k, path in enumerate(paths):
        if path.name != ds.shard_name(k):
            raise InputError(f"expected {ds.shard_name(k)}", Location(str(path)))
        target = out / path.name
        if target.is_file() and ds.shard_problem(target, None) is None:
            try:
                have = ds.read_shard(target, with_images=False)
                if "item_clearance" in have and have["meta_dict"] == {
                        **shard_meta(new, k), "format": ds.FORMAT_VERSION, "shard": k}:
                    if progress:
                        progress(int(have["scene_seeds"].shape[0]))
                    continue
            except InputError:
                pass
        todo[k] = ds.read_shard(path, with_images=False)
    tasks, task_shard = [], []
    for k, data in todo.items():
        seeds = [int(s) for s in data["scene_seeds"]]
        for j in range(0, len(seeds), chunk_size):
            tasks.append((seeds[j:j + chunk_size], new.n_boxes, new.image_size,
                          new.local_extent, new.layout))
            task_shard.append(k)
    got: dict[int, dict[int, np.ndarray]] = {k: {} for k in todo}
    for ti, result in backend.map_unordered(encode_chunk, tasks):
        k = task_shard[ti]
        for seed, images in result:
            got[k][seed] = images
        if progress:
            progress(len(result))
        data = todo[k]
        if len(got[k]) < data["scene_seeds"].shape[0]:
            continue
        images = np.concatenate([got[k][int(s)][0] for s in data["scene_seeds"]])
        clearance = np.concatenate([got[k][int(s)][1] for s in data["scene_seeds"]])
        if images.shape[0] != data["images_shape"][0]:
            raise InputError(f"re-created {images.shape[0]} items, the shard has "
                             f"{data['images_shape'][0]} (made by another generator version?)",
                             Location(str(paths[k])))
        meta = {**shard_meta(new, k), "format": ds.FORMAT_VERSION, "shard": k}
        arrays = {name: images if name == "images" else ds.meta_bytes(meta) if name == "meta"
                  else data[name] for name in ds.MEMBERS}
        arrays["item_clearance"] = clearance
        ds.write_npz(out / ds.shard_name(k), arrays)
        del got[k], todo[k]
    result = dict(manifest)
    result["shards"] = {p.name: {**(manifest.get("shards") or {}).get(p.name, {}),
                                 **shard_check.record(out / p.name)} for p in paths}
    result["config"] = config_record(new)
    result["reencoded"] = {"from": str(src), "from_config": manifest.get("config"),
                           "seconds": time.perf_counter() - t0}
    ds.write_json(out / ds.MANIFEST, result)
    return result
