"""Feasibility predictions for a planner: scene + (box, pose, kind, grasp) queries -> probabilities.

The expensive part of a query is the image encoding (five views and five masks) and the ResNet
encoder; the decoder that turns a latent and an action into a logit is cheap. So the predictor
keeps a bounded LRU cache of latents keyed by (scene configuration, box, pose) and, for a batch
of queries, encodes only the distinct cache misses (in one encoder call) and decodes all queries
in one decoder call. A planner asks about the same configuration again and again (all grasps of
one pick, the same pick in many search nodes), so most queries cost only the decoder.

Mirror averaging (`mirror`, on by default for a model trained with mirror augmentation): each
logit is the mean of the logits of the scene and of its y-mirror image (`learn.mirror`), which
is worth about +0.005 validation AUC for the default weights. A cache entry then holds both
latents, and a miss costs two encodings (in the same batch).

Inputs are quantised exactly as the stored training data (`learn.labels.to_uint8`, then / 255),
so a prediction for a scene equals the prediction for the same scene read from a data set.

Key: the configuration is the geometry that the images are made of: the static part (table and
surfaces rounded to `resolution`, 1e-6 m / rad by default, sorted so their order and names do
not matter; each box's name and rounded size) and the movable part, a `geometry.state.BoxState`
(where each box stands; the held box is not in the views, so its grasp is no part of the key).
A planner passes the state it already holds (the PDDL bridge makes one per symbolic state), so
a lookup hashes that value instead of rebuilding a key from the scene; without one, the state
is read from `scene.placements`. Then the box of interest by name and size, and its pose
rounded like the surfaces.

The scene views (the first five channels) depend on the configuration only, so a batch of cache
misses in one scene draws them once and only the masks per item.

Shared latents (`share_radius`, metres; None: exact keys): the cache looks an item up by the
boxes that stand within that horizontal distance of its pose only (the box itself included,
for a pick), so a state that differs from an earlier one only in where far boxes stand reuses
the earlier state's latent of the item instead of encoding it again. An item not found is
encoded in its own, whole scene, as without sharing. In a search each step moves one box, so
most of the items a new node asks about were encoded in a state that differs from it only far
away. The reused latent saw the far boxes where they stood then; what that changes is measured
in bench/RESULTS.md ("Shared latents").

Calibration: a checkpoint calibrated by `afp-pddl calibrate` holds its map from logits to
probabilities in its metadata (`learn.calibrate.calibration_of`: Platt's sigmoid(a z + b), or
an older temperature), applied to every logit after mirror averaging; a checkpoint without one,
or a model passed directly, predicts the plain sigmoid.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geometry.clearance import hand_clearances
from geometry.encoding import N_VIEWS, encode, object_masks, static_views
from geometry.errors import InputError, Location
from geometry.grasp_types import ActionKind, GraspType
from geometry.scene import Pose, Scene
from geometry.state import BoxState
from learn.calibrate import calibration_of
from learn.engines import NumpyEngine, TorchEngine
from learn.labels import to_uint8
from learn.mirror import (
    mirror_actions,
    mirror_clearance,
    mirror_images,
    mirror_poses,
    recommended,
)

Query = tuple[str, Pose, ActionKind, GraspType]

DEFAULT_WEIGHTS = Path(__file__).resolve().parent / "weights" / "afpnet-default.pt"
# Weights in the package, by the name `--model` accepts: "default" is the most accurate,
# "small" (session 3's default, one BasicBlock per stage) predicts 1.5-2x faster in the
# planner for 0.003 less test AUC (each has a manifest beside it).
PACKAGED = {"default": DEFAULT_WEIGHTS, "small": DEFAULT_WEIGHTS.with_name("afpnet-small.pt")}


def default_model_path() -> Path:
    """The packaged default weights; InputError if they are not installed."""
    if not DEFAULT_WEIGHTS.is_file():
        raise InputError(
            "the default AFP-Net weights are not installed (expected learn/weights/"
            "afpnet-default.pt in the package); train a model with `afp-pddl train` and pass "
            "it with --model", Location(str(DEFAULT_WEIGHTS)))
    return DEFAULT_WEIGHTS


def resolve_model(model: str | Path | None) -> Path:
    """The checkpoint that `model` names: None -> the default weights; an existing file -> that
    file; otherwise a packaged name (`PACKAGED`: "default", "small") -> its file."""
    if model is None:
        return default_model_path()
    path = Path(model)
    if not path.exists() and str(model) in PACKAGED:
        return default_model_path() if model == "default" else PACKAGED[str(model)]
    return path


@dataclass(frozen=True)
class CacheInfo:
    hits: int
    misses: int
    size: int
    maxsize: int


def _q(values, resolution: float) -> tuple[int, ...]:
    return tuple(round(float(v) / resolution) for v in values)


def static_key(scene: Scene, resolution: float = 1e-6) -> tuple:
    """What the views take from the static model, rounded: every surface as geometry (sorted,
    so neither their order nor their names matter) and each box's name and size."""
    surfaces = sorted(_q((*s.center, *s.size, s.yaw), resolution) for s in scene.all_surfaces())
    boxes = sorted((b.name, _q(b.size, resolution)) for b in scene.boxes)
    return (tuple(surfaces), tuple(boxes))


