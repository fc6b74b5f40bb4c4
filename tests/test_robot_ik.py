"""Panda model: limits, FK in the grasp frame, IK accuracy, limits and determinism."""

from __future__ import annotations

import numpy as np
import pytest

from geometry.grasps import pose_matrix
from geometry.robot import (
    HOME_Q,
    IK_ANG_TOL,
    IK_POS_TOL,
    JOINT_NAMES,
    LOWER,
    UPPER,
    p,
    quat_angle,
    within_limits,
)
from geometry.scene import Scene, Surface
from geometry.world import World


@pytest.fixture(scope="module")
def world():
    with World(Scene(Surface("table", (0.4, 0.0, -0.025), (1.6, 1.6, 0.05)))) as w:
        yield w


def test_limits_match_the_urdf(world):
    body, cid = world.robot.body, world.client
    for j, name in enumerate(JOINT_NAMES):
        info = p.getJointInfo(body, j, physicsClientId=cid)
        assert info[1].decode() == name
        assert info[8] == pytest.approx(LOWER[j]) and info[9] == pytest.approx(UPPER[j])
    assert within_limits(HOME_Q)


def test_fk_home_hand_points_down_between_the_fingertips(world):
    pos, quat = world.robot.fk(HOME_Q)
    R = pose_matrix(pos, quat)[:3, :3]
    assert R[:, 2] @ np.array([0, 0, -1.0]) > 0.99        # approach axis down
    assert 0.3 < pos[0] < 0.7 and abs(pos[1]) < 1e-3 and 0.1 < pos[2] < 0.6
    # the frame is 0.105 m beyond the hand link along its z axis, midway between the fingers
    hand = p.getLinkState(world.robot.body, 8, computeForwardKinematics=True,
                          physicsClientId=world.client)
    assert np.linalg.norm(np.subtract(pos, hand[4])) == pytest.approx(0.105, abs=1e-6)
    f1 = p.getLinkState(world.robot.body, 9, physicsClientId=world.client)[4]
    f2 = p.getLinkState(world.robot.body, 10, physicsClientId=world.client)[4]
    mid = (np.array(f1) + np.array(f2)) / 2
    assert np.linalg.norm(np.cross(R[:, 2], mid - pos)) < 1e-6   # on the approach axis


def test_ik_round_trip_within_tolerance_and_limits(world):
    rng = np.random.default_rng(3)
    solved = 0
    for _ in range(10):
        q_true = rng.uniform(LOWER * 0.8, UPPER * 0.8)
        pos, quat = world.robot.fk(q_true)
        q = world.robot.ik(pos, quat, np.random.default_rng(0), restarts=6)
        if q is None:
            continue
        solved += 1
        assert within_limits(q)
        fp, fq = world.robot.fk(q)
        assert np.linalg.norm(fp - pos) < IK_POS_TOL
        assert quat_angle(fq, quat) < IK_ANG_TOL
    assert solved >= 8


def test_ik_far_target_is_none(world):
    quat = p.getQuaternionFromEuler([np.pi, 0, 0])
    assert world.robot.ik((1.5, 0.0, 0.04), quat, np.random.default_rng(0)) is None
    assert world.robot.ik((0.0, 0.0, 2.0), quat, np.random.default_rng(0)) is None


def test_ik_is_deterministic_for_a_seed(world):
    pos, quat = world.robot.fk(HOME_Q + 0.2)
    a = world.robot.ik(pos, quat, np.random.default_rng(11), seeds=[np.zeros(7)])
    b = world.robot.ik(pos, quat, np.random.default_rng(11), seeds=[np.zeros(7)])
    assert a is not None and np.array_equal(a, b)


def test_ik_prefers_the_seed_neighbourhood(world):
    q0 = HOME_Q + np.array([0.1, 0.1, -0.1, 0.1, 0.1, -0.1, 0.1])
    pos, quat = world.robot.fk(q0)
    q = world.robot.ik(pos, quat, np.random.default_rng(0), seeds=[q0 + 0.01])
    assert q is not None and np.max(np.abs(q - q0)) < 0.05
