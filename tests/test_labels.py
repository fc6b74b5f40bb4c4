"""Labels from the real action checks (PyBullet + OMPL through geometry.actions)."""

from __future__ import annotations

import numpy as np
import pytest

from geometry.actions import REASONS
from geometry.encoding import encode
from geometry.grasp_types import GRASP_ORDER, ActionKind, GraspType, action_index
from geometry.grasps import graspable
from geometry.scene import Pose
from learn.labels import (
    ITEM_PICK,
    ITEM_PLACE,
    TARGETS_PER_PLACEMENT,
    GeometryChecker,
    label_scene,
    place_targets,
    to_uint8,
)
from learn.scene_sampler import (
    PLACEMENT_ORDER,
    PlacementType,
    clearance_above,
    sample_scene,
    sample_scene_typed,
    without_box,
)

SEED = 44  # both boxes stand under a shelf with little room above them; 3 surfaces
TOP = {action_index(k, g) for k in ActionKind for g in (GraspType.TOP_X, GraspType.TOP_Y)}


@pytest.fixture(scope="module")
def labelled():
    checker = GeometryChecker()
    try:
        first = label_scene(SEED, 2, 32, checker)
        other = label_scene(SEED + 1, 2, 32, checker)  # one checker across scenes
        again = label_scene(SEED, 2, 32, checker)
    finally:
        checker.close()
    return first, other, again


def test_scene_of_the_fixture_is_what_the_tests_need():
    scene, types = sample_scene_typed(SEED)
    assert all(t is PlacementType.UNDER for t in types.values())
    for b in scene.boxes:
        assert clearance_above(scene, b, scene.placements[b.name]) < 0.3


def test_items_and_labels(labelled):
    part = labelled[0]
    scene = sample_scene(SEED)
    assert part.n_items == 2 * (1 + len(PLACEMENT_ORDER) * TARGETS_PER_PLACEMENT)
    assert part.images.shape == (part.n_items, 10, 32, 32) and part.images.dtype == np.uint8
    for bi, box in enumerate(scene.boxes):
        pose = scene.placements[box.name]
        rows = np.flatnonzero(part.item_box == bi)
        pick_item = rows[part.item_kind[rows] == ITEM_PICK]
        assert len(pick_item) == 1
        # the stored image is the encoding of the scene with the box at its pose
        assert np.array_equal(part.images[pick_item[0]],
                              to_uint8(encode(scene, box.name, pose, 32)))
        assert np.allclose(part.item_pose[pick_item[0]], (pose.x, pose.y, pose.z, pose.yaw))
        picks = part.action[part.item == pick_item[0]]
        want = [action_index(ActionKind.PICK, g) for g in GRASP_ORDER
                if graspable(box, pose, g)]
        assert picks.tolist() == want  # one per graspable type, none for too-wide sides
        targets = place_targets(scene, bi, SEED)
        place_items = rows[part.item_kind[rows] == ITEM_PLACE]
        assert len(place_items) == len(targets) == 6
        rest = without_box(scene, box.name)
        for it, (ptype, target) in zip(place_items, targets, strict=False):
            assert part.item_placement[it] == PLACEMENT_ORDER.index(ptype)
            # the held box is not in the views; the mask is at the target
            assert np.array_equal(part.images[it], to_uint8(encode(rest, box.name, target, 32)))
            acts = part.action[part.item == it].tolist()
            assert acts == [action_index(ActionKind.PLACE, g) for g in GRASP_ORDER
                            if graspable(box, target, g)]
    assert set(part.reason) - {""} <= set(REASONS) - {"not_graspable"}
    assert part.seconds > 0 and (part.check_seconds > 0).all()


def test_both_classes_occur(labelled):
    labels = np.concatenate([labelled[0].label, labelled[1].label])
    assert 0 < labels.mean() < 1


def test_top_grasps_under_a_surface_are_infeasible(labelled):
    part = labelled[0]
    scene = sample_scene(SEED)
    n = 0
    for it in range(part.n_items):
        box = scene.boxes[part.item_box[it]]
        x, y, z, yaw = (float(v) for v in part.item_pose[it])
        room = clearance_above(scene, box, Pose(x, y, z, yaw))
        if room is None or room > 0.3:
            continue
        rows = (part.item == it) & np.isin(part.action, list(TOP))
        n += int(rows.sum())
        assert (part.label[rows] == 0).all(), (it, room)
    assert n >= 4  # both picks' top grasps, and top places at covered targets


def test_same_seed_same_labels_with_a_reused_world(labelled):
    first, _, again = labelled
    for name in ("images", "item", "action", "label", "item_pose", "item_placement"):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name
    assert first.reason == again.reason


@pytest.mark.slow  # in .ci/run's slow subset
def test_a_reset_world_labels_as_fresh_worlds(labelled):
    """One World reset from scene to scene (`reuse_world=True`) gives every label and every
    failure reason that a fresh World per scene gives, whatever it showed before."""
    first, other, _ = labelled
    checker = GeometryChecker(reuse_world=True)
    try:
        reused = [label_scene(SEED + 1, 2, 32, checker), label_scene(SEED, 2, 32, checker)]
    finally:
        checker.close()
    for fresh, part in zip((other, first), reused, strict=False):
        assert np.array_equal(fresh.action, part.action)
        assert np.array_equal(fresh.label, part.label)
        assert fresh.reason == part.reason


def test_home_configuration_is_free_in_sampled_scenes():
    """Every check starts at HOME_Q: the sampler's robot keep-out must leave it collision-free
    (checked in the real PyBullet world, for 2- and 5-box scenes)."""
    from geometry.robot import HOME_Q
    from geometry.world import World

    world = None
    try:
        for seed in range(40):
            scene = sample_scene(seed, 2 if seed < 30 else 5)
            if world is None:
                world = World(scene)
            else:
                world.reset(scene)
            assert world.collision(HOME_Q) is None, seed
    finally:
        if world is not None:
            world.close()
