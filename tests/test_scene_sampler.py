"""Random training scenes: valid, varied, within reach, deterministic per seed."""

from __future__ import annotations

import math
import subprocess
import sys
from collections import Counter

import numpy as np
import pytest

from geometry.scene import Box, Pose, Scene, Surface
from learn.scene_sampler import (
    ROBOT_KEEPOUT,
    PlacementType,
    Solid,
    footprints_overlap,
    sample_placement,
    sample_scene,
    sample_scene_typed,
    scene_collisions,
    solids_intersect,
    without_box,
)

SEEDS = range(300)


@pytest.fixture(scope="module")
def scenes():
    return [sample_scene_typed(s) for s in SEEDS]


def test_same_seed_same_scene_and_different_seeds_differ():
    assert sample_scene(7) == sample_scene(7)
    assert sample_scene(7) != sample_scene(8)


def test_same_scene_in_another_process():
    code = ("from learn.scene_sampler import sample_scene; s = sample_scene(12345); "
            "print(repr(s))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == repr(sample_scene(12345))


def test_global_rng_untouched():
    np.random.seed(0)
    before = np.random.random()
    np.random.seed(0)
    sample_scene(3)
    assert np.random.random() == before


def test_every_scene_is_collision_free(scenes):
    for (scene, _), seed in zip(scenes, SEEDS, strict=False):
        assert scene_collisions(scene) == [], seed


def test_scene_contents(scenes):
    n_surfaces = Counter(len(s.surfaces) for s, _ in scenes)
    assert set(n_surfaces) == {0, 1, 2, 3, 4}
    for scene, _ in scenes:
        assert len(scene.boxes) == 2 and set(scene.placements) == {"b0", "b1"}
        assert scene.table.top == pytest.approx(0.0)
        for box in scene.boxes:
            sx, sy, sz = box.size
            assert min(sx, sy) < 0.07  # graspable on at least one side
            assert 0.03 <= sx <= 0.12 and 0.03 <= sy <= 0.12 and 0.05 <= sz <= 0.18
        for name, pose in scene.placements.items():
            r = math.hypot(pose.x, pose.y)
            assert 0.25 < r < 0.95, (name, r)  # within the Panda's reach, off its base
            bottom = pose.z - scene.box(name).size[2] / 2
            tops = [s.top for s in scene.all_surfaces()]
            assert min(abs(bottom - t) for t in tops) < 1e-9  # stands on a surface
        for s in scene.surfaces:
            assert 0.0 < s.bottom < s.top <= 0.55 + 1e-9


def test_all_three_placement_types_occur(scenes):
    kinds = Counter(k for _, types in scenes for k in types.values())
    assert kinds[PlacementType.RANDOM] > 100
    assert kinds[PlacementType.NEAR] > 30
    assert kinds[PlacementType.UNDER] > 30


def test_under_boxes_are_covered_by_a_surface(scenes):
    n = 0
    for scene, types in scenes:
        for name, kind in types.items():
            if kind is not PlacementType.UNDER:
                continue
            pose, box = scene.placements[name], scene.box(name)
            assert abs(pose.z - box.size[2] / 2) < 1e-9  # on the table
            above = [s for s in scene.surfaces
                     if s.bottom >= pose.z + box.size[2] / 2
                     and footprints_overlap(Solid("b", pose.position, box.size, pose.yaw)
                                            .corners_xy(), Solid(s.name, s.center, s.size,
                                                                 s.yaw).corners_xy())]
            assert above, (name, scene.source)
            n += 1
    assert n > 30


def test_near_boxes_are_close(scenes):
    gaps = []
    for scene, types in scenes:
        if types.get("b1") is PlacementType.NEAR:
            a, b = scene.placements["b0"], scene.placements["b1"]
            gaps.append(math.hypot(a.x - b.x, a.y - b.y))
    assert gaps and max(gaps) < 0.2


def test_five_box_scenes():
    for seed in range(60):
        scene = sample_scene(seed, n_boxes=5)
        assert len(scene.placements) == 5
        assert scene_collisions(scene) == []


def test_collision_primitive_known_answers():
    a = Solid("a", (0.0, 0.0, 0.5), (1.0, 1.0, 1.0))
    assert solids_intersect(a, Solid("b", (0.9, 0.0, 0.5), (1.0, 1.0, 1.0)))
    assert not solids_intersect(a, Solid("b", (1.0, 0.0, 0.5), (1.0, 1.0, 1.0)))  # touching
    assert not solids_intersect(a, Solid("b", (0.0, 0.0, 1.5), (1.0, 1.0, 1.0)))  # stacked
    # a diamond (half diagonal 0.354): its corner is at x = 0.446 (inside a) or 0.546 (outside)
    assert solids_intersect(a, Solid("d", (0.8, 0.0, 0.5), (0.5, 0.5, 1.0), math.pi / 4))
    assert not solids_intersect(a, Solid("d", (0.9, 0.0, 0.5), (0.5, 0.5, 1.0), math.pi / 4))
    # bounding boxes overlap but the rotated rectangle's own axis separates them
    e = Solid("e", (0.56, 0.56, 0.5), (0.5, 0.1, 1.0), -math.pi / 4)
    assert not solids_intersect(a, e)
    assert solids_intersect(a, Solid("e", (0.52, 0.52, 0.5), (0.5, 0.1, 1.0), -math.pi / 4))


def test_sample_placement_respects_obstacles():
    table = Surface("table", (0.0, 0.0, -0.025), (2.0, 2.0, 0.05))
    shelf = Surface("s0", (0.55, 0.0, 0.2), (0.3, 0.5, 0.02))
    box, other = Box("b0", (0.05, 0.05, 0.1)), Box("b1", (0.05, 0.06, 0.1))
    scene = Scene(table=table, surfaces=(shelf,), boxes=(box, other),
                  placements={"b1": Pose(0.5, 0.1, 0.05)})
    rng = np.random.default_rng(0)
    for kind in PlacementType:
        for _ in range(20):
            pose = sample_placement(rng, scene, box, kind)
            assert pose is not None
            trial = scene.with_placements({**scene.placements, "b0": pose})
            assert scene_collisions(trial) == []
            if kind is PlacementType.UNDER:
                assert pose.z == pytest.approx(0.05)
            if kind is PlacementType.NEAR:
                assert math.hypot(pose.x - 0.5, pose.y - 0.1) < 0.2
    # nothing high enough to go under, no other box to go near
    low = Scene(table=table, surfaces=(Surface("s0", (0.55, 0, 0.06), (0.3, 0.5, 0.02)),),
                boxes=(box,))
    assert sample_placement(rng, low, box, PlacementType.UNDER) is None
    assert sample_placement(rng, low, box, PlacementType.NEAR) is None


def test_without_box_and_keepout():
    scene = sample_scene(5)
    rest = without_box(scene, "b0")
    assert set(rest.placements) == {"b1"} and set(scene.placements) == {"b0", "b1"}
    inside = scene.with_placements({**scene.placements, "b0": Pose(0.0, 0.0, 0.06)})
    assert any("robot_base" in p for p in scene_collisions(inside))
    assert {k.name for k in ROBOT_KEEPOUT} == {"robot_base", "robot_home_arm"}


def test_scenes_pass_the_scene_file_validator(scenes):
    """Cross-check with geometry's own, independently written placement validator."""
    from geometry.scene_file import validate_placements

    for scene, _ in scenes[:150]:
        assert validate_placements(scene) == [], scene.source
    for seed in range(40):
        assert validate_placements(sample_scene(seed, n_boxes=5)) == []


# ------------------------------------------------------------------ the "cupboards" layout

@pytest.fixture(scope="module")
def cupboard_scenes():
    from learn.scene_sampler import layout_config
    return [sample_scene_typed(s, 2, layout_config("cupboards")) for s in SEEDS]


def test_the_paper_layout_is_the_default_byte_for_byte():
    from learn.scene_sampler import DEFAULT_CONFIG, LAYOUTS, layout_config
    assert layout_config("paper") is DEFAULT_CONFIG is LAYOUTS["paper"]
    for seed in range(20):
        assert repr(sample_scene(seed, 2, layout_config("paper"))) == repr(sample_scene(seed))
    with pytest.raises(ValueError, match="unknown scene layout 'attic'.*paper, cupboards"):
        layout_config("attic")


def test_cupboard_scenes_are_valid_and_stack_shelves(cupboard_scenes):
    from geometry.scene_file import validate_placements

    stacked = 0
    for (scene, _), seed in zip(cupboard_scenes, SEEDS, strict=False):
        assert scene_collisions(scene) == [], seed
        assert validate_placements(scene) == [], seed
        for s in scene.surfaces:
            assert 0.0 < s.bottom < s.top <= 0.80 + 1e-9
            over = [o for o in scene.surfaces if o.name != s.name and o.bottom > s.top
                    and math.hypot(o.center[0] - s.center[0], o.center[1] - s.center[1]) < 1e-9]
            for o in over:  # a shelf over another: same footprint, room for a box between
                assert o.size[:2] == s.size[:2] and o.yaw == s.yaw
                assert o.bottom - s.top >= 0.12 - 1e-9
            stacked += bool(over)
    assert stacked > 60  # lower shelves of a cupboard, in 300 scenes


def test_cupboard_under_boxes_stand_on_a_lower_shelf_or_the_table(cupboard_scenes):
    on_shelf = on_table = 0
    for scene, types in cupboard_scenes:
        for name, kind in types.items():
            if kind is not PlacementType.UNDER:
                continue
            pose, box = scene.placements[name], scene.box(name)
            bottom, top = pose.z - box.size[2] / 2, pose.z + box.size[2] / 2
            support = [s for s in scene.all_surfaces() if abs(s.top - bottom) < 1e-9]
            assert support, (name, scene.source)
            corners = Solid("b", pose.position, box.size, pose.yaw).corners_xy()
            above = [s for s in scene.surfaces if s.bottom >= top and footprints_overlap(
                corners, Solid(s.name, s.center, s.size, s.yaw).corners_xy())]
            assert above, (name, scene.source)  # covered, as in the paper's layout
            if bottom > 1e-9:
                on_shelf += 1
            else:
                on_table += 1
    assert on_shelf > 20 and on_table > 20


def test_cupboard_place_targets_follow_the_layout():
    """Place targets are drawn by the layout's sampler too: some UNDER targets stand on a
    shelf, none do in the paper's layout."""
    from learn.labels import place_targets
    from learn.scene_sampler import layout_config

    def shelf_unders(cfg):
        n = 0
        for seed in range(80):
            scene = sample_scene(seed, 2, cfg)
            for bi in range(2):
                for kind, pose in place_targets(scene, bi, seed, cfg):
                    box = scene.boxes[bi]
                    n += kind is PlacementType.UNDER and pose.z - box.size[2] / 2 > 1e-9
        return n
    assert shelf_unders(layout_config("paper")) == 0
    assert shelf_unders(layout_config("cupboards")) > 10
