"""learn.predictor on real scenes encoded by geometry.encoding: cached and uncached predictions
are identical and equal the network applied to the stored-data quantisation; the LRU cache is
bounded and keyed by the geometry; the grasp order is taken from the checkpoint."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from geometry.encoding import encode
from geometry.errors import InputError
from geometry.grasp_types import ACTION_ORDER, GRASP_ORDER, ActionKind, GraspType
from geometry.scene import Box, Pose, Scene, Surface
from learn import checkpoint, predictor
from learn.labels import to_uint8
from learn.mirror import mirror_scene
from learn.model import AFPNet, AFPNetConfig
from learn.predictor import AfpPredictor, configuration_key, default_model_path

CFG = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=24,
                   action_dim=8, hidden_dims=(16,))
ALL = [(k, g) for k in ACTION_ORDER for g in GRASP_ORDER]


def make_scene() -> Scene:
    table = Surface("table", (0.0, 0.0, -0.02), (2.0, 2.0, 0.04))
    shelf = Surface("shelf", (0.55, 0.3, 0.3), (0.3, 0.4, 0.02), yaw=0.2)
    tray = Surface("tray", (0.4, -0.4, 0.05), (0.3, 0.3, 0.02))
    a = Box("a", (0.05, 0.06, 0.12))
    b = Box("b", (0.04, 0.04, 0.08), color=(0.1, 0.8, 0.1, 1.0))
    return Scene(table=table, surfaces=(shelf, tray), boxes=(a, b),
                 placements={"a": Pose(0.5, 0.0, 0.06, 0.3), "b": Pose(0.55, 0.3, 0.35, 0.0)})


@pytest.fixture
def model():
    torch.manual_seed(0)
    m = AFPNet(CFG)
    m.train()
    with torch.no_grad():  # non-trivial BN statistics
        m.encode(torch.rand(16, 10, 32, 32))
    return m.eval()


def queries(scene: Scene):
    place_scene = dataclasses.replace(scene, placements={"b": scene.placements["b"]})
    picks = [("a", scene.placements["a"], k, g) for k, g in ALL[:6]]
    places = [("a", Pose(0.4, -0.4, 0.12, 1.0), ActionKind.PLACE, g) for g in GRASP_ORDER]
    return scene, picks, place_scene, places


def reference(model, scene, q):
    """The network on the stored-data quantisation of `geometry.encoding.encode`, one by one."""
    out = []
    for box, pose, kind, grasp in q:
        x = to_uint8(encode(scene, box, pose, 32)).astype(np.float32) / 255
        a = ACTION_ORDER.index(kind) * 6 + GRASP_ORDER.index(grasp)
        with torch.no_grad():
            out.append(float(torch.sigmoid(model(torch.from_numpy(x)[None], torch.tensor([a])))))
    return np.array(out)


def test_cached_and_uncached_identical_and_equal_reference(model):
    scene, picks, place_scene, places = queries(make_scene())
    cached = AfpPredictor(model, cache_size=64)
    uncached = AfpPredictor(model, cache_size=0)
    first = cached.predict(scene, picks)
    again = cached.predict(scene, picks)
    plain = uncached.predict(scene, picks)
    assert first.shape == (6,) and first.dtype == np.float64
    assert np.array_equal(first, again) and np.array_equal(first, plain)
    np.testing.assert_allclose(first, reference(model, scene, picks), rtol=1e-5, atol=1e-6)
    p1 = cached.predict(place_scene, places)
    assert np.array_equal(p1, uncached.predict(place_scene, places))
    np.testing.assert_allclose(p1, reference(model, place_scene, places), rtol=1e-5, atol=1e-6)
    assert not np.allclose(first, p1)  # pick and place of the same box differ
    info = cached.cache_info()
    assert (info.misses, info.hits, info.size) == (2, 16, 2)
    assert uncached.cache_info().size == 0


def test_predict_all_matches_predict(model):
    scene = make_scene()
    pred = AfpPredictor(model)
    pose = scene.placements["a"]
    table = pred.predict_all(scene, "a", pose)
    assert table.shape == (2, 6)
    flat = pred.predict(scene, [("a", pose, k, g) for k, g in ALL])
    np.testing.assert_allclose(table.ravel(), flat, rtol=1e-6, atol=1e-7)
    assert pred.cache_info().misses == 1


def test_cache_is_bounded_lru(model):
    scene = make_scene()
    pred = AfpPredictor(model, cache_size=2)
    poses = [Pose(0.5 + 0.05 * i, 0.0, 0.06) for i in range(3)]
    sc = [scene.with_placements({**scene.placements, "a": p}) for p in poses]
    for s, p in zip(sc, poses, strict=False):
        pred.predict(s, [("a", p, ActionKind.PICK, GraspType.TOP_X)])
    assert pred.cache_info().size == 2 and pred.cache_info().misses == 3
    pred.predict(sc[2], [("a", poses[2], ActionKind.PICK, GraspType.LEFT)])  # newest: hit
    assert pred.cache_info().misses == 3
    pred.predict(sc[0], [("a", poses[0], ActionKind.PICK, GraspType.LEFT)])  # evicted: miss
    assert pred.cache_info().misses == 4
    pred.clear_cache()
    assert pred.cache_info() == predictor.CacheInfo(0, 0, 0, 2)


def test_key_follows_geometry_not_order_or_noise(model):
    scene = make_scene()
    shuffled = dataclasses.replace(scene, surfaces=scene.surfaces[::-1])
    assert configuration_key(scene) == configuration_key(shuffled)
    pose = scene.placements["a"]
    nudged = Pose(pose.x + 1e-9, pose.y, pose.z, pose.yaw)
    pred = AfpPredictor(model)
    assert pred.key(scene, "a", pose) == pred.key(shuffled, "a", nudged)
    moved = scene.with_placements({**scene.placements, "b": Pose(0.4, -0.4, 0.1)})
    assert configuration_key(moved) != configuration_key(scene)
    bigger = dataclasses.replace(scene, boxes=(scene.boxes[0], Box("b", (0.05, 0.04, 0.08))))
    assert configuration_key(bigger) != configuration_key(scene)
    q = [("a", pose, ActionKind.PICK, GraspType.FRONT)]
    pred.predict(scene, q)
    pred.predict(shuffled, q)
    pred.predict(moved, q)
    assert (pred.cache_info().misses, pred.cache_info().hits) == (2, 1)


def test_grasp_order_comes_from_the_checkpoint(model, tmp_path):
    """A model trained with another one-hot order is queried by name, not by position."""
    rev = dataclasses.replace(CFG, grasp_order=tuple(reversed(CFG.grasp_order)))
    other = AFPNet(rev)
    other.load_state_dict(model.state_dict())
    other.eval()
    path = checkpoint.save(other, tmp_path / "rev.pt")
    scene = make_scene()
    pose = scene.placements["a"]
    pred = AfpPredictor(path)
    got = pred.predict(scene, [("a", pose, ActionKind.PICK, GraspType.TOP_X)])[0]
    x = torch.from_numpy(pred.images(scene, "a", pose))[None]
    with torch.no_grad():
        want = torch.sigmoid(other(x, torch.tensor([5]))).item()  # top_x is last in `rev`
    assert got == pytest.approx(want, rel=1e-6)


def test_errors_and_default_path(model, tmp_path, monkeypatch):
    scene = make_scene()
    pred = AfpPredictor(model)
    with pytest.raises(InputError, match="no box named 'zz'"):
        pred.predict(scene, [("zz", Pose(0, 0, 0), ActionKind.PICK, GraspType.TOP_X)])
    assert len(pred.predict(scene, [])) == 0
    with pytest.raises(InputError, match="not found"):
        AfpPredictor(tmp_path / "missing.pt")
    monkeypatch.setattr(predictor, "DEFAULT_WEIGHTS", tmp_path / "weights" / "afpnet-default.pt")
    with pytest.raises(InputError, match="default AFP-Net weights are not installed"):
        default_model_path()
    with pytest.raises(InputError, match="not installed"):
        AfpPredictor()
    checkpoint.save(model, tmp_path / "weights" / "afpnet-default.pt")
    assert default_model_path() == tmp_path / "weights" / "afpnet-default.pt"
    p = AfpPredictor(None, threads=1)
    before = torch.get_num_threads()
    q = [("a", scene.placements["a"], ActionKind.PICK, GraspType.TOP_Y)]
    # the file runs in numpy, the model object in torch: equal to float32 rounding
    np.testing.assert_allclose(p.predict(scene, q), pred.predict(scene, q), atol=1e-6)
    assert torch.get_num_threads() == before


def test_pose_model_predictions_cached_uncached_and_reference():
    """A model that also takes the box pose: the predictor passes the query pose (as float32,
    like the datasets) and caching changes nothing."""
    torch.manual_seed(1)
    m = AFPNet(dataclasses.replace(CFG, pose_dim=6)).eval()
    _, _, place_scene, places = queries(make_scene())
    cached, uncached = AfpPredictor(m, cache_size=64), AfpPredictor(m, cache_size=0)
    got = cached.predict(place_scene, places)
    assert np.array_equal(got, cached.predict(place_scene, places))
    assert np.array_equal(got, uncached.predict(place_scene, places))
    want = []
    for box, pose, kind, grasp in places:
        x = to_uint8(encode(place_scene, box, pose, 32)).astype(np.float32) / 255
        p = torch.tensor([[pose.x, pose.y, pose.z, pose.yaw]], dtype=torch.float32)
        a = ACTION_ORDER.index(kind) * 6 + GRASP_ORDER.index(grasp)
        with torch.no_grad():
            want.append(float(torch.sigmoid(m(torch.from_numpy(x)[None], torch.tensor([a]), p))))
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)
    other = [(b, Pose(0.2, 0.5, 0.12, 1.0), k, g) for b, _, k, g in places]
    assert not np.allclose(got, cached.predict(place_scene, other))


def _logit(p: np.ndarray) -> np.ndarray:
    return np.log(p) - np.log1p(-p)


SWAP = {GraspType.LEFT: GraspType.RIGHT, GraspType.RIGHT: GraspType.LEFT}


def test_mirror_average_is_the_mean_logit_of_the_scene_and_its_mirror_image():
    """With `mirror`, a prediction is the mean of the network's logits for the scene and for
    the geometrically mirrored scene (built from the geometry, not from the images), with the
    left and right grasps swapped; caching changes nothing; the query order does not matter."""
    torch.manual_seed(2)
    m = AFPNet(dataclasses.replace(CFG, pose_dim=6)).eval()
    scene, picks, place_scene, places = queries(make_scene())
    cached, uncached = AfpPredictor(m, mirror=True), AfpPredictor(m, mirror=True, cache_size=0)
    plain = AfpPredictor(m)
    assert cached.mirror and not plain.mirror  # a bare model: no training options, no mirror
    for sc, q in ((scene, picks), (place_scene, places)):
        got = cached.predict(sc, q)
        assert np.array_equal(got, cached.predict(sc, q))
        assert np.array_equal(got, uncached.predict(sc, q))
        ms = mirror_scene(sc)
        mq = [(b, Pose(p.x, -p.y, p.z, -p.yaw), k, SWAP.get(g, g)) for b, p, k, g in q]
        mean_logit = 0.5 * (_logit(plain.predict(sc, q)) + _logit(plain.predict(ms, mq)))
        want = 1 / (1 + np.exp(-mean_logit))
        np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-5)
        assert not np.allclose(got, plain.predict(sc, q), rtol=1e-4, atol=1e-5)
        # the mirror image of the query gets the same averaged answer
        np.testing.assert_allclose(cached.predict(ms, mq), got, rtol=1e-4, atol=1e-5)
    pose = scene.placements["a"]
    np.testing.assert_allclose(cached.predict_all(scene, "a", pose).ravel(),
                               cached.predict(scene, [("a", pose, k, g) for k, g in ALL]),
                               rtol=1e-6, atol=1e-7)


def test_mirror_average_follows_the_checkpoints_training_options(tmp_path):
    torch.manual_seed(3)
    m = AFPNet(CFG).eval()
    for augment in (True, False):
        path = tmp_path / f"m{augment}.pt"
        checkpoint.save(m, path, extra={"options": {"augment_mirror": augment}})
        assert AfpPredictor(path).mirror is augment
        assert AfpPredictor(path, mirror=not augment).mirror is (not augment)


def test_clearance_model_predictions_cached_uncached_and_reference():
    """A model that also takes the hand clearances: the predictor computes them from the scene
    (`geometry.clearance`) for the query's box and pose; caching changes nothing; mirror
    averaging mirrors them with the scene."""
    from geometry.clearance import hand_clearance
    from learn.mirror import mirror_clearance, mirror_images, mirror_poses

    torch.manual_seed(3)
    m = AFPNet(dataclasses.replace(CFG, pose_dim=6, clearance_dim=8)).eval()
    scene, picks, _, _ = queries(make_scene())
    for mirror in (False, True):
        cached = AfpPredictor(m, cache_size=64, mirror=mirror)
        got = cached.predict(scene, picks)
        assert np.array_equal(got, cached.predict(scene, picks))
        assert np.array_equal(got, AfpPredictor(m, cache_size=0, mirror=mirror)
                              .predict(scene, picks))
        box, pose = picks[0][0], picks[0][1]
        x = to_uint8(encode(scene, box, pose, 32)).astype(np.float32)[None] / 255
        p = np.array([[pose.x, pose.y, pose.z, pose.yaw]], np.float32)
        c = hand_clearance(scene, box, pose)[None]
        with torch.no_grad():
            z = m.decode_all(m.encode(torch.from_numpy(x), torch.from_numpy(p),
                                      torch.from_numpy(c)))[0]
            if mirror:
                zm = m.decode_all(m.encode(torch.from_numpy(mirror_images(x)),
                                           torch.from_numpy(mirror_poses(p)),
                                           torch.from_numpy(mirror_clearance(c))))[0]
                z = 0.5 * (z + zm[[0, 1, 2, 3, 5, 4, 6, 7, 8, 9, 11, 10]])
        want = torch.sigmoid(z[:6].double()).numpy()
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)


def test_the_cache_is_keyed_on_the_box_state_and_predictions_are_unchanged(model):
    """Passing the `BoxState` that a scene shows keys the cache on it: the predictions are
    bit-identical to those keyed on the scene alone and to uncached ones, the held box's grasp
    is no part of the key (the views do not show the held box), and another static model with
    the same state is another configuration."""
    from geometry.grasps import nominal_grasp
    from geometry.state import BoxState, Held

    scene, picks, place_scene, places = queries(make_scene())
    by_state, by_scene = AfpPredictor(model), AfpPredictor(model)
    uncached = AfpPredictor(model, cache_size=0)
    box_a = scene.box("a")
    for sc, q in ((scene, picks), (place_scene, places)):
        for grasp in (GraspType.TOP_X, GraspType.FRONT):
            held = None if sc is scene else Held("a", nominal_grasp(box_a, Pose(0, 0, 0), grasp))
            state = BoxState.of_scene(sc, held)
            got = by_state.predict(sc, q, state)
            assert np.array_equal(got, by_scene.predict(sc, q))
            assert np.array_equal(got, uncached.predict(sc, q))
    assert by_state.cache_info().misses == 2  # one (state, box, pose) per query group
    one_by_one = np.stack([by_state.images(scene, "a", picks[0][1]),
                           by_state.images(scene, "b", places[0][1])])
    conf = by_state.configuration(scene)
    for _ in range(2):  # the second time from the kept views and masks
        assert np.array_equal(by_state.batch_images(
            scene, [("a", picks[0][1]), ("b", places[0][1])], conf), one_by_one)
    lower = dataclasses.replace(scene, surfaces=(
        dataclasses.replace(scene.surfaces[0], center=(0.55, 0.3, 0.25)), scene.surfaces[1]))
    state = BoxState.of_scene(scene)
    assert configuration_key(lower, state) != configuration_key(scene, state)
    by_state.predict(lower, picks[:1], state)
    assert by_state.cache_info().misses == 3


def test_planner_predictions_keyed_on_bridge_states_equal_uncached_ones(model, tmp_path):
    """On a bundled problem, the planner's AFP-Net predictor (cache keyed on the bridge's
    `BoxState`) gives, state after state along a plan, exactly the probabilities of an uncached
    predictor that sees only the scene."""
    from afp_pddl.tamp.predictors import AfpNetPredictor
    from afp_pddl.tamp.solve import load_problem

    tp = load_problem("domains/pick-place/domain.pddl", "domains/pick-place/reorder-2.pddl")
    path = str(checkpoint.save(model, tmp_path / "m.pt"))
    planner = AfpNetPredictor(tp.bridge, path)
    plain = AfpPredictor(path, cache_size=0)
    state, seen = tp.task.init, 0
    for _ in range(4):
        ops = list(tp.task.applicable(state))
        steps = [(i, tp.bridge.step(op)) for i, op in enumerate(ops)]
        q = [(s.box, s.pose, s.kind, s.grasp) for _, s in steps if s is not None]
        want = plain.predict(tp.bridge.scene_for(state), q)
        for _ in range(2):  # the second time from the cache
            got = planner.predict(state, ops)
            assert np.array_equal(got[[i for i, s in steps if s is not None]], want)
        seen += len(q)
        state = tp.task.apply(state, ops[0])
    assert seen > 8 and planner.model.cache_info().hits > 0


def test_batched_hand_clearances_equal_one_by_one():
    """`hand_clearances` (one separation for all items, hand cuboids kept by (box, pose), their
    gaps kept by the other box and its pose) gives exactly `hand_clearance` of each item,
    picks (the box placed) and places (it is not), also where the kept dicts serve a scene
    whose shelf has moved (its surface gaps are its own) and one where a box has moved."""
    from geometry.clearance import hand_clearance, hand_clearances

    scene, picks, place_scene, places = queries(make_scene())
    shelf = dataclasses.replace(scene.surfaces[0], center=(0.5, 0.05, 0.2))
    moved = dataclasses.replace(scene, surfaces=(shelf, *scene.surfaces[1:]))
    pushed = dataclasses.replace(scene, placements={
        **scene.placements, "b": dataclasses.replace(scene.placements["b"], y=-0.03)})
    hands: dict = {}
    gaps: dict = {}
    for sc, items in ((scene, [("a", picks[0][1]), ("b", scene.placements["b"])]),
                      (place_scene, [("a", places[0][1]), ("a", Pose(0.5, 0.05, 0.06, 0.4))]),
                      (moved, [("a", picks[0][1])]),
                      (pushed, [("a", picks[0][1]), ("b", pushed.placements["b"])])):
        want = np.stack([hand_clearance(sc, b, p) for b, p in items])
        assert np.array_equal(hand_clearances(sc, items), want)  # nothing kept
        for _ in range(2):  # the second time with the kept hand cuboids and gaps
            assert np.array_equal(hand_clearances(sc, items, hands, gaps), want)
    assert len(hands) == 6
    assert len(gaps) > 0
    assert not np.array_equal(hand_clearance(pushed, "a", picks[0][1]),
                              hand_clearance(scene, "a", picks[0][1]))
    assert not np.array_equal(hand_clearance(moved, "a", picks[0][1]),
                              hand_clearance(scene, "a", picks[0][1]))


def test_shared_latents_are_reused_where_only_far_boxes_moved(model):
    """With `share_radius`, a state that differs from an earlier one only beyond the radius of
    an item reuses the item's latent (no encoding, the earlier p); a box moved within the
    radius is a new configuration; without sharing every change is."""
    scene = make_scene()
    q = [("a", scene.placements["a"], ActionKind.PICK, g) for g in GRASP_ORDER]
    far = dataclasses.replace(scene, placements={**scene.placements,
                                                 "b": Pose(0.5, 0.6, 0.35, 0.0)})
    near = dataclasses.replace(scene, placements={**scene.placements,
                                                  "b": Pose(0.62, 0.05, 0.06, 0.0)})
    shared = AfpPredictor(model, share_radius=0.3)
    exact = AfpPredictor(model)
    first = shared.predict(scene, q)
    assert shared.cache_info().misses == 1
    assert np.array_equal(shared.predict(far, q), first)  # b moved 0.3 -> 0.6 m away
    assert shared.cache_info().misses == 1
    shared.predict(near, q)                               # b now 0.13 m from a
    assert shared.cache_info().misses == 2
    exact.predict(scene, q)
    exact.predict(far, q)
    assert exact.cache_info().misses == 2
    assert np.array_equal(exact.predict(scene, q), first)  # the first encoding is exact
    with pytest.raises(ValueError):
        AfpPredictor(model, share_radius=0.0)