def configuration_key(scene: Scene, state: BoxState | None = None,
                      resolution: float = 1e-6) -> tuple:
    """The key of what the scene views show: `static_key(scene)` and the standing boxes of
    `state` (None: `BoxState.of_scene(scene)`, the boxes as the scene places them). `state`
    must be the one that `scene` shows (`Scene.with_state`)."""
    if state is None:
        state = BoxState.of_scene(scene)
    return (static_key(scene, resolution), state.placements)


DEFAULT_THREADS = 1
"""Threads for predictions (numpy's BLAS, or torch's) unless the caller asks otherwise. A query
is one box's actions (a few small images): with torch on 2 busy cores (load 10) the median
latency of 12 uncached actions was 83-107 ms with 1 thread and 107-145 ms with 2, or 180-233
against 500-1100 ms (p90 2.2 s) when idle OpenMP threads spin; numpy's OpenBLAS threads wait
for each other the same way. One thread is never the slow choice; a caller with idle cores and
large batches may pass more."""


class AfpPredictor:
    """AFP-Net inference with a bounded cache of latents (not thread-safe: one per thread)."""

    def __init__(self, model_or_path=None, cache_size: int = 4096,
                 threads: int | None = DEFAULT_THREADS, device: str = "cpu",
                 resolution: float = 1e-6, mirror: bool | None = None,
                 engine: str | None = None, share_radius: float | None = None):
        """`model_or_path`: an `AFPNet` (run by torch), a checkpoint path, a packaged name
        ("default", "small"), or None for `default_model_path()`.
        `threads`: BLAS (numpy) or intra-op (torch) threads while predicting
        (`DEFAULT_THREADS`; None: leave the library's setting, one thread per core).
        `mirror`: average each logit with the mirrored scene's (None: yes when the checkpoint
        was trained with mirror augmentation).
        `engine`: "numpy" or "torch" for a checkpoint (None: numpy on the CPU, which imports
        no torch; torch for another `device`); a model object always runs in torch.
        `share_radius`: items share cached latents across configurations that differ only
        beyond this distance of their pose (see the module docstring); None: never."""
        if cache_size < 0:
            raise ValueError("cache_size must be >= 0")
        if share_radius is not None and not share_radius > 0:
            raise ValueError(f"share_radius must be a positive distance, got {share_radius!r}")
        self.share_radius = share_radius
        if engine not in (None, "numpy", "torch"):
            raise ValueError(f"engine must be 'numpy' or 'torch', not {engine!r}")
        if model_or_path is None or isinstance(model_or_path, (str, Path)):
            path = resolve_model(model_or_path)
            if engine == "numpy" or (engine is None and device == "cpu"):
                if device != "cpu":
                    raise ValueError("the numpy engine runs on the CPU only")
                self.engine, self.meta = NumpyEngine.load(path, threads)
            else:
                self.engine, self.meta = TorchEngine.load(path, threads, device)
            source: object = path
        else:
            if engine == "numpy":
                raise ValueError("a model object runs in torch; pass a checkpoint path for "
                                 "the numpy engine")
            self.engine, self.meta, source = TorchEngine(model_or_path, threads, device), {}, None
        # the checkpoint's map from logits to probabilities (identity: uncalibrated)
        self.calibration = calibration_of(self.meta, str(source or "<model>"))
        self.config = self.engine.config
        self.mirror = recommended(self.meta) if mirror is None else bool(mirror)
        self._swap = mirror_actions(np.arange(self.config.n_actions), self.config.grasp_order)
        self.threads = threads
        self.resolution = resolution
        self.cache_size = cache_size
        self._cache: OrderedDict[tuple, np.ndarray] = OrderedDict()
        self._decoded: OrderedDict[tuple, np.ndarray] = OrderedDict()  # all_logits rows
        self.decoder_passes = 0
        self._static: dict[tuple, tuple] = {}
        self._hands: dict = {}  # hand cuboids by (box, pose), for the clearances
        self._gaps: dict = {}  # their gaps by (box, pose, other box, its pose)
        self._views: dict[tuple, np.ndarray] = {}   # quantised scene views by configuration
        self._masks: dict[tuple, np.ndarray] = {}   # quantised masks by (box, size, pose)
        self._static_views: dict[tuple, np.ndarray] = {}  # quantised, by (table, surfaces)
        self._hits = 0
        self._misses = 0
        # action index in the *model's* one-hot order, which the checkpoint pins by name
        self._action_of = {
            (ActionKind(k), GraspType(g)): i * len(self.config.grasp_order) + j
            for i, k in enumerate(self.config.action_order)
            for j, g in enumerate(self.config.grasp_order)
        }

    # -- cache -----------------------------------------------------------------------------

    def cache_info(self) -> CacheInfo:
        return CacheInfo(self._hits, self._misses, len(self._cache), self.cache_size)

    def clear_cache(self) -> None:
        self._cache.clear()
        self._decoded.clear()
        self._views.clear()
        self._masks.clear()
        self._static_views.clear()
        self._hits = self._misses = 0

    def key(self, scene: Scene, box: str, pose: Pose, config_key: tuple | None = None,
            state: BoxState | None = None) -> tuple:
        """The cache key of (scene configuration, box, pose); `config_key` may pass a
        precomputed `self.configuration(scene, state)`."""
        r = self.resolution
        conf = self.configuration(scene, state) if config_key is None else config_key
        if self.share_radius is not None:
            r2 = self.share_radius ** 2
            conf = (conf[0], tuple((b, q) for b, q in conf[1] if b == box
                                   or (q.x - pose.x) ** 2 + (q.y - pose.y) ** 2 < r2))
        return (conf, box, _q(scene.box(box).size, r), _q((*pose.position, pose.yaw), r))

    def configuration(self, scene: Scene, state: BoxState | None = None) -> tuple:
        """`configuration_key(scene, state)`, its static part computed once per static model."""
        static = (scene.table, scene.surfaces, scene.boxes)
        sk = self._static.get(static)
        if sk is None:
            if len(self._static) > 64:
                self._static.clear()
            sk = self._static[static] = static_key(scene, self.resolution)
        if state is None:
            state = BoxState.of_scene(scene)
        return (sk, state.placements)

    def _remember(self, cache: OrderedDict, key: tuple, value: np.ndarray) -> None:
        """Put `value` in the LRU `cache` (the latents' or the decoded rows'), bounded by
        `cache_size`."""
        if self.cache_size == 0:
            return
        cache[key] = value
        cache.move_to_end(key)
        while len(cache) > self.cache_size:
            cache.popitem(last=False)

    # -- prediction ------------------------------------------------------------------------

    def images(self, scene: Scene, box: str, pose: Pose) -> np.ndarray:
        """float32 (C, H, W): the network input for one (scene, box, pose), quantised as the
        training data is."""
        return to_uint8(encode(scene, box, pose, self.config.image_size,
                               self.config.local_extent)).astype(np.float32) / 255

    def batch_images(self, scene: Scene, items: Sequence[tuple[str, Pose]],
                     conf: tuple | None = None) -> np.ndarray:
        """float32 (N, C, H, W): `images` of every item, the same values (`encode` draws the
        same views and masks, and the quantisation acts value by value). The scene views do
        not depend on the item and the masks depend only on the item, so both are kept
        (quantised) between calls: the views by `conf`, the configuration key, if given."""
        return self._batch_uint8(scene, items, conf).astype(np.float32) / 255

    def _batch_uint8(self, scene: Scene, items: Sequence[tuple[str, Pose]],
                     conf: tuple | None = None) -> np.ndarray:
        """`batch_images` quantised: uint8 (N, C, H, W), x / 255 the network input."""
        size, local = self.config.image_size, self.config.local_extent
        if local > 0:
            return np.stack([to_uint8(encode(scene, box, pose, size, local))
                             for box, pose in items])
        x = np.empty((len(items), 2 * N_VIEWS, size, size), np.uint8)
        views = None if conf is None else self._views.get(conf)
        if views is None:
            views = self._scene_views(scene)
            if conf is not None:
                _bounded_put(self._views, conf, views, 64)
        x[:, :N_VIEWS] = views
        for i, (box, pose) in enumerate(items):
            x[i, N_VIEWS:] = self._object_masks(scene, box, pose)
        return x

    def _object_masks(self, scene: Scene, box: str, pose: Pose) -> np.ndarray:
        """uint8 (5, H, W): the quantised `object_masks` of `box` at `pose`, kept by
        (box, size, pose)."""
        mk = (box, scene.box(box).size, pose)
        masks = self._masks.get(mk)
        if masks is None:
            masks = _bounded_put(self._masks, mk, to_uint8(object_masks(
                scene, box, pose, self.config.image_size)), 2048)
        return masks

    def _scene_views(self, scene: Scene) -> np.ndarray:
        """uint8 (5, H, W): the quantised `scene_views` of `scene`, composed as the pixel-wise
        max of its kept static views and the kept masks of its placed boxes (the same values:
        `geometry.encoding.static_views` says why; quantising is monotone, so it commutes
        with the max)."""
        sk = (scene.table, scene.surfaces)
        static = self._static_views.get(sk)
        if static is None:
            static = _bounded_put(self._static_views, sk,
                                  to_uint8(static_views(scene, self.config.image_size)), 16)
        views = static.copy()
        for box, pose in scene.placements.items():
            np.maximum(views, self._object_masks(scene, box, pose), out=views)
        return views

    def latents(self, scene: Scene, items: Sequence[tuple[str, Pose]],
                state: BoxState | None = None) -> np.ndarray:
        """Latents of (box, pose) items in `scene` (which shows `state`, if given), from the
        cache where possible; the misses are encoded in one batch. (N, code_dim), or
        (N, 2, code_dim) with `mirror` (the scene's, then its mirror image's)."""
        conf = self.configuration(scene, state)
        return self._latents(scene, [self.key(scene, b, p, conf) for b, p in items], items,
                             conf)

    def _latents(self, scene: Scene, keys: list[tuple], items: Sequence[tuple[str, Pose]],
                 conf: tuple) -> np.ndarray:
        """`latents` of `items` whose cache keys are `keys`."""
        found: dict[tuple, np.ndarray] = {}
        todo: dict[tuple, tuple[str, Pose]] = {}
        for k, item in zip(keys, items, strict=True):
            if k in found or k in todo:
                continue
            hit = self._cache.get(k)
            if hit is not None:
                self._cache.move_to_end(k)
                found[k] = hit
            else:
                todo[k] = item
        self._misses += len(todo)  # distinct configurations that had to be encoded
        self._hits += len(keys) - len(todo)
        if todo:
            z = self._encode(scene, list(todo.values()), conf)
            for k, latent in zip(todo, z, strict=False):
                found[k] = latent
                self._remember(self._cache, k, latent)
        return np.stack([found[k] for k in keys])

    def _encode(self, scene: Scene, items: list[tuple[str, Pose]],
                conf: tuple | None = None) -> np.ndarray:
        """The encoder on `items` in one batch (with their mirror images under `mirror`);
        `conf`: the configuration key of `scene`, if known."""
        x = self._batch_uint8(scene, items, conf)  # the engines take uint8 as x / 255
        # poses as the datasets store them (float32), so training and planning agree
        poses = np.array([(p.x, p.y, p.z, p.yaw) for _, p in items], np.float32)
        clear = None
        if self.config.clearance_dim > 0:
            clear = hand_clearances(scene, items, self._hands, self._gaps)
        if self.mirror:
            x = np.concatenate([x, mirror_images(x)])
            poses = np.concatenate([poses, mirror_poses(poses)])
            if clear is not None:
                clear = np.concatenate([clear, mirror_clearance(clear)])
        z = self.engine.encode(x, poses, clear)
        if self.mirror:
            z = np.stack([z[:len(items)], z[len(items):]], axis=1)
        return z

    def predict(self, scene: Scene, queries: Sequence[Query],
                state: BoxState | None = None) -> np.ndarray:
        """Feasibility probabilities, float64 (N,), one per (box_name, pose, kind, grasp).

        A pick asks about `box_name` standing at `pose` in `scene` (it is in
        `scene.placements`); a place asks about putting the held box (absent from
        `scene.placements`) at the target `pose`. Unknown boxes raise InputError. `state`:
        the `BoxState` that `scene` shows, if the caller has it (the cache is keyed on it).
        """
        if not queries:
            return np.zeros(0, dtype=np.float64)
        items, actions = [], []
        for box, pose, kind, grasp in queries:
            try:
                scene.box(box)
            except KeyError:
                raise InputError(f"no box named {box!r} in the scene",
                                 Location(scene.source), key=box) from None
            items.append((box, pose))
            actions.append(self._action_of[(ActionKind(kind), GraspType(grasp))])
        logits = self.all_logits(scene, items, state)
        return self._probabilities(logits[np.arange(len(actions)), actions])

    def predict_all(self, scene: Scene, box: str, pose: Pose) -> np.ndarray:
        """float64 (2, 6): every (kind, grasp) for one (box, pose), rows in the model's action
        order, columns in its grasp order."""
        n_g = len(self.config.grasp_order)
        return self._probabilities(self.all_logits(scene, [(box, pose)])[0]).reshape(-1, n_g)

    def all_logits(self, scene: Scene, items: Sequence[tuple[str, Pose]],
                   state: BoxState | None = None) -> np.ndarray:
        """float32 (N, 12): the logits of all 12 actions (the model's action order; mirror
        averaged under `mirror`) of each (box, pose) item. The decoder scores all actions of
        the distinct items not decoded before in one pass (`decode_all`) and the rows are
        kept with the latents, so a later query of any grasp of the same (configuration,
        box, pose) is a lookup: the planner asks about a pick's six grasps, or a place's,
        across calls, and the decoder runs once per (box, pose)."""
        conf = self.configuration(scene, state)
        # a pick's or a place's six grasps share one (box, pose): one key each
        by_item: dict[tuple[str, Pose], tuple] = {}
        keys = []
        for item in items:
            k = by_item.get(item)
            if k is None:
                k = by_item[item] = self.key(scene, item[0], item[1], conf)
            keys.append(k)
        rows: dict[tuple, np.ndarray] = {}
        rest: list[int] = []  # the queries whose rows are not kept: their latents are needed
        for i, k in enumerate(keys):
            if k not in rows:
                hit = self._decoded.get(k)
                if hit is None:
                    rest.append(i)
                    continue
                self._decoded.move_to_end(k)
                rows[k] = hit
            self._hits += 1
        if rest:
            todo = {keys[i]: i for i in rest}  # distinct, in order
            z = self._latents(scene, list(todo), [items[i] for i in todo.values()], conf)
            self._hits += len(rest) - len(todo)  # repeats of a key in this call
            if self.mirror:
                both = self.engine.decode_all(np.concatenate([z[:, 0], z[:, 1]]))
                fresh = 0.5 * (both[:len(todo)] + both[len(todo):][:, self._swap])
            else:
                fresh = self.engine.decode_all(z)
            self.decoder_passes += 1
            for k, row in zip(todo, fresh, strict=True):
                rows[k] = row
                self._remember(self._decoded, k, row)
        return np.stack([rows[k] for k in keys])

    @property
    def temperature(self) -> float:
        """The temperature of a temperature calibration (1.0 for any other)."""
        cal = self.calibration
        return cal.temperature if cal.method == "temperature" else 1.0

    def _probabilities(self, logits: np.ndarray) -> np.ndarray:
        """float64 probabilities of the logits under the checkpoint's calibration (exactly
        the plain sigmoid for an uncalibrated one)."""
        return self.calibration.probabilities(logits)


def _bounded_put(cache: dict, key, value, limit: int):
    """Put `value` in `cache` (emptied first when it holds `limit` entries); return `value`."""
    if len(cache) >= limit:
        cache.clear()
    cache[key] = value
    return value
