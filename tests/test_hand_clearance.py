"""geometry.clearance: how far the nominal grasp's hand is from everything, per grasp type.

Checked on hand-built scenes where the answer is known (a neighbour 1 cm beside a box blocks the
grasps whose fingers or palm go there and no others; a shelf just above a box blocks the top
grasps), on the signed distance itself (property test), and on the mirror symmetry that
training augmentation and mirror averaging rely on (real sampled scenes)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry import clearance as cl
from geometry.grasp_types import GRASP_ORDER
from geometry.grasp_types import GraspType as G
from geometry.scene import Box, Pose, Scene, Surface
from learn import config as learn_config
from learn.mirror import mirror_clearance, mirror_scene
from learn.scene_sampler import sample_scene

TABLE = Surface("table", (0.0, 0.0, -0.025), (2.0, 2.0, 0.05))
BOX = Box("a", (0.04, 0.04, 0.12))
AT = Pose(0.5, 0.0, 0.06, 0.0)


def rows(values: np.ndarray) -> dict[G, dict[str, float]]:
    v = values.reshape(len(GRASP_ORDER), cl.N_PER_GRASP)
    return {g: {p: round(float(x), 6) for p, x in zip(cl.PARTS, v[i], strict=False)}
            for i, g in enumerate(GRASP_ORDER)}


def scene(*others: tuple[Box, Pose], surfaces: tuple[Surface, ...] = ()) -> Scene:
    return Scene(table=TABLE, surfaces=surfaces, boxes=(BOX, *(b for b, _ in others)),
                 placements={"a": AT, **{b.name: p for b, p in others}})


def test_layout_agrees_with_learn():
    assert cl.N_CLEARANCE == learn_config.N_CLEARANCE == len(cl.FEATURE_NAMES)
    assert cl.N_PER_GRASP == learn_config.CLEARANCE_PER_GRASP
    x = np.arange(cl.N_CLEARANCE, dtype=np.float32)
    np.testing.assert_array_equal(mirror_clearance(x), x[list(cl.MIRROR_ORDER)])


def test_a_lone_box_is_free_from_above_and_near_the_table_from_the_sides():
    r = rows(cl.hand_clearance(scene(), "a", AT))
    for g in (G.TOP_X, G.TOP_Y):
        assert r[g]["palm"] == r[g]["wrist"] == cl.HIGH
        # the fingertips stop 18 mm into a 12 cm box: 9 cm above the table
        assert r[g]["fingers"] == pytest.approx(0.12 - 0.018 - 0.011, abs=1e-3)
    for g in (G.FRONT, G.REAR, G.LEFT, G.RIGHT):
        # a side grasp sits 6.2 cm up: the 6.8 cm palm and the 9 cm wrist clear the table
        assert r[g]["palm"] == pytest.approx(0.062 - 0.034, abs=1e-3)
        assert r[g]["wrist"] == pytest.approx(0.062 - 0.045, abs=1e-3)


def test_a_neighbour_one_centimetre_to_the_left_blocks_only_the_grasps_that_go_there():
    """Left = +y. The fingers of top_y, front and rear close along y, so one of them comes down
    in the neighbour; a left grasp comes from +y, and its palm meets it. top_x and right keep
    their room."""
    n = Box("n", (0.04, 0.10, 0.12))
    r = rows(cl.hand_clearance(scene((n, Pose(0.5, 0.02 + 0.01 + 0.05, 0.06, 0.0))), "a", AT))
    for g in (G.TOP_Y, G.FRONT, G.REAR):
        # the finger's inner face is 3.9 cm out, the neighbour starts at 3 cm: in by 2.9 cm
        assert r[g]["fingers"] == pytest.approx(-0.029, abs=1e-3)
    assert r[G.LEFT]["palm"] < 0.0 and r[G.LEFT]["approach"] < 0.0
    for g in (G.TOP_X, G.RIGHT):
        assert min(r[g].values()) > 0.0


def test_a_shelf_just_above_blocks_the_top_grasps():
    """A 2 cm shelf 2 cm above the box: thinner than the palm, and caught all the same."""
    shelf = Surface("shelf", (0.5, 0.0, 0.12 + 0.02 + 0.01), (0.3, 0.3, 0.02))
    r = rows(cl.hand_clearance(scene(surfaces=(shelf,)), "a", AT))
    for g in (G.TOP_X, G.TOP_Y):
        assert r[g]["palm"] < 0.0 and r[g]["approach"] < 0.0
    for g in (G.FRONT, G.REAR, G.LEFT, G.RIGHT):
        assert min(r[g].values()) > 0.0


def test_a_side_too_wide_for_the_fingers_gets_the_floor_value():
    wide = Box("a", (0.10, 0.04, 0.12))    # 10 cm along x: no finger pair closes along x
    s = Scene(table=TABLE, surfaces=(), boxes=(wide,), placements={"a": AT})
    r = rows(cl.hand_clearance(s, "a", AT))
    for g in (G.TOP_X, G.LEFT, G.RIGHT):    # these close along x
        assert all(v == cl.LOW for v in r[g].values())
    assert r[G.TOP_Y]["palm"] == cl.HIGH


def test_the_box_itself_is_no_obstacle_and_a_place_target_works_without_it():
    """Place: the held box is absent from the scene, the pose is the target."""
    s = Scene(table=TABLE, surfaces=(), boxes=(BOX,), placements={})
    np.testing.assert_array_equal(cl.hand_clearance(s, "a", AT),
                                  cl.hand_clearance(scene(), "a", AT))
    with pytest.raises(KeyError):
        cl.hand_clearance(s, "nope", AT)


def _cuboid(x, y, z, hx, hy, hz, yaw):
    return np.array([[x, y, z, hx, hy, hz, yaw]])


@settings(max_examples=80, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(-0.05, 0.3), st.floats(-0.04, 0.3),
       st.floats(-0.2, 0.2))
def test_separation_of_turned_cuboids(yaw, d, dz, slide):
    """Two cuboids turned alike, d apart across a face (overlapping by -d when negative): the
    gap is d; stacked dz apart, dz; both at once, the hypotenuse; symmetric in its inputs."""
    c, s = math.cos(yaw), math.sin(yaw)
    a = _cuboid(0.3, -0.2, 0.4, 0.1, 0.2, 0.05, yaw)
    off = 0.1 + 0.05 + d                       # along a's x: half sizes 0.1 and 0.05, then d
    side = np.clip(slide, -0.1, 0.1)           # slid along a's y, still facing
    b = _cuboid(0.3 + c * off - s * side, -0.2 + s * off + c * side, 0.4, 0.1, 0.05, 0.2,
                yaw + math.pi / 2)             # turned 90 degrees: 0.05 along a's x
    assert cl.separation(a, b)[0, 0] == pytest.approx(d, abs=1e-9)
    up = b.copy()
    up[0, :3] = (0.3 - s * side, -0.2 + c * side, 0.4 + 0.05 + 0.2 + dz)
    assert cl.separation(a, up)[0, 0] == pytest.approx(dz, abs=1e-9)
    both = b.copy()
    both[0, 2] = up[0, 2]
    want = math.hypot(d, dz) if d > 0 and dz > 0 else max(d, dz)
    assert cl.separation(a, both)[0, 0] == pytest.approx(want, abs=1e-9)
    assert cl.separation(both, a)[0, 0] == pytest.approx(want, abs=1e-9)


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_mirrored_scene_swaps_left_and_right_and_nothing_else(seed):
    s = sample_scene(seed, 2)
    m = mirror_scene(s)
    for box in s.boxes:
        a = cl.hand_clearance(s, box.name, s.placements[box.name])
        b = cl.hand_clearance(m, box.name, m.placements[box.name])
        np.testing.assert_allclose(mirror_clearance(a), b, atol=1e-6)
