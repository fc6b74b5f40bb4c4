"""Labels for one random scene: the actions of the paper for every box, each decided by the very
action check that the planner's oracle predictor uses (`geometry.actions.check_action` from the
home configuration, which runs the verifier's `check_pick` / `check_place`), with the reason of
every infeasible one kept.

Per box (in this order, which fixes the bytes of a shard):

* one *pick item*: the encoding of the scene with the box at its current pose, and one pick label
  per grasp type that is not trivially infeasible (`geometry.grasps.graspable`: the closing side
  fits the gripper opening), in `GRASP_ORDER`;
* six *place items*: two target poses per placement type (random on a surface, near the other
  box, under a surface; see `learn.scene_sampler`), each encoded with the box taken out of the
  scene (the hand holds it) and the mask at the target, and one place label per graspable grasp
  type at that target: the images of a place do not depend on the grasp, so labelling every grasp
  type per target costs only the checks ("more where cheap"). The held grasp is the nominal grasp
  of that type at the target pose (`geometry.grasps.nominal_grasp`), i.e. the grasp type names the
  side of the box, seen from the robot, at the place where it is put down.

When a target of the drawn placement type cannot be found (UNDER with no surface high enough,
NEAR with no other box), a RANDOM target is used and recorded as such.

Randomness: the scene comes from `sample_scene(seed)`; targets from their own stream
`default_rng([seed, TARGET_STREAM])`; each check gets its own seed derived from (seed, box,
action, target), so a label does not depend on the order or process in which checks run.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from geometry.grasp_types import GRASP_ORDER, ActionKind, GraspType, action_index
from geometry.scene import Box, Pose, Scene
from learn.scene_sampler import (
    DEFAULT_CONFIG,
    DEFAULT_LAYOUT,
    PLACEMENT_ORDER,
    PlacementType,
    SamplerConfig,
    layout_config,
    sample_placement,
    sample_scene,
    without_box,
)

log = logging.getLogger(__name__)

LABELS_VERSION = 1
TARGET_STREAM = 0x7A46
CHECK_STREAM = 0xC4EC
GRASP_STREAM = 0x6A5F
TARGETS_PER_PLACEMENT = 2

ITEM_PICK, ITEM_PLACE = 0, 1


@dataclass(frozen=True)
class CheckOutcome:
    feasible: bool
    reason: str  # "" when feasible


class ActionChecker(Protocol):
    """What the labeller needs from the geometry side; `GeometryChecker` is the real one (tests
    of the file machinery may inject a cheap fake)."""

    def begin_scene(self, scene: Scene) -> None: ...

    def graspable(self, box: Box, pose: Pose, grasp: GraspType) -> bool: ...

    def pick(self, scene: Scene, box: str, grasp: GraspType, seed: int) -> CheckOutcome: ...

    def place(self, scene: Scene, box: str, grasp: GraspType, target: Pose,
              seed: int) -> CheckOutcome: ...

    def close(self) -> None: ...


@dataclass
class ShardPart:
    """Everything labelled in one scene (a shard is a run of these, concatenated).

    images: uint8 (m, 10, H, W), float value = x / 255; item_box / item_kind / item_placement:
    per image, the box's index in `scene.boxes`, ITEM_PICK or ITEM_PLACE, and the placement type
    (index into PLACEMENT_ORDER; -1 for a pick item); item_pose: float32 (m, 4) the box pose
    shown in the masks (x, y, z, yaw); item_clearance: float32 (m, 24) the hand clearances of
    `geometry.clearance.hand_clearance` for that box and pose. Per label: item (index into
    images), action (`action_index`), label (1 feasible), reason ("" when feasible),
    check_seconds.
    """

    scene_seed: int
    n_boxes: int
    images: np.ndarray
    item_box: np.ndarray
    item_kind: np.ndarray
    item_placement: np.ndarray
    item_pose: np.ndarray
    item: np.ndarray
    action: np.ndarray
    label: np.ndarray
    reason: list[str]
    check_seconds: np.ndarray
    seconds: float = 0.0  # wall time of the whole scene (not stored in shards: not deterministic)
    cpu_seconds: float = 0.0  # CPU time of the labelling process for the scene (same)
    item_clearance: np.ndarray | None = None

    @property
    def n_items(self) -> int:
        return int(self.images.shape[0])

    @property
    def n_labels(self) -> int:
        return int(self.item.shape[0])


def check_seed(scene_seed: int, box_index: int, kind: ActionKind, grasp: GraspType,
               target: int = 0) -> int:
    """The seed of one check, independent of the order in which checks are run."""
    ss = np.random.SeedSequence([scene_seed, CHECK_STREAM, box_index,
                                 0 if kind is ActionKind.PICK else 1,
                                 GRASP_ORDER.index(grasp), target])
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def to_uint8(channels: np.ndarray) -> np.ndarray:
    """[0, 1] float channels to the stored uint8 (round to nearest)."""
    return np.rint(np.clip(channels, 0.0, 1.0) * 255.0).astype(np.uint8)


def place_targets(scene: Scene, box_index: int, seed: int,
                  cfg: SamplerConfig = DEFAULT_CONFIG) -> list[tuple[PlacementType, Pose]]:
    """TARGETS_PER_PLACEMENT targets of each placement type for box `box_index` of `scene`, in the
    scene without it (collision-free with everything else), drawn as the sampler `cfg` that
    made the scene places boxes."""
    rng = np.random.default_rng([seed, TARGET_STREAM, box_index])
    box = scene.boxes[box_index]
    box_name = box.name
    rest = without_box(scene, box_name)
    out = []
    for kind in PLACEMENT_ORDER:
        for _ in range(TARGETS_PER_PLACEMENT):
            pose = sample_placement(rng, rest, box, kind, cfg)
            used = kind
            if pose is None:
                used = PlacementType.RANDOM
                pose = sample_placement(rng, rest, box, used, cfg)
            if pose is None:
                log.warning("scene %d: no place target for %s", seed, box_name)
                continue
            out.append((used, pose))
    return out


PLACE_GRASPS = ("all", "one")


@dataclass(frozen=True)
class SceneItem:
    """One image of a scene: the box `box_index` shown at `pose` in `shown` (the scene itself for
    a pick, the scene without the box for a place, whose `pose` is the target)."""

    box_index: int
    kind: int        # ITEM_PICK or ITEM_PLACE
    placement: int   # index into PLACEMENT_ORDER; -1 for a pick
    target: int      # the place target's index among the box's targets; -1 for a pick
    pose: Pose
    shown: Scene


def scene_items(scene: Scene, seed: int, cfg: SamplerConfig = DEFAULT_CONFIG
                ) -> list[SceneItem]:
    """The images of scene `seed` in shard order: per box, its pick item, then one place item
    per target of `place_targets`. Labelling and re-encoding (`encode_scene`) both walk this
    list, so a re-encoded dataset has the same items in the same order."""
    out = []
    for bi, box in enumerate(scene.boxes):
        out.append(SceneItem(bi, ITEM_PICK, -1, -1, scene.placements[box.name], scene))
        rest = without_box(scene, box.name)
        for ti, (ptype, target) in enumerate(place_targets(scene, bi, seed, cfg)):
            out.append(SceneItem(bi, ITEM_PLACE, PLACEMENT_ORDER.index(ptype), ti, target, rest))
    return out


def encode_scene(seed: int, n_boxes: int = 2, image_size: int = 64,
                 local: float = 0.0, layout: str = DEFAULT_LAYOUT
                 ) -> tuple[np.ndarray, np.ndarray]:
    """uint8 (m, C, H, W) images and float32 (m, 24) hand clearances of scene `seed`, exactly
    as `label_scene` stores them, with no action checked (to change the encoding of a labelled
    dataset, or to add the clearances to one made before them, without relabelling)."""
    from geometry.clearance import hand_clearance
    from geometry.encoding import encode

    cfg = layout_config(layout)
    scene = sample_scene(seed, n_boxes, cfg)
    images, clearance = [], []
    for it in scene_items(scene, seed, cfg):
        name = scene.boxes[it.box_index].name
        images.append(to_uint8(encode(it.shown, name, it.pose, image_size, local)))
        clearance.append(hand_clearance(it.shown, name, it.pose))
    return np.stack(images), np.stack(clearance)


def label_scene(seed: int, n_boxes: int = 2, image_size: int = 64,
                checker: ActionChecker | None = None, place_grasps: str = "all",
                local: float = 0.0, layout: str = DEFAULT_LAYOUT) -> ShardPart:
    """Sample scene `seed`, label all of its actions, encode their images (see module doc).

    place_grasps: "all" labels every graspable grasp type per place target (the default);
    "one" labels a single one, drawn per target from the seed (the paper's protocol: at most
    12 labels per box, about half the checking time). local: the half-extent of the zoomed
    channels of `geometry.encoding.encode` (0: the paper's 10 channels). layout: the scene
    distribution (`learn.scene_sampler.LAYOUTS`; "paper" is the paper's).
    """
    if place_grasps not in PLACE_GRASPS:
        raise ValueError(f"place_grasps must be one of {PLACE_GRASPS}, got {place_grasps!r}")
    from geometry.clearance import N_CLEARANCE, hand_clearance
    from geometry.encoding import channel_names, encode  # the one encoding module

    own = checker is None
    if own:
        checker = GeometryChecker()
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        cfg = layout_config(layout)
        scene = sample_scene(seed, n_boxes, cfg)
        checker.begin_scene(scene)
        images, ibox, ikind, iplace, ipose, iclear = [], [], [], [], [], []
        item, action, label, reason, secs = [], [], [], [], []

        def add_label(kind: ActionKind, g: GraspType, outcome: CheckOutcome, dt: float) -> None:
            item.append(len(images) - 1)
            action.append(action_index(kind, g))
            label.append(1 if outcome.feasible else 0)
            reason.append("" if outcome.feasible else (outcome.reason or "unknown"))
            secs.append(dt)

        for it in scene_items(scene, seed, cfg):
            bi, box, pose = it.box_index, scene.boxes[it.box_index], it.pose
            images.append(to_uint8(encode(it.shown, box.name, pose, image_size, local)))
            ibox.append(bi), ikind.append(it.kind), iplace.append(it.placement)
            ipose.append((pose.x, pose.y, pose.z, pose.yaw))
            iclear.append(hand_clearance(it.shown, box.name, pose))
            if it.kind == ITEM_PICK:
                for g in GRASP_ORDER:
                    if not checker.graspable(box, pose, g):
                        continue
                    tc = time.perf_counter()
                    out = checker.pick(scene, box.name, g,
                                       check_seed(seed, bi, ActionKind.PICK, g))
                    add_label(ActionKind.PICK, g, out, time.perf_counter() - tc)
                continue
            ti = it.target
            grasps = [g for g in GRASP_ORDER if checker.graspable(box, pose, g)]
            if place_grasps == "one" and grasps:
                pick_one = np.random.default_rng([seed, GRASP_STREAM, bi, ti])
                grasps = [grasps[int(pick_one.integers(len(grasps)))]]
            for g in grasps:
                tc = time.perf_counter()
                out = checker.place(scene, box.name, g, pose,
                                    check_seed(seed, bi, ActionKind.PLACE, g, ti))
                add_label(ActionKind.PLACE, g, out, time.perf_counter() - tc)
        n_ch = len(channel_names(local))
        return ShardPart(
            scene_seed=int(seed), n_boxes=n_boxes,
            images=np.stack(images) if images else np.zeros((0, n_ch, image_size, image_size),
                                                            np.uint8),
            item_box=np.asarray(ibox, np.int8), item_kind=np.asarray(ikind, np.int8),
            item_placement=np.asarray(iplace, np.int8),
            item_pose=np.asarray(ipose, np.float32).reshape(-1, 4),
            item=np.asarray(item, np.int32),
            action=np.asarray(action, np.int8), label=np.asarray(label, np.uint8),
            reason=reason, check_seconds=np.asarray(secs, np.float32),
            seconds=time.perf_counter() - t0, cpu_seconds=time.process_time() - c0,
            item_clearance=np.asarray(iclear, np.float32).reshape(-1, N_CLEARANCE))
    finally:
        if own:
            checker.close()


def label_chunk(seeds: list[int], n_boxes: int = 2, image_size: int = 64,
                place_grasps: str = "all", local: float = 0.0,
                layout: str = DEFAULT_LAYOUT) -> list[ShardPart]:
    """Label several scenes with one checker: the task function that the local and Ray
    backends run."""
    checker = GeometryChecker()
    try:
        return [label_scene(s, n_boxes, image_size, checker, place_grasps, local, layout)
                for s in seeds]
    finally:
        checker.close()


class GeometryChecker:
    """The real checks: `geometry.actions.check_action` from `HOME_Q` in a
    `geometry.world.World` of the scene.

    `reuse_world=False` (the default) builds a fresh World per scene (~0.08 s of CPU, ~10% of a
    scene's labelling); `reuse_world=True` resets one World from scene to scene instead. Both
    give the same labels and the same failure reasons: a reset World answers as a fresh one
    (`geometry.world`; tests/test_labels.py labels scenes both ways and compares them), so a
    shard does not depend on how scenes are spread over workers either way.
    """

    def __init__(self, reuse_world: bool = False) -> None:
        self.reuse_world = reuse_world
        self._world = None
        self._scene: Scene | None = None

    def begin_scene(self, scene: Scene) -> None:
        from geometry.world import World

        if self._world is not None and self.reuse_world:
            self._world.reset(scene)  # rebuilds the surfaces only; the Panda stays loaded
        else:
            self.close()
            self._world = World(scene)
        self._scene = scene

    def graspable(self, box: Box, pose: Pose, grasp: GraspType) -> bool:
        from geometry.grasps import graspable

        return bool(graspable(box, pose, grasp))

    def pick(self, scene: Scene, box: str, grasp: GraspType, seed: int) -> CheckOutcome:
        return self._check(ActionKind.PICK, box, grasp, None, seed)

    def place(self, scene: Scene, box: str, grasp: GraspType, target: Pose,
              seed: int) -> CheckOutcome:
        # the standing box is lifted into the hand for the check and put back
        return self._check(ActionKind.PLACE, box, grasp, target, seed)

    def _check(self, kind: ActionKind, box: str, grasp: GraspType, target: Pose | None,
               seed: int) -> CheckOutcome:
        res = self.result(kind, box, grasp, target, seed)
        return CheckOutcome(bool(res.feasible), "" if res.feasible else str(res.reason))

    def result(self, kind: ActionKind, box: str, grasp: GraspType, target: Pose | None,
               seed: int):
        """The whole `geometry.actions.ActionResult` of one check (its detail and collision
        too), from `HOME_Q` in this scene's World."""
        from geometry.actions import check_action
        from geometry.motion import MotionSettings
        from geometry.robot import HOME_Q

        return check_action(self._world, kind, box, grasp, HOME_Q, target=target,
                            motion=MotionSettings(seed=seed))

    def close(self) -> None:
        if self._world is not None:
            self._world.close()
            self._world = None
