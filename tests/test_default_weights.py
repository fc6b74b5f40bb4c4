"""The packaged AFP-Net weights: they load, they predict sensibly, and the planner uses them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from afp_pddl.tamp.solve import load_problem, solve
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
    # the epoch whose weights these are, as the manifest records it
    assert meta.get("epoch", meta.get("best_epoch")) == \
        man["training"].get("epoch", man["training"].get("best_epoch"))


def test_default_weights_agree_with_the_motion_checks_where_they_were_trained():
    """A box on the open table 0.5 m ahead: the top and front picks are feasible, and predicted
    so; the same box under a plate: the top picks become infeasible (a pick "under a surface
    from the top"), the front pick stays feasible, and the predictions follow: every top pick
    there below 0.01, the front pick ranked far above them. (Its own p is near the middle, 0.53
    from the network and 0.39 after the weights' calibration: a box under a plate is where the
    network is least sure.) The real checks run here too, so the expectations are the
    geometry's, not ours.

    Only poses inside the training scenes' range are asked: boxes on the table 0.3-0.8 m from
    the base (`learn.scene_sampler`). Beyond it the network extrapolates (a top pick 0.95 m
    away gets p = 0.98 from the default weights H, 0.97 from F, though it is out of reach):
    see issue 5's note.
    """
    from geometry.actions import check_pick
    from geometry.robot import HOME_Q
    from geometry.world import World

    table = Surface("table", (0.0, 0.0, -0.025), (2.0, 2.0, 0.05))
    plate = Surface("plate", (0.5, 0.0, 0.22), (0.3, 0.4, 0.02))
    box = Box("b", (0.05, 0.05, 0.1))
    pose = Pose(0.5, 0.0, 0.05)
    grasps = (GraspType.TOP_X, GraspType.TOP_Y, GraspType.FRONT)
    pred = AfpPredictor()
    for surfaces, want in (((), (True, True, True)), ((plate,), (False, False, True))):
        scene = Scene(table, surfaces=surfaces, boxes=(box,), placements={"b": pose})
        world = World(scene)
        try:
            real = tuple(bool(check_pick(world, "b", g, HOME_Q, seed=0).feasible)
                         for g in grasps)
        finally:
            world.close()
        assert real == want
        p = pred.predict(scene, [("b", pose, ActionKind.PICK, g) for g in grasps])
        assert np.all((p >= 0) & (p <= 1))
        if not surfaces:
            assert tuple(bool(x > 0.5) for x in p) == want, p
        else:
            assert p[0] < 0.01 and p[1] < 0.01 and p[2] > 100 * max(p[0], p[1]), p


def test_planner_with_afpnet_solves_reorder_2():
    tp = load_problem(DOMAINS / "domain.pddl", DOMAINS / "reorder-2.pddl")
    run = solve(tp, predictor="afpnet", seed=0, time_limit=120)
    assert run.solved
    assert run.result.stats.predictions > 0 and run.result.stats.time_prediction > 0


def test_packaged_small_weights_by_name(tmp_path, monkeypatch):
    """`--model small` (and `default`) name the packaged weights; a file of that name in the
    working directory wins; anything else is a path, with the usual clear error."""
    import pytest

    from afp_pddl.cli.main import main
    from geometry.errors import InputError
    from learn.predictor import PACKAGED, resolve_model

    monkeypatch.chdir(tmp_path)
    assert resolve_model(None) == resolve_model("default") == default_model_path()
    small = resolve_model("small")
    assert small == PACKAGED["small"] and small.is_file() and small != default_model_path()
    assert small.stat().st_size < 20 * 1024 * 1024
    net, meta = checkpoint.load(small)
    big, _ = checkpoint.load(default_model_path())
    assert sum(p.numel() for p in net.parameters()) < sum(p.numel() for p in big.parameters())
    man = json.loads((small.parent / "manifest-small.json").read_text())
    assert man["file"] == small.name and meta["best_epoch"] == man["training"]["best_epoch"]
    (tmp_path / "small").write_bytes(b"not a checkpoint")
    assert resolve_model("small").resolve() == tmp_path / "small"
    with pytest.raises(InputError):
        AfpPredictor("small")
    rc = main(["plan", str(DOMAINS / "domain.pddl"), str(DOMAINS / "swap-2.pddl"),
               "--predictor", "afpnet", "--model", "nope"])
    assert rc == 2
