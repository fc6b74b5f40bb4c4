"""Grasp types, faces, graspability, candidates, nominal grasp and pre-grasp."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry.grasp_types import GraspType as G
from geometry.grasps import (
    PREGRASP_DISTANCE,
    grasp_candidates,
    graspable,
    invert,
    nominal_grasp,
    pose_matrix,
)
from geometry.robot import FINGERTIP_BEYOND_TCP, MAX_GRASP_WIDTH
from geometry.scene import Box, Pose

BOX = Box("b", (0.05, 0.06, 0.10))
POSE = Pose(0.5, 0.1, 0.05)

APPROACH = {G.TOP_X: (0, 0, -1), G.TOP_Y: (0, 0, -1), G.FRONT: (1, 0, 0), G.REAR: (-1, 0, 0),
            G.LEFT: (0, -1, 0), G.RIGHT: (0, 1, 0)}
CLOSING = {G.TOP_X: (1, 0, 0), G.TOP_Y: (0, 1, 0), G.FRONT: (0, 1, 0), G.REAR: (0, 1, 0),
           G.LEFT: (1, 0, 0), G.RIGHT: (1, 0, 0)}


@pytest.mark.parametrize("gt", list(G))
def test_axes_seen_from_the_robot(gt):
    g = nominal_grasp(BOX, POSE, gt)
    T = g.hand_matrix(POSE)
    assert np.allclose(T[:3, 2], APPROACH[gt], atol=1e-9)
    assert abs(T[:3, 1] @ np.array(CLOSING[gt], float)) == pytest.approx(1.0)
    if gt not in (G.TOP_X, G.TOP_Y):
        assert abs(T[2, 0]) == pytest.approx(1.0)            # gripper horizontal
    # a proper rotation
    assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)


@pytest.mark.parametrize("gt", list(G))
def test_grasp_point_inside_the_box_and_fingertips_clear_of_the_support(gt):
    for g in grasp_candidates(BOX, POSE, gt, np.random.default_rng(0), 12):
        local = g.box_T_hand[:3, 3]
        half = np.array(BOX.size) / 2
        assert np.all(np.abs(local) <= half + 1e-9)
        tip = local + FINGERTIP_BEYOND_TCP * g.box_T_hand[:3, 2]
        assert tip[2] > -half[2]                               # not into the support


def test_yawed_box_uses_the_face_closest_to_the_direction():
    yaw = math.radians(80)                  # box x axis now points almost along world y
    pose = Pose(0.5, 0.0, 0.05, yaw)
    g = nominal_grasp(BOX, pose, G.FRONT)
    T = g.hand_matrix(pose)
    assert np.allclose(T[:3, 2], (math.cos(yaw - math.pi / 2), math.sin(yaw - math.pi / 2), 0),
                       atol=1e-9)          # perpendicular to the box's -y face... i.e. its +y
    assert abs(T[:3, 2] @ np.array([1.0, 0, 0])) > math.cos(math.radians(11))
    # closing along the box's own x axis, whose extent is 0.05
    assert abs(g.box_T_hand[:3, 1] @ np.array([1.0, 0, 0])) == pytest.approx(1.0)


def test_graspable_by_width():
    wide = Box("w", (MAX_GRASP_WIDTH + 0.01, 0.05, 0.1))
    p = Pose(0.5, 0.0, 0.05)
    assert not graspable(wide, p, G.TOP_X)
    assert graspable(wide, p, G.TOP_Y)
    assert graspable(wide, p, G.FRONT) and graspable(wide, p, G.REAR)
    assert not graspable(wide, p, G.LEFT) and not graspable(wide, p, G.RIGHT)
    assert grasp_candidates(wide, p, G.LEFT, np.random.default_rng(0), 5) == []
    # rotated by 90 degrees the same box swaps roles
    p90 = Pose(0.5, 0.0, 0.05, math.pi / 2)
    assert graspable(wide, p90, G.TOP_X) and not graspable(wide, p90, G.TOP_Y)


def test_candidates_nominal_first_deterministic_and_distinct():
    a = grasp_candidates(BOX, POSE, G.FRONT, np.random.default_rng(4), 8)
    b = grasp_candidates(BOX, POSE, G.FRONT, np.random.default_rng(4), 8)
    assert len(a) == 8
    assert a[0].params == nominal_grasp(BOX, POSE, G.FRONT).params
    assert [g.params for g in a] == [g.params for g in b]
    assert len({g.params for g in a}) == 8


def test_pregrasp_is_back_along_the_approach():
    for gt in G:
        g = nominal_grasp(BOX, POSE, gt)
        pos, quat = g.hand_pose(POSE)
        pre, pquat = g.pregrasp_pose(POSE)
        assert np.allclose(pos - pre, PREGRASP_DISTANCE * np.array(APPROACH[gt], float))
        assert np.allclose(np.abs(quat), np.abs(pquat))


def test_grasp_is_box_relative_so_a_place_reuses_it():
    g = nominal_grasp(BOX, POSE, G.TOP_Y)
    target = Pose(0.3, -0.2, 0.2, 0.0)
    T = pose_matrix(*g.hand_pose(target))
    box_in_hand = invert(T) @ np.array([target.x, target.y, target.z, 1.0])
    assert np.allclose(box_in_hand[:3], invert(g.box_T_hand)[:3, 3], atol=1e-9)


def test_max_width_fits_between_the_open_fingers_and_wider_does_not():
    from geometry.scene import Scene, Surface
    from geometry.world import World

    pose = Pose(0.5, 0.0, 0.05)
    fits = Box("fits", (MAX_GRASP_WIDTH, 0.05, 0.10))
    g = nominal_grasp(fits, pose, G.TOP_X)
    scene = Scene(Surface("table", (0.4, 0.0, -0.025), (1.6, 1.6, 0.05)), (), (fits,), (),
                  {"fits": pose})
    with World(scene) as w:
        q = w.robot.ik(*g.hand_pose(pose), np.random.default_rng(0))
        assert q is not None
        assert w.collision(q) is None
        w.remove_box("fits")
        w.add_box(Box("too_wide", (0.082, 0.05, 0.10)), pose)   # inner gap of the fingers ~0.078
        c = w.collision(q)
        assert c is not None and "too_wide" in c.names
        assert {"panda_leftfinger", "panda_rightfinger"} & set(c.names)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=6, max_size=6))
def test_the_grasp_frames_cross_product_is_numpys(v):
    """The grasps' hand frames use a scalar 3-vector cross product (np.cross's axis handling
    was most of a nominal grasp's time); it gives numpy's floats exactly."""
    from geometry.grasps import _cross

    a, b = np.array(v[:3]), np.array(v[3:])
    assert np.array_equal(_cross(a, b), np.cross(a, b))
