"""The "reach" scene layout: valid scenes with boxes from the base's edge to beyond the arm's
reach, all inside the pictured workspace; place targets out there too; the real check labels
the far ring infeasible; the paper's layout does not change."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geometry.encoding import WORKSPACE
from learn.scene_sampler import (
    DEFAULT_CONFIG,
    box_solid,
    footprint_inside,
    layout_config,
    sample_scene,
    scene_collisions,
)

SEEDS = range(120)
REACH = layout_config("reach")


def table_radii(scene):
    """Distance from the base axis of every box standing on the table."""
    return [math.hypot(p.x, p.y) for n, p in scene.placements.items()
            if abs(p.z - scene.box(n).size[2] / 2 - scene.table.top) < 1e-9]


@pytest.fixture(scope="module")
def reach_scenes():
    return [sample_scene(s, 2, REACH) for s in SEEDS]


def test_reach_scenes_are_valid_deterministic_and_pictured(reach_scenes):
    for scene in reach_scenes:
        assert scene_collisions(scene) == [], scene.source
        for name, pose in scene.placements.items():
            corners = box_solid(scene.box(name), pose).corners_xy()
            assert np.all(np.abs(corners) <= WORKSPACE.x[1]), scene.source
    assert sample_scene(5, 2, REACH) == sample_scene(5, 2, REACH) != sample_scene(5)


def test_reach_boxes_span_from_the_base_to_beyond_reach(reach_scenes):
    far = np.array([r for s in reach_scenes for r in table_radii(s)])
    assert far.min() < 0.3 and far.max() > 1.05
    assert np.mean(far > 0.9) > 0.15  # the Panda reaches about 0.85 m
    paper = [r for s in SEEDS for r in table_radii(sample_scene(s))]
    assert max(paper) <= DEFAULT_CONFIG.table_radius[1] and not DEFAULT_CONFIG.table_area_uniform


def test_reach_place_targets_go_beyond_reach():
    from learn.labels import place_targets

    def far_targets(cfg):
        n = 0
        for seed in range(40):
            scene = sample_scene(seed, 2, cfg)
            for bi in range(2):
                n += sum(math.hypot(p.x, p.y) > 0.9 and footprint_inside(
                    np.array([[p.x, p.y]]), scene.table) for _, p in
                    place_targets(scene, bi, seed, cfg))
        return n
    assert far_targets(DEFAULT_CONFIG) == 0
    assert far_targets(REACH) > 10


def test_the_real_check_labels_the_far_ring_infeasible():
    from learn.labels import ITEM_PICK, label_scene

    seed = next(s for s in range(200)
                if max(table_radii(sample_scene(s, 2, REACH)), default=0.0) > 1.0)
    scene = sample_scene(seed, 2, REACH)
    part = label_scene(seed, 2, 32, place_grasps="one", layout="reach")
    far_items = [i for i in range(len(part.images)) if part.item_kind[i] == ITEM_PICK
                 and math.hypot(*part.item_pose[i][:2]) > 1.0]
    assert far_items, scene.source
    sel = np.isin(part.item, far_items)
    assert sel.any() and not part.label[sel].any()
    assert {part.reason[j] for j in np.flatnonzero(sel)} == {"no_ik"}
