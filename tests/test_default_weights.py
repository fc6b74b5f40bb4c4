"""The packaged AFP-Net weights: they load, they predict sensibly, and the planner uses them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from afp_pddl.tamp_planner import load_problem, solve
from geometry.grasp_types import ActionKind, GraspType
from geometry.scene import Box, Pose, Scene, Surface
from learn import checkpoint
from learn.predictor import AfpPredictor, default_model_path

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"


def test_default_weights_load_with_their_manifest():
    path = default_model_path()
    assert path.stat().st_size < 20 * 1024 * 1024
    model, meta = checkpoint.load(path)
    man = json.loads((path.parent / "manifest.json").read_text())
    assert man["datasets"]["train"]["counts"]["scenes"] >= 3000
    assert man["datasets"]["test"]["counts"]["scenes"] >= 1000
    assert meta["best_epoch"] == man["training"]["best_epoch"]


def test_default_weights_tell_reachable_from_unreachable():
    """A box in front of the robot is likelier pickable from the top than one 0.95 m away."""
    table = Surface("table", (0.0, 0.0, -0.025), (2.0, 2.0, 0.05))
    box = Box("b", (0.05, 0.05, 0.1))
    near, far = Pose(0.45, 0.0, 0.05), Pose(0.0, 0.95, 0.05)
    pred = AfpPredictor()
    p = [pred.predict(Scene(table, boxes=(box,), placements={"b": pose}),
                      [("b", pose, ActionKind.PICK, GraspType.TOP_X)])[0] for pose in (near, far)]
    assert np.all((0 <= np.array(p)) & (np.array(p) <= 1))
    assert p[0] > 0.5 > p[1]


def test_planner_with_afpnet_solves_reorder_2():
    tp = load_problem(DOMAINS / "domain.pddl", DOMAINS / "reorder-2.pddl")
    run = solve(tp, predictor="afpnet", seed=0, time_limit=120)
    assert run.solved
    assert run.result.stats.predictions > 0 and run.result.stats.time_prediction > 0
