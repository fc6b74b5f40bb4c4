"""The "rows" scene layout: deterministic per seed, collision-free, with tight rows of boxes on
a tray and boxes under plates just above their tops; the other layouts stay byte for byte as
they were (pinned digests of scenes and place targets)."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from geometry.scene_file import validate_placements
from learn.labels import place_targets
from learn.scene_sampler import (
    PlacementType,
    box_solid,
    clearance_above,
    footprints_overlap,
    layout_config,
    sample_scene,
    sample_scene_typed,
    scene_collisions,
    surface_solid,
)

ROWS = layout_config("rows")
SEEDS = range(40)

# sha256 over repr(scene) and repr(place targets) of seeds 0-19 (odd: 2 boxes, even: 5),
# measured before the "rows" layout was added (rows: when its fine-tuning set was made)
PINNED = {
    "paper": "86c083a72feb1287691162448f7d5e48c3da99215216830cc7e7bc6b95fd0ded",
    "cupboards": "9dee0ccb98232aae6070484e0ce1d5ac367a3d484cd1bb2bff2dbce33a8fcfe6",
    "reach": "a77988e2c25cec4c0ec2bc70e0f51b2ca45931deece8e2f6ce079be347fc58f9",
    "rows": "4b8a74768f8236db3e5d741582dd952ff121b0471aeb26b6e3ed90a2343d29da",
}


@pytest.fixture(scope="module")
def row_scenes():
    return [sample_scene_typed(s, 5 + s % 6, ROWS) for s in SEEDS]


def _digest(layout: str) -> str:
    cfg, h = layout_config(layout), hashlib.sha256()
    for seed in range(20):
        scene = sample_scene(seed, 2 if seed % 2 else 5, cfg)
        h.update(repr(scene).encode())
        for bi in range(len(scene.boxes)):
            h.update(repr(place_targets(scene, bi, seed, cfg)).encode())
    return h.hexdigest()


@pytest.mark.parametrize("layout", sorted(PINNED))
def test_the_layouts_are_unchanged(layout):
    assert _digest(layout) == PINNED[layout]


def test_same_seed_same_scene():
    assert repr(sample_scene(11, 6, ROWS)) == repr(sample_scene(11, 6, ROWS))
    assert sample_scene(11, 6, ROWS) != sample_scene(12, 6, ROWS)


def test_row_scenes_are_collision_free_and_complete(row_scenes):
    for (scene, types), seed in zip(row_scenes, SEEDS, strict=True):
        assert scene_collisions(scene) == [], seed
        assert validate_placements(scene) == [], seed
        assert len(scene.boxes) == 5 + seed % 6 and set(types) == set(scene.placements)
        for s in scene.surfaces:
            assert 0.0 < s.bottom < s.top <= ROWS.cupboard_top + 1e-9


def _gap(scene, a: str, b: str) -> float:
    """Smallest distance between the footprints of boxes a and b (they do not overlap):
    the largest separation over the four edge normals of both rectangles."""
    ca = box_solid(scene.box(a), scene.placements[a]).corners_xy()
    cb = box_solid(scene.box(b), scene.placements[b]).corners_xy()
    best = 0.0
    for corners in (ca, cb):
        for i in range(2):
            edge = corners[(i + 1) % 4] - corners[i]
            axis = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            pa, pb = ca @ axis, cb @ axis
            best = max(best, float(pb.min() - pa.max()), float(pa.min() - pb.max()))
    return best


def test_every_scene_has_a_tight_row_on_a_low_tray(row_scenes):
    for scene, _types in row_scenes:
        tray = scene.surfaces[0]
        assert tray.top <= ROWS.tray_top[1] + 1e-9
        on_tray = [n for n, p in scene.placements.items()
                   if abs(p.z - scene.box(n).size[2] / 2 - tray.top) < 1e-9
                   and footprints_overlap(box_solid(scene.box(n), p).corners_xy(),
                                          surface_solid(tray).corners_xy())]
        gaps = sorted(_gap(scene, a, b) for i, a in enumerate(on_tray) for b in on_tray[i + 1:])
        # a neighbour a finger apart
        assert any(0.004 < g < 0.031 for g in gaps), (scene.source, gaps)


def test_boxes_stand_under_low_plates_and_under_racks(row_scenes):
    low = racks = 0
    for scene, types in row_scenes:
        clear = [clearance_above(scene, scene.box(n), p) for n, p in scene.placements.items()
                 if types[n] is PlacementType.UNDER]
        low += any(c is not None and c < 0.05 for c in clear)
        tray = scene.surfaces[0]
        racks += any(s.center[:2] == tray.center[:2] and s.size[:2] == tray.size[:2]
                     and s.bottom > tray.top for s in scene.surfaces[1:])
    assert low >= 10 and racks >= 10, (low, racks)  # of 40 scenes


def test_row_place_targets_include_tight_and_under_targets():
    kinds = set()
    for seed in range(6):
        scene = sample_scene(seed, 5, ROWS)
        for bi in range(5):
            kinds |= {k for k, _ in place_targets(scene, bi, seed, ROWS)}
    assert kinds == set(PlacementType)
