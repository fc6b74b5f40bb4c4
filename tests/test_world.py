"""World: building from a scene, box bookkeeping, attach/detach, collision queries."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from geometry.grasp_types import GraspType as G
from geometry.grasps import invert, nominal_grasp, pose_matrix
from geometry.robot import HOME_Q, LOWER, UPPER, p
from geometry.scene import Box, Pose, Scene, Surface
from geometry.trajectory import _PairwiseChecker
from geometry.world import World

TABLE = Surface("table", (0.4, 0.0, -0.025), (1.6, 1.6, 0.05))
SHELF = Surface("shelf", (0.55, -0.4, 0.25), (0.3, 0.3, 0.02))
BOXES = (Box("a", (0.05, 0.05, 0.08)), Box("b", (0.05, 0.05, 0.08)))
SCENE = Scene(TABLE, (SHELF,), BOXES, (), {"a": Pose(0.5, 0.0, 0.04), "b": Pose(0.5, 0.2, 0.04)})


@pytest.fixture()
def world():
    with World(SCENE) as w:
        yield w


def _hand_at(world):
    """A point inside the palm at HOME_Q (the hand points down; the palm is above the TCP)."""
    pos, _ = world.robot.fk(HOME_Q)
    return pos + np.array([0.0, 0.0, 0.07])


def test_home_is_free_and_boxes_on_the_table_do_not_collide(world):
    assert world.collision(HOME_Q) is None
    assert world.placements() == SCENE.placements


def test_arm_into_the_table_names_link_and_table(world):
    q = HOME_Q.copy()
    q[1] = 1.5                                   # shoulder forward: the arm dives into the table
    c = world.collision(q)
    assert c is not None and "table" in c.names and c.distance < 0
    assert c.a.startswith("panda_")


def test_box_at_the_hand_is_named_and_moving_it_clears(world):
    hand = _hand_at(world)
    world.set_box_pose("a", Pose(hand[0], hand[1], hand[2]))
    c = world.collision(HOME_Q)
    assert c is not None and "a" in c.names
    world.set_box_pose("a", Pose(0.5, 0.0, 0.04))
    assert world.collision(HOME_Q) is None


def test_a_collision_names_everything_the_robot_touches_deepest_first(world):
    """Box a in the palm and box b just touching the fingers' side: the collision is the
    deepest pair, and `touching` names both boxes with their depths, deepest first (what a
    failure memory needs to know what else was in the way)."""
    hand = _hand_at(world)
    world.set_box_pose("a", Pose(hand[0], hand[1], hand[2]))
    c = world.collision(HOME_Q)
    assert c is not None and c.b == "a"
    deep = dict(c.touching)["a"]
    assert deep == pytest.approx(-c.distance) and deep > 0
    for dy in np.linspace(0.2, 0.0, 81):       # slide b in from the side until it touches
        world.set_box_pose("b", Pose(hand[0], hand[1] + dy, hand[2] - 0.06))
        touching = dict(world.collision(HOME_Q).touching)
        if "b" in touching:
            break
    else:
        pytest.fail("b never touched the hand")
    c = world.collision(HOME_Q)
    names = [n for n, _ in c.touching]
    assert set(names) >= {"a", "b"} and names.index("a") < names.index("b")
    assert dict(c.touching)["b"] < 0.005       # b came in 2.5 mm at a time
    assert [d for _, d in c.touching] == sorted((d for _, d in c.touching), reverse=True)
    assert c.b == names[0]


def test_remove_and_add_box(world):
    hand = _hand_at(world)
    world.set_box_pose("b", Pose(hand[0], hand[1], hand[2]))
    assert world.collision(HOME_Q) is not None
    world.remove_box("b")
    assert not world.has_box("b") and world.collision(HOME_Q) is None
    world.add_box(SCENE.box("b"), Pose(hand[0], hand[1], hand[2]))
    assert "b" in world.collision(HOME_Q).names


def test_self_collision_is_reported_and_agrees_with_pairwise_check(world):
    rng = np.random.default_rng(7)
    checker = _PairwiseChecker(world, world.tolerance)
    found = 0
    for q in rng.uniform(LOWER, UPPER, size=(300, 7)):
        c = world.collision(q)
        hit = checker.collision()                # independent, same configuration
        assert (c is None) == (hit is None), (q, c, hit)
        if c is not None and c.a.startswith("panda") and c.b.startswith("panda"):
            found += 1
    assert found > 0


def _held_matrix(world):
    pos, quat = p.getBasePositionAndOrientation(world.held.body, physicsClientId=world.client)
    return pose_matrix(pos, quat)


def test_attached_box_moves_with_the_hand(world):
    box_pose = world.box_pose("a")
    g = nominal_grasp(SCENE.box("a"), box_pose, G.TOP_Y)
    pos, quat = g.hand_pose(box_pose)
    q = world.robot.ik(pos, quat, np.random.default_rng(0))
    assert q is not None
    world.set_q(q)
    world.attach("a", g)
    assert not world.has_box("a") and world.held.name == "a"
    at = world.held_box_pose()
    assert np.allclose(at.position, box_pose.position, atol=1e-3)
    assert world.collision(q) is None          # resting on the table, between the fingers
    hand_T_box = invert(pose_matrix(*world.robot.tcp_pose())) @ _held_matrix(world)
    q2 = q.copy()
    q2[1] -= 0.3                               # lift the arm (tilting the hand)
    world.set_q(q2)
    assert _held_matrix(world)[2, 3] > box_pose.z + 0.05
    hand_T_box2 = invert(pose_matrix(*world.robot.tcp_pose())) @ _held_matrix(world)
    assert np.allclose(hand_T_box, hand_T_box2, atol=1e-6)
    q3 = q.copy()
    q3[0] += 0.4                               # swing: the box stays upright, moves along
    world.set_q(q3)
    moved = world.held_box_pose()
    assert np.allclose(_held_matrix(world)[:3, 3], moved.position, atol=1e-9)
    assert moved.yaw == pytest.approx(0.4, abs=1e-3)
    released = world.detach()
    assert world.has_box("a") and world.held is None
    assert np.allclose(released.position, moved.position)


def test_held_box_hitting_another_box_names_both(world):
    box_pose = world.box_pose("a")
    g = nominal_grasp(SCENE.box("a"), box_pose, G.TOP_Y)
    q = world.robot.ik(*g.hand_pose(box_pose), np.random.default_rng(0))
    world.set_q(q)
    world.attach("a", g)
    # put "b" where the held box is
    world.set_box_pose("b", Pose(box_pose.x, box_pose.y, box_pose.z + 0.01))
    c = world.collision(q)
    assert c is not None and set(c.names) == {"a", "b"}


def test_reset_to_new_placements(world):
    world.reset(SCENE.with_placements({"a": Pose(0.3, 0.3, 0.04)}))
    assert world.placements() == {"a": Pose(0.3, 0.3, 0.04)}
    assert not world.has_box("b")


def test_two_worlds_are_independent():
    with World(SCENE) as w1, World(SCENE) as w2:
        hand = _hand_at(w1)
        w1.set_box_pose("a", Pose(hand[0], hand[1], hand[2]))
        assert w1.collision(HOME_Q) is not None
        assert w2.collision(HOME_Q) is None


def test_stdout_stays_clean():
    code = ("from geometry.scene import *; from geometry.world import World; "
            "w = World(Scene(Surface('t', (0, 0, -0.025), (1, 1, 0.05)))); w.close()")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout == ""


def test_answer_does_not_depend_on_the_previous_query(world):
    rng = np.random.default_rng(5)
    for q in rng.uniform(LOWER, UPPER, size=(150, 7)):
        fresh = world.collision(q)
        world.collision(q + rng.normal(0, 0.02, 7))     # a nearby configuration first
        again = world.collision(q)
        assert fresh == again



def test_a_box_picked_and_put_down_again_answers_as_in_a_fresh_world(world):
    """PyBullet keeps collision filter pairs by body id after the body is removed, and reuses
    ids: the hand/finger filter of a held box must not survive into the box standing again
    (it did, after a few pick cycles: a later transit passed the hand through a box placed
    earlier in the plan; before the fix ~40% of these configurations disagreed)."""
    rng = np.random.default_rng(0)
    box_pose = world.box_pose("a")
    for gt in (G.TOP_Y, G.TOP_X, G.FRONT):
        g = nominal_grasp(SCENE.box("a"), box_pose, gt)
        q = world.robot.ik(*g.hand_pose(box_pose), rng)
        assert q is not None
        world.set_q(q)
        world.attach("a", g)
        world.detach(box_pose)
    q_grasp = world.robot.ik(*nominal_grasp(SCENE.box("a"), box_pose, G.TOP_Y)
                             .hand_pose(box_pose), rng)
    hits = 0
    with World(SCENE) as fresh:
        for _ in range(200):
            q = np.clip(q_grasp + rng.normal(0, 0.08, 7), LOWER, UPPER)
            c = world.collision(q)
            assert c == fresh.collision(q)
            hits += c is not None and "a" in c.names
    assert hits > 20      # the sample does probe the box
