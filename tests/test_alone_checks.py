"""Steps judged by what no state and no arm posture changes (`geometry.alone_checks`: no IK at
the hand pose, the hand in the fixed scene), with real PyBullet, and the grid of grasp
candidates they try (`geometry.grasps.grid_candidates`)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry.actions import FailureReason, check_pick
from geometry.alone_checks import never_pickable_alone, never_placeable_after
from geometry.grasp_types import GraspType as G
from geometry.grasps import grasp_candidates, graspable, grid_candidates, nominal_grasp
from geometry.robot import HOME_Q
from geometry.scene import Box, Pose, Scene, Surface
from geometry.world import World

TABLE = Surface("table", (0.5, 0.0, -0.025), (3.2, 3.2, 0.05))
# a plate 6 cm above the top of a 0.08 m box under it: no room for a hand from above
PLATE = Surface("plate", (0.6, 0.3, 0.15), (0.2, 0.2, 0.02))
BOX = Box("b", (0.05, 0.05, 0.08))
OTHER = Box("o", (0.05, 0.05, 0.08))
UNDER = Pose(0.6, 0.3, 0.04)
OPEN = Pose(0.5, -0.1, 0.04)
FAR = Pose(1.3, 0.0, 0.04)


@pytest.fixture(scope="module")
def world():
    with World(Scene(TABLE, (PLATE,), (BOX, OTHER), (), {})) as w:
        yield w


def test_a_pick_from_above_under_a_plate_fails_alone_and_one_from_the_side_passes(world):
    why = never_pickable_alone(world, BOX, UNDER, G.TOP_X)
    assert why is not None
    assert why[0] in (FailureReason.GRASP_COLLISION, FailureReason.APPROACH_COLLISION)
    assert "plate" in why[1]
    assert never_pickable_alone(world, BOX, UNDER, G.FRONT) is None
    assert not world.placements()  # the box is taken out again


def test_a_pick_out_of_reach_fails_alone_for_want_of_ik(world):
    why = never_pickable_alone(world, BOX, FAR, G.FRONT)
    assert why is not None and why[0] is FailureReason.NO_IK


def test_what_fails_alone_the_verifier_rejects_from_any_start(world):
    """The verifier's own check, with its own random candidates from ten seeds and with
    another box beside it, never passes a pick that fails alone."""
    assert never_pickable_alone(world, BOX, UNDER, G.TOP_Y) is not None
    world.add_box(BOX, UNDER)
    world.add_box(OTHER, OPEN)
    try:
        for seed in range(10):
            assert not check_pick(world, "b", G.TOP_Y, HOME_Q, seed=seed, transit=False).feasible
    finally:
        world.remove_box("b")
        world.remove_box("o")


def test_a_place_is_asked_after_the_pick_that_fixes_its_grasp(world):
    assert never_placeable_after(world, BOX, OPEN, Pose(0.45, 0.15, 0.04), G.FRONT) is None
    why = never_placeable_after(world, BOX, OPEN, FAR, G.FRONT)
    assert why is not None and why[0] is FailureReason.NO_IK
    # no pick at the start can take the grasp at all: the pick is to blame, not the place
    assert never_placeable_after(world, BOX, FAR, OPEN, G.FRONT) is None


def test_an_alone_check_refuses_a_world_with_boxes(world):
    world.add_box(OTHER, OPEN)
    try:
        with pytest.raises(ValueError, match="without boxes"):
            never_pickable_alone(world, BOX, UNDER, G.FRONT)
    finally:
        world.remove_box("o")


sizes = st.floats(0.02, 0.12)


@settings(max_examples=60, deadline=None)
@given(sizes, sizes, st.floats(0.03, 0.2), st.floats(-math.pi, math.pi),
       st.sampled_from(list(G)), st.integers(0, 2**16))
def test_the_grid_spans_what_random_candidates_sample(sx, sy, sz, yaw, g, seed):
    box, pose = Box("b", (sx, sy, sz)), Pose(0.5, 0.0, sz / 2, yaw)
    grid = grid_candidates(box, pose, g)
    if not graspable(box, pose, g):
        assert grid == []
        return
    assert grid[0].params == nominal_grasp(box, pose, g).params
    assert len(grid) == len({c.params for c in grid}) <= 20
    assert {c.params[0] for c in grid} == {0.0, 1.0}
    lo = np.min([c.params[1:] for c in grid], axis=0)
    hi = np.max([c.params[1:] for c in grid], axis=0)
    for c in grasp_candidates(box, pose, g, np.random.default_rng(seed), 12):
        assert np.all(np.asarray(c.params[1:]) >= lo - 1e-12)
        assert np.all(np.asarray(c.params[1:]) <= hi + 1e-12)
