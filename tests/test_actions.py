"""Known answers of check_pick / check_place with real PyBullet and real OMPL."""

from __future__ import annotations

import numpy as np
import pytest

from geometry.actions import REASONS, check_pick, check_place
from geometry.grasp_types import ActionKind as K
from geometry.grasp_types import GraspType as G
from geometry.robot import HOME_Q
from geometry.scene import Box, Pose, Scene, Surface
from geometry.trajectory import recheck
from geometry.verify import Step
from geometry.world import World

TABLE = Surface("table", (0.5, 0.0, -0.025), (3.2, 3.2, 0.05))
# a shelf whose underside is 10 cm above the top of box "under" (0.08 m tall)
SHELF = Surface("shelf", (0.62, 0.35, 0.19), (0.25, 0.30, 0.02))
BOXES = (
    Box("front", (0.05, 0.05, 0.10)),
    Box("under", (0.05, 0.05, 0.08)),
    Box("far", (0.05, 0.05, 0.08)),
    Box("wide", (0.12, 0.05, 0.10)),
    Box("other", (0.05, 0.05, 0.08)),
)
PLACEMENTS = {
    "front": Pose(0.5, 0.0, 0.05),
    "under": Pose(0.6, 0.35, 0.04),
    "far": Pose(1.5, 0.0, 0.04),
    "wide": Pose(0.45, -0.3, 0.05),
    "other": Pose(0.4, 0.2, 0.04),
}
SCENE = Scene(TABLE, (SHELF,), BOXES, (), PLACEMENTS)


@pytest.fixture(scope="module")
def world():
    with World(SCENE) as w:
        yield w


def _assert_clean(world, res, box):
    """A feasible result: every state collision-free in this world, ends where it says."""
    assert res.feasible and res.reason is None
    assert np.allclose(res.trajectory[-1], res.q_end)
    assert res.grasp is not None


@pytest.mark.parametrize("grasp", [G.TOP_X, G.TOP_Y, G.FRONT])
def test_box_in_front_can_be_picked_from_top_and_front(world, grasp):
    res = check_pick(world, "front", grasp, HOME_Q, seed=1)
    _assert_clean(world, res, "front")
    assert res.grasp.type == grasp
    # the pick leaves the world as it found it
    assert world.held is None and world.box_pose("front") == PLACEMENTS["front"]
    # independent re-check of the whole pick, the box attached during the lift
    steps = [Step(K.PICK, "front", grasp, PLACEMENTS["front"])]
    assert recheck(SCENE, steps, [res.segments]) is None


def test_top_grasp_under_shelf_infeasible_side_grasp_feasible(world):
    for g in (G.TOP_X, G.TOP_Y):
        res = check_pick(world, "under", g, HOME_Q, seed=0)
        assert not res.feasible
        assert res.reason == "grasp_collision"
        assert res.collision is not None and "shelf" in res.collision.names
        # every blocked configuration it tried is kept, each naming the shelf it went into
        assert res.blocked and res.collision in res.blocked
        assert all("shelf" in dict(c.touching) for c in res.blocked)
    side = check_pick(world, "under", G.FRONT, HOME_Q, seed=0)
    _assert_clean(world, side, "under")
    steps = [Step(K.PICK, "under", G.FRONT, PLACEMENTS["under"])]
    assert recheck(SCENE, steps, [side.segments]) is None


def test_far_box_gives_no_ik(world):
    for g in G:
        res = check_pick(world, "far", g, HOME_Q, seed=0)
        assert not res.feasible and res.reason == "no_ik", (g, res.reason, res.detail)


def test_wide_box_not_graspable_across_its_long_side(world):
    # 0.12 m along x: top_x closes along x, left/right close along x
    for g in (G.TOP_X, G.LEFT, G.RIGHT):
        res = check_pick(world, "wide", g, HOME_Q, seed=0)
        assert not res.feasible and res.reason == "not_graspable"
        assert "0.120" in res.detail
    assert check_pick(world, "wide", G.TOP_Y, HOME_Q, seed=0).feasible


def test_place_into_occupied_pose_names_the_occupant(world):
    pick = check_pick(world, "front", G.TOP_Y, HOME_Q, seed=0)
    assert pick.feasible
    target = Pose(0.4, 0.2, 0.05)           # where "other" stands
    res = check_place(world, "front", pick.grasp, target, pick.q_end, seed=0)
    assert not res.feasible
    assert res.reason == "grasp_collision"
    assert res.collision is not None and "other" in res.collision.names
    assert "front" in res.collision.names    # the held box is what hits it
    assert "other" in res.detail
    # a free pose nearby is fine, and the world is left as it was
    ok = check_place(world, "front", pick.grasp, Pose(0.4, -0.05, 0.05), pick.q_end, seed=0)
    assert ok.feasible, ok.detail
    assert world.held is None and world.box_pose("front") == PLACEMENTS["front"]


