"""Free-space motions keep a clearance: margin queries, the displacement bound, and no graze
between checked states (the independent re-check of `geometry.trajectory` agrees)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from geometry.grasp_types import GraspType as G
from geometry.grasps import nominal_grasp
from geometry.motion import (
    displacement_bound,
    free_path_collision,
    interpolate,
    plan_motion,
)
from geometry.robot import LOWER, UPPER
from geometry.scene import Box, Pose, Scene, Surface
from geometry.trajectory import _points
from geometry.world import CLEARANCE, World

TABLE = Surface("table", (0.4, 0.0, -0.025), (1.6, 1.6, 0.05))
SHELF = Surface("shelf", (0.55, -0.3, 0.30), (0.26, 0.26, 0.02))
POLE = Surface("pole", (0.40, 0.25, 0.30), (0.02, 0.02, 0.60))
BOXES = (Box("a", (0.05, 0.05, 0.08)), Box("b", (0.045, 0.06, 0.10)),
         Box("c", (0.05, 0.04, 0.07)))
SCENE = Scene(TABLE, (SHELF, POLE), BOXES, (),
              {"a": Pose(0.5, 0.0, 0.04), "b": Pose(0.5, 0.12, 0.05, 0.3),
               "c": Pose(0.55, -0.3, 0.31 + 0.035, -0.2)})


@pytest.fixture(scope="module")
def world():
    with World(SCENE) as w:
        yield w


def _grasp_q(world, name, gt, rng):
    pose = world.box_pose(name)
    return world.robot.ik(*nominal_grasp(SCENE.box(name), pose, gt).hand_pose(pose), rng)


def _near_states(world, rng, n):
    """Configurations around the grasps of the boxes: many of them within mm of something."""
    centres = [q for q in (_grasp_q(world, b, gt, rng) for b in "abc"
                           for gt in (G.TOP_X, G.FRONT)) if q is not None]
    return [np.clip(centres[i % len(centres)] + rng.normal(0, 0.05, 7), LOWER, UPPER)
            for i in range(n)]


def test_margin_query_is_a_clearance_test(world):
    rng = np.random.default_rng(1)
    seen_near = 0
    for q in _near_states(world, rng, 800):
        d = world.clearance(q, CLEARANCE)
        free_m = world.collision(q, margin=CLEARANCE) is None
        assert free_m == (d >= CLEARANCE)
        if free_m:
            assert world.collision(q) is None
        if world.collision(q) is None and not free_m:
            seen_near += 1
            assert 0.0 - world.tolerance <= d < CLEARANCE
    assert seen_near > 10        # the sample does contain states nearer than the margin


def test_margin_answers_do_not_depend_on_the_query_history(world):
    """Bullet keeps contact points while bodies stay within the (now 6 mm) breaking
    threshold; the candidates are re-measured afresh, so the order of queries is irrelevant."""
    rng = np.random.default_rng(2)
    qs = _near_states(world, rng, 120)
    first = [world.nearest(q, CLEARANCE) for q in qs]
    with World(SCENE) as other:
        for q, want in zip(reversed(qs), reversed(first), strict=True):
            other.collision(q + rng.normal(0, 0.01, 7), margin=CLEARANCE)   # something else
            assert other.nearest(q, CLEARANCE) == want


@pytest.mark.parametrize("holding", [False, True])
def test_displacement_bound_bounds_every_tracked_point(holding):
    rng = np.random.default_rng(3)
    with World(SCENE) as w:
        if holding:
            q = _grasp_q(w, "a", G.TOP_X, rng)
            w.set_q(q)
            w.attach("a", nominal_grasp(SCENE.box("a"), w.box_pose("a"), G.TOP_X))
        worst = 0.0
        for _ in range(200):
            qa = rng.uniform(LOWER, UPPER)
            qb = np.clip(qa + rng.normal(0, 0.3, 7), LOWER, UPPER)
            states = interpolate(qa, qb, 0.01)
            pts = [_points(w, s) for s in states]
            for k in range(len(states) - 1):
                moved = float(np.max(np.linalg.norm(pts[k + 1] - pts[k], axis=1)))
                bound = displacement_bound(w, states[k], states[k + 1])
                assert moved <= bound + 1e-9
                worst = max(worst, moved / bound)
        assert worst > 0.3        # a bound, but not a vacuous one


def _dense_free(world, path, res=1e-3):
    """No state of the piecewise-linear path, sampled so that no point moves more than `res`,
    penetrates anything deeper than the tolerance."""
    for qa, qb in itertools.pairwise(path):
        n = max(1, int(np.ceil(displacement_bound(world, qa, qb) / res)))
        for t in np.linspace(0.0, 1.0, n + 1):
            c = world.collision(qa + t * (np.asarray(qb) - qa))
            if c is not None:
                return c
    return None


def test_accepted_lines_never_graze_between_checked_states(world):
    """Lines from states within millimetres of a box (the ends of Cartesian segments) and
    between random states: whatever free_path_collision accepts is free when sampled every
    millimetre of point displacement (the Lipschitz argument in geometry.motion)."""
    rng = np.random.default_rng(4)
    pool = [q for q in _near_states(world, rng, 2000) if world.collision(q) is None]
    near = [q for q in pool if world.clearance(q) < CLEARANCE]
    lines = [(qa, np.clip(qa + rng.normal(0, s, 7), LOWER, UPPER)) for qa in near
             for s in (0.1, 0.25)]
    lines += [(pool[i], pool[i + 6]) for i in range(0, 120, 2)]
    accepted = near_ends = 0
    for qa, qb in lines:
        if world.collision(qb) is not None:
            continue
        if free_path_collision(world, [qa, qb]) is None:
            accepted += 1
            near_ends += world.clearance(qa) < CLEARANCE
            assert _dense_free(world, [qa, qb]) is None
    assert accepted >= 15 and near_ends >= 5, (accepted, near_ends)


def test_planned_paths_keep_clear_of_a_thin_pole(world):
    """Motions swinging the arm past the pole: the planner's result is free when sampled
    every millimetre, and its interior waypoints keep the clearance."""
    for shoulder in (0.3, 0.5):       # a via path, then an OMPL path
        q_a = np.array([1.2, shoulder, 0.0, -1.6, 0.0, 2.1, 0.785])
        q_b = q_a.copy()
        q_b[0] = 0.0
        m = plan_motion(world, q_a, q_b, seed=0, budget=2.0)
        assert m.ok and m.status in ("via", "planned"), m.status
        assert _dense_free(world, m.path) is None
        assert all(world.clearance(q) >= CLEARANCE for q in m.path[1:-1])


@pytest.mark.slow
def test_reorder5_plan_passes_the_independent_recheck():
    """The Reorder-5 plan of the TAMP planner, replayed by the independent re-check (a fresh
    World, pairwise closest points, its own sampling): no collision anywhere. Before the
    fixes the re-check found the hand 1.6 mm inside a box placed earlier in the plan."""
    from afp_pddl.tamp.solve import load_problem, solve
    from afp_pddl.tamp.verifier import GeometricVerifier
    from geometry.motion import MotionSettings
    from geometry.trajectory import recheck

    tp = load_problem("domains/pick-place/domain.pddl", "domains/pick-place/reorder-5.pddl")
    run = solve(tp, predictor="none", seed=0, time_limit=120)
    scene0 = tp.bridge.scene_for(tp.task.init)
    with GeometricVerifier(tp.bridge, MotionSettings(seed=0), cache=False) as v:
        verdict = v.verify(run.result.plan)
        assert verdict.ok
        segs = [sr.result.segments for sr in verdict.result.step_results]
        assert recheck(scene0, verdict.result.steps, segs) is None
