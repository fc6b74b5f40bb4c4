"""learn.train on a small synthetic LabelledSet whose labels follow a simple image rule:
the loss goes down, the model learns it, checkpoints are written, training is seeded and an
interrupted run resumed gives the very same weights; batching encodes each image once."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pytest
import torch
from test_dataset import RuleChecker

from geometry.errors import InputError
from learn import checkpoint
from learn.model import AFPNet, AFPNetConfig
from learn.train import (
    ActionSet,
    TrainOptions,
    epoch_order,
    last_path_for,
    pos_weight_of,
    predict_logits,
    split_by_scene,
    train,
)

SMALL = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=24,
                     action_dim=8, hidden_dims=(16,))
# For the tests that check *learning* in a few seconds: a wider head, and no dropout, which
# slows the first epochs down on such a small problem.
LEARN = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=32,
                     action_dim=16, hidden_dims=(64,), dropout=0.0, stem_pool=False)


@pytest.fixture(autouse=True)
def one_thread():
    """One torch thread: on a loaded 2-core machine, two threads per test can be 10x slower."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@dataclass
class FakeLabelledSet:
    """Same fields as learn.dataset.LabelledSet."""

    images: np.ndarray
    item: np.ndarray
    action: np.ndarray
    label: np.ndarray
    reason: np.ndarray
    reasons: list[str]
    item_scene: np.ndarray
    manifest: dict = field(default_factory=dict)


def synthetic(n_scenes: int, items_per_scene: int = 4, size: int = 32, seed: int = 0):
    """A bright 8x8 square in the mask channels over noise; an action is feasible iff (square
    in the left half) XOR (the action is a place), so the net must use both the position in
    the image and the action. Each item has 3 to 6 distinct actions."""
    rng = np.random.default_rng(seed)
    m, sq = n_scenes * items_per_scene, 8
    images = (rng.random((m, 10, size, size)) * 40).astype(np.uint8)
    cols = rng.integers(0, size - sq, m)
    rows = rng.integers(0, size - sq, m)
    for i in range(m):
        images[i, 5:, rows[i]:rows[i] + sq, cols[i]:cols[i] + sq] = 255
    items, actions = [], []
    for i in range(m):
        acts = rng.choice(12, size=int(rng.integers(3, 7)), replace=False)
        items += [i] * acts.size
        actions += acts.tolist()
    item = np.asarray(items, dtype=np.int32)
    action = np.asarray(actions, dtype=np.int8)
    left = (cols + sq / 2) < size / 2
    label = (left[item] ^ (action >= 6)).astype(np.uint8)
    return FakeLabelledSet(
        images=images, item=item, action=action, label=label,
        reason=np.where(label == 1, -1, 0).astype(np.int8), reasons=["synthetic"],
        item_scene=np.repeat(np.arange(1000, 1000 + n_scenes, dtype=np.int64), items_per_scene),
    )


def test_split_by_scene_is_disjoint_and_seeded():
    data = synthetic(20)
    tr, va = split_by_scene(data, 0.25, seed=1)
    assert len(tr) + len(va) == data.item.size
    s_tr = set(data.item_scene[tr.item].tolist())
    s_va = set(data.item_scene[va.item].tolist())
    assert not s_tr & s_va and len(s_va) == 5
    _, va2 = split_by_scene(data, 0.25, seed=1)
    assert np.array_equal(va.item, va2.item)
    _, va3 = split_by_scene(data, 0.25, seed=2)
    assert not np.array_equal(va.item, va3.item)
    assert tr.images is data.images  # shared, not copied


def test_epoch_order_groups_items_and_is_seeded():
    s = ActionSet.of(synthetic(10))
    order = epoch_order(s, seed=0, epoch=0)
    assert sorted(order.tolist()) == list(range(len(s)))
    seq = s.item[order]
    # each item's actions are contiguous: the item changes exactly (number of items - 1) times
    assert int((seq[1:] != seq[:-1]).sum()) == s.n_items() - 1
    assert np.array_equal(order, epoch_order(s, 0, 0))
    assert not np.array_equal(order, epoch_order(s, 0, 1))