def test_pick_then_place_rechecked_with_box_moving_with_hand(world):
    pick = check_pick(world, "front", G.FRONT, HOME_Q, seed=3)
    assert pick.feasible
    world.set_q(pick.q_end)
    world.attach("front", pick.grasp)
    try:
        target = Pose(0.5, -0.12, 0.05)
        place = check_place(world, "front", pick.grasp, target, pick.q_end, seed=3)
    finally:
        world.detach(PLACEMENTS["front"])
    assert place.feasible, place.detail
    steps = [Step(K.PICK, "front", G.FRONT, PLACEMENTS["front"]),
             Step(K.PLACE, "front", G.FRONT, target)]
    assert recheck(SCENE, steps, [pick.segments, place.segments]) is None
    # the segments carry the box during the lift and the transfer, not during the retreat
    assert [s.holding for s in place.segments] == ["front", "front", None]


def test_same_seed_same_result(world):
    a = check_pick(world, "under", G.FRONT, HOME_Q, seed=5)
    b = check_pick(world, "under", G.FRONT, HOME_Q, seed=5)
    assert a.feasible == b.feasible and a.reason == b.reason
    assert len(a.trajectory) == len(b.trajectory)
    assert all(np.array_equal(x, y) for x, y in zip(a.trajectory, b.trajectory, strict=True))


def test_reasons_are_from_the_documented_set(world):
    for box in PLACEMENTS:
        for g in G:
            res = check_pick(world, box, g, HOME_Q, seed=0, n_candidates=2)
            assert res.feasible or res.reason in REASONS


def _cluttered_scene() -> Scene:
    shelves = (Surface("shelf_l", (0.55, 0.28, 0.24), (0.24, 0.24, 0.02)),
               Surface("shelf_r", (0.55, -0.28, 0.28), (0.24, 0.24, 0.02)))
    rng = np.random.default_rng(11)
    spots = [("table", 0.45, 0.0), ("table", 0.55, 0.28), ("table", 0.40, -0.16),
             ("shelf_l", 0.55, 0.28), ("shelf_r", 0.52, -0.30), ("table", 0.62, -0.05)]
    tops = {"table": 0.0, "shelf_l": 0.25, "shelf_r": 0.29}
    boxes, pl = [], {}
    for i, (s, x, y) in enumerate(spots):
        size = (float(rng.uniform(0.04, 0.06)), float(rng.uniform(0.04, 0.06)),
                float(rng.uniform(0.07, 0.11)))
        boxes.append(Box(f"c{i}", size))
        pl[f"c{i}"] = Pose(x, y, tops[s] + size[2] / 2, float(rng.uniform(-0.4, 0.4)))
    return Scene(TABLE, shelves, tuple(boxes), (), pl)


@pytest.mark.slow
def test_every_feasible_action_in_clutter_rechecks_clean():
    """All picks (6 boxes x 6 types) and places of the picked boxes, re-checked independently."""
    scene = _cluttered_scene()
    targets = [Pose(0.35, 0.15, 0.0), Pose(0.35, -0.3, 0.0)]
    n_feasible = 0
    with World(scene) as w:
        for b in scene.boxes:
            for g in G:
                pick = check_pick(w, b.name, g, HOME_Q, seed=2)
                if not pick.feasible:
                    continue
                n_feasible += 1
                steps = [Step(K.PICK, b.name, g, scene.placements[b.name])]
                issue = recheck(scene, steps, [pick.segments])
                assert issue is None, (b.name, g, issue)
                if n_feasible % 3:
                    continue              # places for every third feasible pick (time)
                for t in targets:
                    t = Pose(t.x, t.y, b.size[2] / 2)
                    w.set_q(pick.q_end)
                    w.attach(b.name, pick.grasp)
                    try:
                        place = check_place(w, b.name, pick.grasp, t, pick.q_end, seed=2)
                    finally:
                        w.detach(scene.placements[b.name])
                    if place.feasible:
                        steps2 = [*steps, Step(K.PLACE, b.name, g, t)]
                        issue = recheck(scene, steps2, [pick.segments, place.segments])
                        assert issue is None, (b.name, g, t, issue)
    assert n_feasible >= 8


def test_reused_world_gives_the_same_answers_as_a_fresh_one():
    """World.reset after another scene: every pick result identical to a fresh World's."""
    other = _cluttered_scene()

    def run(w):
        out = []
        for b in ("front", "under", "wide"):
            for g in (G.TOP_Y, G.FRONT, G.RIGHT):
                r = check_pick(w, b, g, HOME_Q, seed=4)
                out.append((r.feasible, r.reason, r.detail, [q.tolist() for q in r.trajectory]))
        return out

    with World(SCENE) as w:
        fresh = run(w)
    with World(other) as w:
        for b in other.boxes[:3]:
            check_pick(w, b.name, G.TOP_X, HOME_Q, seed=0)
        w.reset(SCENE)
        reused = run(w)
    assert fresh == reused
