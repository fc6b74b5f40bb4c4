"""Plan verification: replay, failing step and reason, continuation, JSON, independent re-check."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from geometry.grasp_types import ActionKind as K
from geometry.grasp_types import GraspType as G
from geometry.motion import MotionSettings
from geometry.scene import Box, Pose, Scene, Surface
from geometry.trajectory import recheck, save_json, segments_from_json, to_json
from geometry.verify import Step, verify
from geometry.world import World

TABLE = Surface("table", (0.5, 0.0, -0.025), (1.6, 1.6, 0.05))
SHELF = Surface("shelf", (0.62, 0.35, 0.19), (0.25, 0.30, 0.02))
BOXES = (Box("a", (0.05, 0.05, 0.08)), Box("b", (0.05, 0.05, 0.08)))
START = {"a": Pose(0.5, 0.0, 0.04), "b": Pose(0.45, -0.25, 0.04)}
SCENE = Scene(TABLE, (SHELF,), BOXES, (), START)
A_TO = Pose(0.35, 0.12, 0.04)
M0 = MotionSettings(seed=0)
UNDER = Pose(0.6, 0.35, 0.04)          # under the shelf: no top grasp there

PLAN = [
    Step(K.PICK, "a", G.TOP_Y, START["a"]),
    Step(K.PLACE, "a", G.TOP_Y, A_TO),
    Step(K.PICK, "b", G.TOP_X, START["b"]),
    Step(K.PLACE, "b", G.TOP_X, START["a"]),   # where "a" was
]


@pytest.fixture(scope="module")
def world():
    with World(SCENE) as w:
        yield w


@pytest.fixture(scope="module")
def verified(world):
    return verify(SCENE, PLAN, motion=M0, world=world)


def test_four_step_plan_verifies(verified):
    r = verified
    assert r.ok, (r.failed_step, r.reason, r.detail)
    assert r.failed_step is None and r.reason is None
    assert len(r.trajectory) == 4 and all(len(t) >= 2 for t in r.trajectory)
    assert r.n_motion_calls == 4 and r.n_infeasible == 0 and r.n_planner_calls >= 4
    # the arm continues where the last step left it
    for k in range(1, 4):
        assert np.array_equal(r.trajectory[k][0], r.trajectory[k - 1][-1])
    # end states: boxes where the plan put them, the hand empty
    last = r.step_results[-1]
    assert last.held is None
    assert last.placements["a"] == A_TO and last.placements["b"] == START["a"]
    assert r.step_results[0].held[0] == "a" and "a" not in r.step_results[0].placements


def test_every_feasible_trajectory_touches_nothing(verified):
    assert recheck(SCENE, PLAN, verified) is None


def test_recheck_catches_a_box_in_the_way(verified):
    # an extra box right where the first pick's transit passes (the pre-grasp of "a")
    blocker = Box("blocker", (0.04, 0.04, 0.04))
    world_pre = verified.step_results[0].result.segments[1].path[0]
    with World(SCENE) as w:
        pos, _ = w.robot.fk(world_pre)
    scene = Scene(TABLE, (SHELF,), (*BOXES, blocker), (),
                  {**START, "blocker": Pose(pos[0], pos[1], pos[2] + 0.06)})
    issue = recheck(scene, PLAN, verified)
    assert issue is not None and issue.kind == "collision" and issue.step == 0
    assert "blocker" in (issue.a, issue.b)


def test_recheck_catches_a_wrong_release_pose(verified):
    moved = [Step(s.kind, s.box, s.grasp, Pose(s.pose.x + 0.05, s.pose.y, s.pose.z))
             if i == 1 else s for i, s in enumerate(PLAN)]
    issue = recheck(SCENE, moved, verified)
    assert issue is not None and issue.kind == "release_mismatch" and issue.step == 1


def test_infeasible_step_reports_index_and_reason(world):
    plan = PLAN[:2] + [Step(K.PICK, "b", G.TOP_Y, START["b"]),
                       Step(K.PLACE, "b", G.TOP_Y, UNDER)]
    r = verify(SCENE, plan, motion=M0, world=world)
    assert not r.ok
    assert r.failed_step == 3 and r.reason == "grasp_collision" and "shelf" in r.detail
    assert r.n_infeasible >= 1 and len(r.trajectory) == 3
    # the regrasp tried other top_y grasps of "b" before giving up
    # 3 feasible steps, the failing place, then twice (another pick, the place again)
    assert r.n_motion_calls == 3 + 1 + 2 * 2 and r.n_infeasible == 3


def test_continue_from_a_verified_prefix(verified, world):
    state = verified.step_results[1].state
    rest = verify(SCENE, PLAN[2:], start=state, motion=M0, world=world, first_index=2)
    assert rest.ok
    assert np.array_equal(rest.trajectory[0][0], verified.step_results[1].q_end)
    # with first_index the continuation draws what the full replay drew: same trajectory
    for t1, t2 in zip(rest.trajectory, verified.trajectory[2:], strict=False):
        assert len(t1) == len(t2) and all(np.array_equal(a, b) for a, b in zip(t1, t2, strict=True))


def test_start_with_a_full_hand(verified, world):
    state = verified.step_results[0].state          # holding "a"
    r = verify(SCENE.with_placements(state.placements), PLAN[1:2], q_start=state.q,
               held=state.held, world=world)
    assert r.ok


def test_json_export_round_trip_and_recheck(verified, tmp_path):
    save_json(tmp_path / "traj.json", verified)
    data = json.loads((tmp_path / "traj.json").read_text(encoding="utf-8"))
    assert data == json.loads(json.dumps(to_json(verified)))
    assert data["ok"] and data["joint_names"][0] == "panda_joint1"
    assert [s["kind"] for s in data["steps"]] == ["pick", "place", "pick", "place"]
    holding = [seg["holding"] for seg in data["steps"][0]["segments"]]
    assert holding == [None, None, "a"]
    assert recheck(SCENE, PLAN, data) is None
    assert len(segments_from_json(data)) == 4


_CHILD = """
import json
import tests.test_verify as t
from geometry.verify import verify
r = verify(t.SCENE, t.PLAN, motion=t.M0)
print(json.dumps([[q.tolist() for q in traj] for traj in r.trajectory]))
"""


def test_same_seed_same_trajectory_in_process_and_subprocess(verified, world):
    again = verify(SCENE, PLAN, motion=M0, world=world)
    fresh = verify(SCENE, PLAN, motion=M0)                # a new World
    for other in (again, fresh):
        assert [len(t) for t in other.trajectory] == [len(t) for t in verified.trajectory]
        for t1, t2 in zip(other.trajectory, verified.trajectory, strict=True):
            assert all(np.array_equal(a, b) for a, b in zip(t1, t2, strict=True))
    out = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[1])
    there = json.loads(out.stdout)
    for t1, t2 in zip(there, verified.trajectory, strict=False):
        assert np.array_equal(np.array(t1), np.array(t2))


def test_bad_steps_are_rejected(world):
    with pytest.raises(ValueError, match="holding nothing"):
        verify(SCENE, [Step(K.PLACE, "a", G.TOP_Y, A_TO)], world=world)
    with pytest.raises(ValueError, match="stands at"):
        verify(SCENE, [Step(K.PICK, "a", G.TOP_Y, A_TO)], world=world)