def test_action_set_validation():
    data = synthetic(3)
    data.label[0] = 3
    with pytest.raises(InputError, match="labels must be 0 or 1"):
        ActionSet.of(data, "d")
    data = synthetic(3)
    data.item[-1] = data.images.shape[0]
    with pytest.raises(InputError, match="item indices"):
        ActionSet.of(data, "d")
    data = synthetic(3)
    data.images = data.images.astype(np.float32)
    with pytest.raises(InputError, match="uint8"):
        ActionSet.of(data, "d")
    with pytest.raises(InputError, match="both classes"):
        pos_weight_of(np.ones(5, dtype=np.uint8))
    assert pos_weight_of(np.array([1, 0, 0, 0])) == 3.0


def test_a_few_steps_lower_the_loss():
    """50 Adam steps on a tiny fixture (2 scenes, ~40 actions): the eval-mode loss drops well
    below its starting value (~ln 2)."""
    torch.manual_seed(0)
    s = ActionSet.of(synthetic(2))
    model = AFPNet(LEARN)
    opt = torch.optim.Adam(model.parameters(), lr=2e-3)
    x = torch.from_numpy(s.images[s.item]).float() / 255
    a = torch.from_numpy(s.action.astype(np.int64))
    y = torch.from_numpy(s.label.astype(np.float32))

    def loss_now():
        model.eval()
        with torch.no_grad():
            return float(torch.nn.functional.binary_cross_entropy_with_logits(model(x, a), y))

    before = loss_now()
    for _ in range(50):
        model.train()
        loss = torch.nn.functional.binary_cross_entropy_with_logits(model(x, a), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert loss_now() < 0.85 * before


def test_each_image_encoded_once_per_batch(tmp_path, monkeypatch):
    data = synthetic(6)
    tr, va = split_by_scene(data, 0.3, seed=0)
    seen = []
    original = AFPNet.encode

    def spy(self, images, poses=None, clearance=None):
        seen.append(images.shape[0])
        return original(self, images, poses, clearance)

    monkeypatch.setattr(AFPNet, "encode", spy)
    opts = TrainOptions(epochs=1, batch_size=16, progress=False, threads=1)
    train(tr, va, tmp_path / "m.pt", SMALL, opts)
    order = epoch_order(tr, 0, 0)
    expected = [np.unique(tr.item[order[i:i + 16]]).size for i in range(0, len(tr), 16)]
    assert seen[:len(expected)] == expected  # then validation: each val image once
    assert sum(seen[len(expected):]) == va.n_items()


def test_train_learns_writes_checkpoints_and_logs(tmp_path):
    data = synthetic(60)
    tr, va = split_by_scene(data, 0.2, seed=0)
    logs = []
    opts = TrainOptions(epochs=8, patience=10, seed=0, progress=False, threads=1, batch_size=32,
                        lr=2e-3)
    res = train(tr, va, tmp_path / "model.pt", LEARN, opts, meta={"data": "synthetic"},
                on_epoch=lambda e, better: logs.append((e, better)))
    assert len(res.history) == 8 and len(logs) == 8 and logs[0][1]
    assert res.history[-1].loss < res.history[0].loss
    assert res.best_auc > 0.95, [round(e.val_auc, 3) for e in res.history]
    assert res.best_auc == max(e.val_auc for e in res.history)
    for e in res.history:
        assert e.seconds > 0 and e.images_per_s > 0 and 0 <= e.val_f1 <= 1
    model, meta = checkpoint.load(res.best_path)
    assert meta["best_epoch"] == res.best_epoch and meta["data"] == "synthetic"
    assert len(meta["history"]) == 8 and meta["counts"]["val_actions"] == len(va)
    assert meta["pos_weight"] == pytest.approx(pos_weight_of(tr.label))
    # the best file really holds the best epoch's weights: its validation AUC matches the log
    from learn.metrics import roc_auc
    assert roc_auc(predict_logits(model, va), va.label) == pytest.approx(res.best_auc, abs=1e-6)
    assert res.last_path == last_path_for(tmp_path / "model.pt") == tmp_path / "model.last.pt"
    assert "train_state" in checkpoint.read(res.last_path)
    assert "train_state" not in checkpoint.read(res.best_path)


def test_early_stopping(tmp_path):
    data = synthetic(20)
    tr, va = split_by_scene(data, 0.25, seed=0)
    opts = TrainOptions(epochs=50, patience=1, min_delta=1.0, progress=False, threads=1)
    res = train(tr, va, tmp_path / "m.pt", SMALL, opts)
    # the first epoch always improves; with min_delta 1 nothing later can, so it stops at 2
    assert len(res.history) == 2 and res.best_epoch == 1 and "early stopping" in res.stop_reason


def test_lr_drop_after_epochs_without_improvement_survives_resume(tmp_path):
    data = synthetic(12)
    tr, va = split_by_scene(data, 0.25, seed=0)
    opts = {"patience": 9, "min_delta": 1.0, "progress": False, "threads": 1, "lr_drop": 0.5}
    res = train(tr, va, tmp_path / "m.pt", SMALL, TrainOptions(epochs=3, **opts))

    def lr(path):
        return checkpoint.read(path)["train_state"]["optimizer"]["param_groups"][0]["lr"]
    # epoch 1 improves, epochs 2 and 3 cannot (min_delta 1): two drops
    assert lr(res.last_path) == pytest.approx(5e-4 / 4)
    more = train(tr, va, tmp_path / "m.pt", None, TrainOptions(epochs=4, **opts),
                 resume=res.last_path)
    assert lr(more.last_path) == pytest.approx(5e-4 / 8)


def test_restart_lr_continues_a_run_that_early_stopping_ended(tmp_path):
    """After growing the data, `restart_lr` resumes at a fresh learning rate with a fresh
    patience count; without it the resumed run stops at once."""
    data = synthetic(12)
    tr, va = split_by_scene(data, 0.25, seed=0)
    opts = {"patience": 2, "min_delta": 1.0, "progress": False, "threads": 1, "lr_drop": 0.5}
    res = train(tr, va, tmp_path / "m.pt", SMALL, TrainOptions(epochs=9, **opts))
    assert len(res.history) == 3 and "early stopping" in res.stop_reason

    def lr(path):
        return checkpoint.read(path)["train_state"]["optimizer"]["param_groups"][0]["lr"]
    same = train(tr, va, tmp_path / "a.pt", None, TrainOptions(epochs=9, **opts),
                 resume=res.last_path)
    assert len(same.history) == 3 and "already reached" in same.stop_reason
    more = train(tr, va, tmp_path / "b.pt", None,
                 TrainOptions(epochs=9, restart_lr=1e-3, **opts), resume=res.last_path)
    assert [e.epoch for e in more.history] == [1, 2, 3, 4, 5]
    assert lr(more.last_path) == pytest.approx(1e-3 / 4)  # two more epochs, two drops


def _weights(path):
    return checkpoint.read(path)["state_dict"]


def test_same_seed_same_weights_and_resume_is_exact(tmp_path):
    data = synthetic(16)
    tr, va = split_by_scene(data, 0.25, seed=0)
    opts = {"patience": 10, "seed": 7, "progress": False, "threads": 1, "batch_size": 32}
    full = train(tr, va, tmp_path / "a" / "m.pt", SMALL, TrainOptions(epochs=3, **opts))
    again = train(tr, va, tmp_path / "b" / "m.pt", SMALL, TrainOptions(epochs=3, **opts))
    wa, wb = _weights(full.last_path), _weights(again.last_path)
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    # "interrupted" after epoch 1, then resumed up to 3 epochs
    first = train(tr, va, tmp_path / "c" / "m.pt", SMALL, TrainOptions(epochs=1, **opts))
    resumed = train(tr, va, tmp_path / "c" / "m.pt", None, TrainOptions(epochs=3, **opts),
                    resume=first.last_path)
    wc = _weights(resumed.last_path)
    assert all(torch.equal(wa[k], wc[k]) for k in wa)
    assert [e.epoch for e in resumed.history] == [1, 2, 3]
    assert [e.val_auc for e in resumed.history] == [e.val_auc for e in full.history]
    bw, cw = _weights(full.best_path), _weights(resumed.best_path)
    assert all(torch.equal(bw[k], cw[k]) for k in bw)
    # another seed gives other weights
    other = train(tr, va, tmp_path / "d" / "m.pt", SMALL,
                  TrainOptions(epochs=1, **{**opts, "seed": 8}))
    wd, w1 = _weights(other.last_path), _weights(first.last_path)
    assert not all(torch.equal(wd[k], w1[k]) for k in wd)


def test_resume_from_a_model_without_state_is_refused(tmp_path):
    data = synthetic(8)
    tr, va = split_by_scene(data, 0.25, seed=0)
    res = train(tr, va, tmp_path / "m.pt", SMALL, TrainOptions(epochs=1, progress=False))
    with pytest.raises(InputError, match="no training state"):
        train(tr, va, tmp_path / "m2.pt", None, TrainOptions(epochs=2, progress=False),
              resume=res.best_path)


def test_image_size_mismatch_is_input_error(tmp_path):
    data = synthetic(8)
    tr, va = split_by_scene(data, 0.25, seed=0)
    with pytest.raises(InputError, match="the model takes"):
        train(tr, va, tmp_path / "m.pt", AFPNetConfig(), TrainOptions(epochs=1, progress=False))


def test_threads_restored(tmp_path):
    before = torch.get_num_threads()
    data = synthetic(8)
    tr, va = split_by_scene(data, 0.25, seed=0)
    seen = []
    train(tr, va, tmp_path / "m.pt", SMALL, TrainOptions(epochs=1, progress=False, threads=2),
          on_epoch=lambda e, better: seen.append(torch.get_num_threads()))
    assert seen == [2] and torch.get_num_threads() == before == 1


# ------------------------------------------------------------------ CLI, end to end on files


def rule_chunk(seeds, n_boxes, image_size, *rest):
    """learn.labels.label_chunk with the rule checker (extra options passed through)."""
    from learn.labels import label_scene
    return [label_scene(s, n_boxes, image_size, RuleChecker(), *rest) for s in seeds]


@pytest.fixture(scope="module")
def rule_datasets(tmp_path_factory):
    """Real dataset directories (real scenes, real encodings, real shard files) with rule
    labels, for the train and evaluate commands."""
    from learn.generate import GenerateConfig, generate
    root = tmp_path_factory.mktemp("rule-data")
    for name, n, seed in (("train", 12, 1), ("val", 4, 2)):
        generate(GenerateConfig(scenes=n, seed=seed, image_size=32, scenes_per_shard=6),
                 root / name, task_fn=rule_chunk)
    return root


def test_cli_train_resume_and_evaluate(rule_datasets, tmp_path, capsys):
    import json

    from afp_pddl.cli.main import main
    small = ["--widths", "8,16", "--blocks", "1,1", "--stem-width", "8", "--latent-dim", "32",
             "--hidden", "32", "--threads", "1", "--no-progress", "--batch-size", "32"]
    model = tmp_path / "out" / "model.pt"
    rc = main(["train", "--data", str(rule_datasets / "train"), "--val",
               str(rule_datasets / "val"), "--out", str(model), "--epochs", "1", *small])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "best epoch 1" in out and "epoch   1" in err
    assert model.is_file() and (tmp_path / "out" / "model.last.pt").is_file()
    rc = main(["train", "--data", str(rule_datasets / "train"), "--val",
               str(rule_datasets / "val"), "--out", str(model), "--epochs", "3",
               "--resume", str(tmp_path / "out" / "model.last.pt"), *small])
    out, err = capsys.readouterr()
    assert rc == 0, err
    lines = [ln.split() for ln in out.splitlines() if ln[:5].strip().isdigit()]
    assert [ln[0] for ln in lines] == ["1", "2", "3"]
    _, meta = checkpoint.load(model)
    assert meta["train_data"] == str(rule_datasets / "train")
    assert meta["train_manifest"]["counts"]["scenes"] == 12

    rc = main(["evaluate", "--model", str(model), "--data", str(rule_datasets / "val"),
               "--out", str(tmp_path / "ev")])
    out, err = capsys.readouterr()
    assert rc == 0, err
    table = {ln.split()[0]: ln.split() for ln in out.splitlines() if ln.strip()}
    for row in ("all", "pick", "place", "top_x", "right", "place:random"):
        assert row in table, out
    report = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    assert report["rows"]["all"]["n"] == int(table["all"][1])
    assert "mirror off" in out and report["mirror"] is False  # trained without augmentation
    rc = main(["evaluate", "--model", str(model), "--data", str(rule_datasets / "val"),
               "--mirror"])
    out_m, err = capsys.readouterr()
    assert rc == 0, err
    assert "mirror on" in out_m
    assert {ln.split()[0]: ln.split() for ln in out_m.splitlines() if ln.strip()}["all"] != \
        table["all"]
    assert (tmp_path / "ev" / "roc.png").read_bytes()[:4] == b"\x89PNG"

    # bad input: exit code 2 and a located message, no traceback
    rc = main(["evaluate", "--model", str(tmp_path / "nope.pt"), "--data",
               str(rule_datasets / "val")])
    out, err = capsys.readouterr()
    assert rc == 2 and "nope.pt" in err and "not found" in err and out == ""
    rc = main(["train", "--data", str(tmp_path), "--out", str(model)])
    assert rc == 2 and "manifest" in capsys.readouterr().err


def test_cli_reencode_train_and_evaluate_with_the_local_zoom(rule_datasets, tmp_path, capsys):
    """A dataset re-encoded with the zoom trains a 20-channel model that records the zoom;
    evaluate refuses data without it; the predictor encodes with it."""
    from afp_pddl.cli.main import main
    from learn.predictor import AfpPredictor
    from learn.scene_sampler import sample_scene

    z = tmp_path / "zoom"
    for name in ("train", "val"):
        rc = main(["dataset", "reencode", str(rule_datasets / name), "--out", str(z / name),
                   "--local-extent", "0.3", "--workers", "1"])
        out, err = capsys.readouterr()
        assert rc == 0, err
        assert "local zoom 0.3 m" in out
    model = tmp_path / "m.pt"
    small = ["--widths", "8,16", "--blocks", "1,1", "--stem-width", "8", "--latent-dim", "32",
             "--hidden", "32", "--threads", "1", "--no-progress", "--batch-size", "32",
             "--epochs", "1", "--augment-mirror"]
    rc = main(["train", "--data", str(z / "train"), "--val", str(z / "val"), "--out",
               str(model), *small])
    assert rc == 0, capsys.readouterr().err
    net, _ = checkpoint.load(model)
    assert net.config.local_extent == 0.3 and net.config.in_channels == 20
    capsys.readouterr()
    # training data with the zoom, validation data without: refused before training
    rc = main(["train", "--data", str(z / "train"), "--val", str(rule_datasets / "val"),
               "--out", str(tmp_path / "m2.pt"), *small])
    assert rc == 2 and "zoom" in capsys.readouterr().err
    assert main(["evaluate", "--model", str(model), "--data", str(z / "val")]) == 0
    capsys.readouterr()
    rc = main(["evaluate", "--model", str(model), "--data", str(rule_datasets / "val")])
    assert rc == 2 and "20x32x32" in capsys.readouterr().err
    scene = sample_scene(5)
    box = scene.boxes[0].name
    pred = AfpPredictor(net)
    x = pred.images(scene, box, scene.placements[box])
    assert x.shape == (20, 32, 32)
    assert pred.predict_all(scene, box, scene.placements[box]).shape == (2, 6)


def test_cli_train_with_the_box_pose_and_evaluate(rule_datasets, tmp_path, capsys):
    from afp_pddl.cli.main import main

    model = tmp_path / "pose.pt"
    rc = main(["train", "--data", str(rule_datasets / "train"), "--val",
               str(rule_datasets / "val"), "--out", str(model), "--epochs", "1",
               "--pose-dim", "8", "--augment-mirror", "--lr-drop", "0.5", "--widths", "8,16",
               "--blocks", "1,1", "--stem-width", "8", "--latent-dim", "32", "--hidden", "32",
               "--threads", "1", "--no-progress", "--batch-size", "32"])
    assert rc == 0, capsys.readouterr().err
    net, meta = checkpoint.load(model)
    assert net.config.pose_dim == 8 and meta["options"]["lr_drop"] == 0.5
    capsys.readouterr()
    assert main(["evaluate", "--model", str(model), "--data", str(rule_datasets / "val")]) == 0
    assert "all" in capsys.readouterr().out
    rc = main(["train", "--data", str(rule_datasets / "train"), "--out", str(model),
               "--lr-drop", "0"])
    assert rc == 2 and "--lr-drop" in capsys.readouterr().err
    rc = main(["train", "--data", str(rule_datasets / "train"), "--out", str(model),
               "--restart-lr", "1e-4"])
    assert rc == 2 and "--restart-lr" in capsys.readouterr().err


# ------------------------------------------------------------------ mirror augmentation

@pytest.mark.parametrize("seed", [3, 11, 12])
def test_mirror_images_equal_the_encoding_of_the_mirrored_scene(seed):
    from geometry.encoding import encode
    from learn.mirror import mirror_images, mirror_poses, mirror_scene
    from learn.scene_sampler import sample_scene

    scene = sample_scene(seed)
    mirrored = mirror_scene(scene)
    for (name, pose), local in zip(scene.placements.items(), (0.0, 0.3), strict=False):
        img = encode(scene, name, pose, 32, local)
        want = encode(mirrored, name, mirrored.placements[name], 32, local)
        assert img.std() > 0
        np.testing.assert_allclose(mirror_images(img), want, atol=1e-6)
        np.testing.assert_allclose(mirror_images(torch.from_numpy(img)).numpy(), want,
                                   atol=1e-6)
        np.testing.assert_array_equal(mirror_images(mirror_images(img)), img)
        m = mirrored.placements[name]
        np.testing.assert_allclose(mirror_poses(np.array([[pose.x, pose.y, pose.z, pose.yaw]],
                                                         np.float32)),
                                   [[m.x, m.y, m.z, m.yaw]], atol=1e-6)


def test_mirror_actions_swap_left_and_right_only():
    from geometry.grasp_types import ACTION_ORDER, GRASP_ORDER, ActionKind, GraspType
    from geometry.grasp_types import action_index as ai
    from learn.mirror import mirror_actions

    got = mirror_actions(np.arange(12))
    for kind in ACTION_ORDER:
        for g in GRASP_ORDER:
            other = {GraspType.LEFT: GraspType.RIGHT, GraspType.RIGHT: GraspType.LEFT}.get(g, g)
            assert got[ai(kind, g)] == ai(kind, other)
    assert torch.equal(mirror_actions(torch.arange(12)), torch.from_numpy(got))
    assert mirror_actions(np.array([ai(ActionKind.PLACE, GraspType.LEFT)]))[0] == 11


def test_training_with_mirror_augmentation_is_seeded(tmp_path):
    data = synthetic(10)
    tr, va = split_by_scene(data, 0.2, seed=0)
    opts = {"epochs": 1, "progress": False, "threads": 1, "augment_mirror": True}
    a = train(tr, va, tmp_path / "a.pt", SMALL, TrainOptions(**opts))
    b = train(tr, va, tmp_path / "b.pt", SMALL, TrainOptions(**opts))
    c = train(tr, va, tmp_path / "c.pt", SMALL, TrainOptions(**{**opts, "augment_mirror": False}))
    wa, wb, wc = _weights(a.last_path), _weights(b.last_path), _weights(c.last_path)
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert not all(torch.equal(wa[k], wc[k]) for k in wa)


def test_mirror_averaged_logits_are_symmetric_and_the_mean_of_both_images():
    from learn.mirror import mirror_actions, mirror_images, mirror_poses

    data = synthetic(6)
    rng = np.random.default_rng(0)
    s = ActionSet(data.images, data.item, data.action, data.label,
                  pose=rng.normal(size=(data.images.shape[0], 4)).astype(np.float32))
    torch.manual_seed(0)
    model = AFPNet(replace(SMALL, pose_dim=6)).eval()
    mirrored = ActionSet(mirror_images(s.images), s.item, mirror_actions(s.action), s.label,
                         pose=mirror_poses(s.pose))
    plain, plain_m = predict_logits(model, s), predict_logits(model, mirrored)
    avg = predict_logits(model, s, mirror=True)
    np.testing.assert_allclose(avg, 0.5 * (plain + plain_m), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(predict_logits(model, mirrored, mirror=True), avg,
                               rtol=1e-5, atol=1e-5)
    assert not np.allclose(avg, plain, atol=1e-3)
    # chunking does not change the result
    np.testing.assert_allclose(predict_logits(model, s, batch_images=5, mirror=True), avg,
                               rtol=1e-5, atol=1e-5)


def test_training_zeroes_subnormal_weights_and_adam_moments(tmp_path, monkeypatch):
    """Subnormal values (left by weight decay and by Adam's decaying averages) slow CPU
    arithmetic many times over, whatever `torch.set_flush_denormal` says in the main thread;
    the training loop zeroes them in the weights and in the optimizer's moments."""
    import learn.train as lt

    tiny = torch.finfo(torch.float32).tiny
    seen = []
    real = lt._flush_subnormal

    def poisoned(model, optimizer):
        with torch.no_grad():  # plant subnormals just before the flush runs
            for p in model.parameters():
                p.view(-1)[0] = tiny / 4
            for st in optimizer.state.values():
                st["exp_avg"].view(-1)[0] = -tiny / 8
        n = real(model, optimizer)
        tensors = [*model.parameters(), *(st["exp_avg"] for st in optimizer.state.values())]
        left = sum(int(((t != 0) & (t.abs() < tiny)).sum()) for t in tensors)
        seen.append((n, len(list(model.parameters())), left))
        return n

    monkeypatch.setattr(lt, "_flush_subnormal", poisoned)
    data = synthetic(6)
    tr, va = split_by_scene(data, 0.34, seed=0)
    opts = TrainOptions(epochs=1, seed=0, progress=False, threads=1, batch_size=16)
    train(tr, va, tmp_path / "m.pt", SMALL, opts)
    assert seen, "the training loop never flushed"
    for n, n_params, left in seen:
        assert n >= 2 * n_params  # one planted value per weight tensor and per first moment
        assert left == 0


def test_cli_trains_on_several_datasets_together(rule_datasets, tmp_path, capsys):
    from afp_pddl.cli.main import main
    from learn import dataset
    from learn.generate import GenerateConfig, generate
    generate(GenerateConfig(scenes=3, seed=7, n_boxes=5, image_size=32, scenes_per_shard=6),
             tmp_path / "five", task_fn=rule_chunk)
    n = len(dataset.load(rule_datasets / "train")) + len(dataset.load(tmp_path / "five"))
    small = ["--widths", "8,16", "--blocks", "1,1", "--stem-width", "8", "--latent-dim", "32",
             "--hidden", "32", "--threads", "1", "--no-progress", "--batch-size", "32"]
    model = tmp_path / "m.pt"
    rc = main(["train", "--data", str(rule_datasets / "train"), str(tmp_path / "five"),
               "--val", str(rule_datasets / "val"), "--out", str(model), "--epochs", "1", *small])
    _, err = capsys.readouterr()
    assert rc == 0, err
    assert f"training on {n} actions" in err
    _, meta = checkpoint.load(model)
    assert meta["train_data"] == f"{rule_datasets / 'train'},{tmp_path / 'five'}"
    parts = meta["train_manifest"]["parts"]
    assert [p["config"]["n_boxes"] for p in parts] == [2, 5]
    assert [p["counts"]["scenes"] for p in parts] == [12, 3]
    # the same directory twice is refused with a located message, exit 2
    rc = main(["train", "--data", str(tmp_path / "five"), str(tmp_path / "five"),
               "--out", str(model), *small])
    assert rc == 2 and "given twice" in capsys.readouterr().err
