"""The grasp-type head (`AFPNetConfig.head = "grasp_types"`): one pass gives all 12 logits,
it is fitted on a trained network's frozen encoder against the labels and the teacher's
probabilities, and the planner's predictor runs it in numpy as torch does."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_train import one_thread, rule_chunk  # noqa: F401 - one_thread: autouse here too

from learn import checkpoint, dataset
from learn.config import HeadOptions
from learn.head_training import fit_head, latents, student_of
from learn.model import AFPNet, AFPNetConfig
from learn.train import ActionSet

SMALL = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=32,
                     hidden_dims=(32,), pose_dim=4, clearance_dim=8)


@pytest.fixture(scope="module")
def rule_data(tmp_path_factory):
    """Real dataset directories (real scenes, encodings and clearances) with rule labels."""
    from learn.generate import GenerateConfig, generate
    root = tmp_path_factory.mktemp("head-data")
    for name, n, seed in (("train", 10, 11), ("val", 4, 12)):
        generate(GenerateConfig(scenes=n, seed=seed, image_size=32, scenes_per_shard=5),
                 root / name, task_fn=rule_chunk)
    return root


def _sets(root):
    return (ActionSet.of(dataset.load(root / "train"), "train"),
            ActionSet.of(dataset.load(root / "val"), "val"))


def _teacher() -> AFPNet:
    torch.manual_seed(3)
    return AFPNet(SMALL).eval()


def test_the_student_keeps_the_teachers_encoders_and_trains_only_its_head(rule_data):
    train, _ = _sets(rule_data)
    teacher = _teacher()
    student = student_of(teacher, HeadOptions(hidden_dims=(16,)))
    items = np.unique(train.item)[:6]
    np.testing.assert_array_equal(latents(student, train, items, False),
                                  latents(teacher, train, items, False))
    trainable = {n for n, p in student.named_parameters() if p.requires_grad}
    assert trainable == {"head.1.weight", "head.1.bias", "head.4.weight", "head.4.bias",
                         "own_weight"}
    assert student.config.head == "grasp_types" and student.action_encoder is None


def test_one_pass_gives_what_decode_gives_for_each_action():
    torch.manual_seed(0)
    model = AFPNet(AFPNetConfig(**{**SMALL.__dict__, "head": "grasp_types"})).eval()
    torch.nn.init.normal_(model.own_weight)
    z = torch.rand(5, model.config.code_dim) - 0.3
    with torch.no_grad():
        table = model.decode_all(z)
        for a in range(12):
            np.testing.assert_allclose(model.decode(z, torch.full((5,), a)).numpy(),
                                       table[:, a].numpy(), rtol=1e-6, atol=1e-6)
    assert table.shape == (5, 12)


def test_the_head_learns_the_teacher(rule_data):
    """Fitted mostly against the teacher's probabilities (a teacher whose head is sharpened,
    so that they spread over [0, 1]), the head's probabilities move towards the teacher's."""
    train, val = _sets(rule_data)
    teacher = _teacher()
    with torch.no_grad():
        teacher.head[-1].weight *= 30.0
    opts = HeadOptions(hidden_dims=(32,), epochs=20, patience=20, lr=3e-3, distill=20.0)
    fresh = student_of(teacher, opts).eval()
    fit = fit_head(teacher, train, val, opts)
    z = torch.from_numpy(latents(teacher, val, np.unique(val.item), False))
    with torch.no_grad():
        want = torch.sigmoid(teacher.decode_all(z))
        before = (torch.sigmoid(fresh.decode_all(z)) - want).abs().mean()
        after = (torch.sigmoid(fit.model.decode_all(z)) - want).abs().mean()
    assert float(want.std()) > 0.05  # the teacher does not say the same everywhere
    assert after < 0.5 * before


def test_the_head_learns_the_labels(rule_data):
    """Fitted on the labels alone (`distill` 0), the head's validation AUC beats the fresh
    head's, and the model kept is the best epoch's."""
    from learn.metrics import roc_auc
    from learn.train import predict_logits

    train, val = _sets(rule_data)
    teacher = _teacher()
    opts = HeadOptions(hidden_dims=(32,), epochs=15, patience=15, lr=3e-3, distill=0.0)
    fresh = student_of(teacher, opts)
    fresh_auc = roc_auc(predict_logits(fresh, val, mirror=True), val.label)
    fit = fit_head(teacher, train, val, opts)
    auc = roc_auc(predict_logits(fit.model, val, mirror=True), val.label)
    assert auc == pytest.approx(fit.best_auc, abs=1e-6)
    assert auc > fresh_auc + 0.1
    assert fit.best_auc == max(e.val_auc for e in fit.history)


def test_cli_train_head_writes_a_model_the_predictor_runs_in_numpy(rule_data, tmp_path,
                                                                    capsys):
    from afp_pddl.cli.main import main
    from learn.predictor import AfpPredictor
    from learn.scene_sampler import sample_scene

    teacher_path = checkpoint.save(_teacher(), tmp_path / "teacher.pt")
    out = tmp_path / "head.pt"
    rc = main(["train-head", "--teacher", str(teacher_path), "--data",
               str(rule_data / "train"), "--val", str(rule_data / "val"), "--out", str(out),
               "--hidden", "16", "--epochs", "2", "--threads", "1"])
    stdout, err = capsys.readouterr()
    assert rc == 0, err
    assert "best epoch" in stdout and "epoch   2" in err
    model, meta = checkpoint.load(out)
    assert model.config.head == "grasp_types" and model.config.hidden_dims == (16,)
    assert meta["options"]["augment_mirror"] is True
    assert meta["teacher"]["state_dict_sha256"] == \
        checkpoint.read(teacher_path)["checksum"]["sha256"]
    scene = sample_scene(5)
    queries = [(b, p, k, g) for b, p in scene.placements.items()
               for k, g in (("pick", "top_x"), ("pick", "left"))]
    by_numpy = AfpPredictor(out, engine="numpy").predict(scene, queries)
    by_torch = AfpPredictor(out, engine="torch").predict(scene, queries)
    np.testing.assert_allclose(by_numpy, by_torch, atol=1e-5)


def test_cli_train_head_names_a_bad_option(rule_data, tmp_path, capsys):
    from afp_pddl.cli.main import main

    teacher_path = checkpoint.save(_teacher(), tmp_path / "teacher.pt")
    rc = main(["train-head", "--teacher", str(teacher_path), "--data",
               str(rule_data / "train"), "--val", str(rule_data / "val"), "--out",
               str(tmp_path / "h.pt"), "--distill", "-1"])
    assert rc != 0
    assert "--distill" in capsys.readouterr().err


def test_cli_train_builds_or_converts_to_a_grasp_type_head(rule_data, tmp_path, capsys):
    """`train --head grasp_types` trains a new network with the one-pass head, and with
    `--init-from` a model with the action head gets a fresh grasp-type head on its encoder,
    everything trained."""
    from afp_pddl.cli.main import main

    small = ["--widths", "8,16", "--blocks", "1,1", "--stem-width", "8", "--latent-dim", "32",
             "--hidden", "16", "--threads", "1", "--no-progress", "--batch-size", "32",
             "--epochs", "1", "--pose-dim", "4", "--clearance-dim", "8"]
    data = ["--data", str(rule_data / "train"), "--val", str(rule_data / "val")]
    rc = main(["train", *data, "--out", str(tmp_path / "new.pt"), "--head", "grasp_types",
               *small])
    assert rc == 0, capsys.readouterr().err
    model, _ = checkpoint.load(tmp_path / "new.pt")
    assert model.config.head == "grasp_types" and model.action_encoder is None
    teacher_path = checkpoint.save(_teacher(), tmp_path / "teacher.pt")
    rc = main(["train", *data, "--out", str(tmp_path / "converted.pt"), "--init-from",
               str(teacher_path), "--head", "grasp_types", "--hidden", "16", "--epochs", "1",
               "--threads", "1", "--no-progress", "--batch-size", "32"])
    assert rc == 0, capsys.readouterr().err
    converted, _ = checkpoint.load(tmp_path / "converted.pt")
    assert converted.config.head == "grasp_types" and converted.config.hidden_dims == (16,)
    teacher = _teacher()
    # the encoder was trained too: it moved from the teacher's
    assert not torch.equal(converted.encoder.fc.weight, teacher.encoder.fc.weight)
