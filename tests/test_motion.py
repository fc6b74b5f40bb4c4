"""Motion: dense checks, straight lines first, OMPL planners, determinism, Cartesian segments."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from geometry.motion import (
    MAX_STEP,
    PLANNERS,
    _solve_ompl,
    cartesian_path,
    free_path_collision,
    free_segment_collision,
    interpolate,
    path_collision,
    plan_motion,
)
from geometry.robot import HOME_Q
from geometry.scene import Scene, Surface
from geometry.world import World

TABLE = Surface("table", (0.4, 0.0, -0.025), (1.6, 1.6, 0.05))
# a wall in front of the robot between two configurations on either side of it
WALL = Surface("wall", (0.45, 0.0, 0.30), (0.30, 0.02, 0.60))
SCENE = Scene(TABLE, (WALL,))
Q_LEFT = np.array([0.5, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785])
Q_RIGHT = np.array([-0.5, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785])


@pytest.fixture(scope="module")
def world():
    with World(SCENE) as w:
        yield w


def test_interpolate_respects_the_step():
    qs = interpolate(np.zeros(7), np.full(7, 0.5), 0.01)
    assert np.allclose(qs[0], 0) and np.allclose(qs[-1], 0.5)
    assert np.max(np.abs(np.diff(qs, axis=0))) <= 0.01 + 1e-12


def test_scene_blocks_the_straight_line(world):
    assert world.collision(Q_LEFT) is None and world.collision(Q_RIGHT) is None
    assert path_collision(world, [Q_LEFT, Q_RIGHT]) is not None


def test_direct_path_when_free(world):
    q2 = Q_LEFT + np.array([0.3, -0.1, 0.0, 0.2, 0.0, -0.1, 0.0])
    m = plan_motion(world, Q_LEFT, q2, seed=0)
    assert m.ok and m.status == "direct" and len(m.path) == 2


@pytest.mark.parametrize("planner", ["rrtconnect", "kpiece", "bkpiece"])
def test_planners_find_a_path_around_the_wall(world, planner):
    m = plan_motion(world, Q_LEFT, Q_RIGHT, seed=1, budget=2.0, planner=planner)
    assert m.ok and m.status == "planned", m.status
    assert np.array_equal(m.path[0], Q_LEFT) and np.array_equal(m.path[-1], Q_RIGHT)
    assert path_collision(world, m.path, MAX_STEP / 2) is None


def test_planned_path_keeps_the_clearance_everywhere(world):
    """The re-check after the shortcut skips the segments the shortcut checked: every one of
    those does pass the exact check, and the whole result passes it unskipped."""
    path, checked = _solve_ompl(world, Q_LEFT, Q_RIGHT, 3, 80_000, "rrtconnect", True, 0.02,
                                float("inf"))
    assert len(checked) == len(path) - 1 and any(checked)
    last = len(path) - 2
    for i, done in enumerate(checked):
        if done:
            assert free_segment_collision(world, path[i], path[i + 1], a_end=(i == 0),
                                          b_end=(i == last), check_a=(i == 0)) is None
    m = plan_motion(world, Q_LEFT, Q_RIGHT, seed=3, budget=2.0)
    assert m.ok and m.status == "planned"
    assert free_path_collision(world, m.path) is None


def test_invalid_goal_and_unknown_planner(world):
    bad = Q_LEFT.copy()
    bad[1] = 1.6
    m = plan_motion(world, Q_LEFT, bad)
    assert not m.ok and m.status == "invalid_goal" and "table" in m.collision.names
    with pytest.raises(ValueError, match="unknown planner"):
        plan_motion(world, Q_LEFT, Q_RIGHT, planner="nope")
    assert set(PLANNERS) >= {"rrtconnect", "kpiece"} and "prm" not in PLANNERS


def test_same_seed_same_path_in_process(world):
    a = plan_motion(world, Q_LEFT, Q_RIGHT, seed=5, budget=2.0)
    b = plan_motion(world, Q_LEFT, Q_RIGHT, seed=5, budget=2.0)
    assert a.ok and b.ok
    assert len(a.path) == len(b.path)
    assert all(np.array_equal(x, y) for x, y in zip(a.path, b.path, strict=True))


_CHILD = """
import json, numpy as np
from geometry.motion import plan_motion
from geometry.world import World
import tests.test_motion as t
with World(t.SCENE) as w:
    m = plan_motion(w, t.Q_LEFT, t.Q_RIGHT, seed=5, budget=2.0)
print(json.dumps([q.tolist() for q in m.path]))
"""


def test_same_seed_same_path_across_processes(world):
    here = plan_motion(world, Q_LEFT, Q_RIGHT, seed=5, budget=2.0)
    out = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[1])
    there = json.loads(out.stdout)
    assert len(there) == len(here.path)
    assert np.allclose(there, np.array(here.path), atol=0, rtol=0)
    assert "nanobind" not in out.stderr        # no OMPL objects leaked at exit


def test_cartesian_segment_is_straight_and_continuous(world):
    q0 = HOME_Q + np.array([-0.8, 0, 0, 0, 0, 0, 0])      # away from the wall
    pos, quat = world.robot.fk(q0)
    to = pos + np.array([0.0, 0.0, -0.09])
    res = cartesian_path(world, q0, pos, to, quat)
    assert res.path is not None
    for q in res.path:
        fp, _ = world.robot.fk(q)
        d = fp - pos
        off_line = np.linalg.norm(d - (d @ np.array([0, 0, -1.0])) * np.array([0, 0, -1.0]))
        assert off_line < 1e-3
    assert np.max(np.abs(np.diff(np.array(res.path), axis=0))) < 0.25
    # into the table: a collision, named
    low = cartesian_path(world, q0, pos, pos + np.array([0, 0, -pos[2] - 0.02]), quat)
    assert low.path is None and low.reason == "collision" and "table" in low.collision.names
