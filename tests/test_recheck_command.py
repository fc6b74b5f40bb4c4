"""`afp-pddl recheck`: a trajectory written by `plan --trajectory` re-checks clean; a tampered
copy gives exit 1 with its first defect; a file that is no trajectory gives exit 2 naming the
place and what was expected."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from afp_pddl.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
D = ROOT / "domains" / "pick-place"
ARGS = [str(D / "domain.pddl"), str(D / "reorder-2.pddl")]
INTO_THE_TABLE = [0.0, 1.75, 0.0, -0.3, 0.0, 2.2, 0.785]
"""A Panda configuration with the hand far below the table top."""


def _handmade() -> dict:
    """A one-step trajectory written by hand: a transit that starts inside the table, then a
    lift holding red (never reached: the transit collides first)."""
    from geometry.robot import HOME_Q

    home = [float(x) for x in HOME_Q]
    eye = [[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]]
    return {"format": "afp-pddl-trajectory/1", "ok": True, "steps": [{
        "index": 0, "kind": "pick", "box": "red", "grasp": "front",
        "pose": {"x": 0.5, "y": 0.0, "z": 0.05, "yaw": 0.0},
        "segments": [
            {"name": "transit", "holding": None, "q": [INTO_THE_TABLE, home]},
            {"name": "lift", "holding": "red", "grasp_type": "front", "box_T_hand": eye,
             "q": [home, home]}]}]}


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory) -> dict:
    path = tmp_path_factory.mktemp("traj") / "reorder-2.json"
    assert main(["plan", *ARGS, "--trajectory", str(path)]) == 0
    return json.loads(path.read_text())


def _recheck(capsys, tmp_path, data) -> tuple[int, str, str]:
    path = tmp_path / "t.json"
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    capsys.readouterr()
    code = main(["recheck", *ARGS, str(path)])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_a_planned_trajectory_is_clean(trajectory, capsys, tmp_path):
    code, out, _ = _recheck(capsys, tmp_path, trajectory)
    assert code == 0 and "clean: 4 steps" in out


def test_a_collision_is_reported_with_its_step_and_bodies(capsys, tmp_path):
    code, out, _ = _recheck(capsys, tmp_path, _handmade())
    assert code == 1
    assert "step 1 (pick red), segment transit, state 0: collision: panda_" in out
    assert "with table" in out


@pytest.mark.slow
def test_an_inserted_waypoint_is_the_first_defect(trajectory, capsys, tmp_path):
    bad = copy.deepcopy(trajectory)
    transit = bad["steps"][0]["segments"][0]
    transit["q"].insert(1, INTO_THE_TABLE)
    code, out, _ = _recheck(capsys, tmp_path, bad)
    assert code == 1
    assert "step 1 (pick red), segment transit, state " in out and "collision: panda_" in out


@pytest.mark.slow
def test_a_moved_target_pose_is_a_defect(trajectory, capsys, tmp_path):
    bad = copy.deepcopy(trajectory)
    bad["steps"][1]["pose"]["x"] += 0.05
    code, out, _ = _recheck(capsys, tmp_path, bad)
    assert code == 1 and "step 2 (place red)" in out and "none of the scene's poses" in out


@pytest.mark.parametrize("edit, where, expected", [
    (lambda d: d.update(format="other/1"), "format", "expected 'afp-pddl-trajectory/1'"),
    (lambda d: d["steps"][0].update(box="blue"), "steps[0].box", "expected a box of the scene"),
    (lambda d: d["steps"][0]["segments"][0]["q"][1].pop(), "steps[0].segments[0].q[1]",
     "expected 7 joint values"),
    (lambda d: d["steps"][0]["segments"][1].update(box_T_hand=[[1e400] * 4] * 4),
     "steps[0].segments[1].box_T_hand", "expected a 4x4 matrix of finite numbers"),
    (lambda d: d["steps"][0]["segments"][1]["box_T_hand"][0].__setitem__(0, 2.0),
     "steps[0].segments[1].box_T_hand", "expected a rigid transform"),
    (lambda d: d["steps"][0].update(grasp="sideways"), "steps[0].grasp", "expected one of"),
    (lambda d: d["steps"][0]["pose"].update(yaw=None), "steps[0].pose", "expected {x, y, z"),
    (lambda d: d.update(steps={}), "steps", "expected a list of steps"),
])
def test_a_malformed_trajectory_is_bad_input(capsys, tmp_path, edit, where, expected):
    bad = _handmade()
    edit(bad)
    code, _, err = _recheck(capsys, tmp_path, bad)
    assert code == 2
    assert f"t.json: {where}: {expected}" in err


def test_a_json_syntax_error_names_line_and_column(capsys, tmp_path):
    code, _, err = _recheck(capsys, tmp_path, '{"format": "afp-pddl-trajectory/1",\n  "ok": tru}')
    assert code == 2 and "t.json:2:9: not JSON" in err
