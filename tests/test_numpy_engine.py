"""AFP-Net in numpy (the predictor's default engine) computes what torch computes, reads only
what a checkpoint may hold, and checks the weights as `learn.checkpoint` does."""

from __future__ import annotations

import io
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry.errors import InputError
from learn import checkpoint
from learn.model import AFPNet, AFPNetConfig
from learn.numpy_net import NumpyAFPNet, pose_features
from learn.predictor import PACKAGED, AfpPredictor, default_model_path
from learn.scene_sampler import sample_scene
from learn.weights_reader import digest, read_arrays

ALL = [(k, g) for k in ("pick", "place") for g in
       ("top_x", "top_y", "front", "rear", "left", "right")]


@pytest.mark.parametrize("cfg", [
    AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 2), latent_dim=24,
                 action_dim=8, hidden_dims=(16,), pose_dim=4, clearance_dim=6),
    AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=24,
                 action_dim=8, hidden_dims=(16, 8), stem_pool=False, coord_channels=True),
    AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 2), latent_dim=24,
                 hidden_dims=(16,), pose_dim=4, clearance_dim=6, head="grasp_types"),
    AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=24,
                 hidden_dims=(16, 8), head="grasp_types"),
])
def test_numpy_network_equals_torch_in_eval_mode(cfg, tmp_path):
    """Both heads, with and without poses and clearances."""
    torch.manual_seed(0)
    model = AFPNet(cfg)
    if model.own_weight is not None:  # zero at the start: give its term something to add
        torch.nn.init.normal_(model.own_weight)
    model.train()
    with torch.no_grad():  # batch-norm statistics that are not the identity
        model.encode(torch.rand(32, cfg.in_channels, 32, 32), torch.rand(32, 4),
                     torch.rand(32, 24) * 0.1)
    model.eval()
    weights = read_arrays(checkpoint.save(model, tmp_path / "m.pt"))
    net = NumpyAFPNet.from_state(weights.config, weights.state)
    rng = np.random.default_rng(1)
    x = rng.random((5, cfg.in_channels, 32, 32), dtype=np.float32)
    poses = rng.uniform(-1, 1, (5, 4)).astype(np.float32)
    clear = rng.uniform(-0.05, 0.1, (5, 24)).astype(np.float32)
    with torch.no_grad():
        want_z = model.encode(torch.from_numpy(x), torch.from_numpy(poses),
                              torch.from_numpy(clear)).numpy()
        want = model.decode_all(torch.from_numpy(want_z)).numpy()
    z = net.encode(x, poses, clear)
    assert np.allclose(z, want_z, atol=1e-5)
    assert np.allclose(net.decode_all(z), want, atol=1e-5)
    assert np.allclose(net.decode(z, np.arange(5) % 12), want[np.arange(5), np.arange(5) % 12],
                       atol=1e-5)


def test_dead_weights_are_dropped_and_the_outputs_stay_torchs(tmp_path):
    """As weight decay leaves them in trained networks: a block whose second convolution has
    only ~1e-30 weights, and first-convolution channels with none and a negative bias (and one
    with a positive bias, which must stay). The numpy engine drops what cannot change an output
    and computes what torch computes."""
    from learn.numpy_net import Block, ShiftBlock

    cfg = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(2, 2),
                       latent_dim=24, action_dim=8, hidden_dims=(16,), pose_dim=4,
                       clearance_dim=6)
    torch.manual_seed(3)
    model = AFPNet(cfg)
    model.train()
    with torch.no_grad():
        model.encode(torch.rand(32, cfg.in_channels, 32, 32), torch.rand(32, 4),
                     torch.rand(32, 24) * 0.1)
        stages = model.encoder.stages
        stages[1].conv2.weight.mul_(1e-30)               # a dead block, as weight decay leaves
        stages[1].conv1.weight.mul_(1e-30)
        stages[3].conv1.weight[:5].mul_(1e-30)           # dead channels of a first convolution
        stages[3].bn1.bias[:4] = -0.5                    # ... four of them with a bias <= 0
        stages[3].bn1.bias[4] = 0.3                      # ... and one constant, kept
    model.eval()
    weights = read_arrays(checkpoint.save(model, tmp_path / "m.pt"))
    net = NumpyAFPNet.from_state(weights.config, weights.state)
    assert isinstance(net.blocks[1], ShiftBlock)
    assert isinstance(net.blocks[3], Block)
    assert net.blocks[3].conv1.weight.shape[1] == 16 - 4
    assert net.blocks[3].conv2.weight.shape[0] == 9 * (16 - 4)
    x = np.random.default_rng(4).random((3, cfg.in_channels, 32, 32), dtype=np.float32)
    poses = np.random.default_rng(5).uniform(-1, 1, (3, 4)).astype(np.float32)
    clear = np.random.default_rng(6).uniform(-0.05, 0.1, (3, 24)).astype(np.float32)
    with torch.no_grad():
        want = model.encode(torch.from_numpy(x), torch.from_numpy(poses),
                            torch.from_numpy(clear)).numpy()
    assert np.allclose(net.encode(x, poses, clear), want, atol=1e-5)


@pytest.mark.parametrize("cfg", [
    AFPNetConfig(),
    AFPNetConfig(blocks=(2, 2, 2, 2), pose_dim=32, clearance_dim=32),
    AFPNetConfig(stem_pool=False, image_size=32, coord_channels=True, hidden_dims=(8,)),
    AFPNetConfig(local_extent=0.2, in_channels=20, widths=(8, 16, 32), blocks=(1, 2, 1)),
])
def test_expected_shapes_are_the_torch_models(cfg):
    from learn.weights_reader import expected_shapes

    want = {k: tuple(v.shape) for k, v in AFPNet(cfg).state_dict().items()}
    assert expected_shapes(cfg) == want


def test_pose_features_equal_torch():
    from learn.model import pose_features as torch_features

    poses = np.random.default_rng(2).uniform(-2, 2, (50, 4)).astype(np.float32)
    assert np.allclose(pose_features(poses), torch_features(torch.from_numpy(poses)).numpy(),
                       atol=1e-6)


@pytest.mark.parametrize("name", ["default", "small"])
def test_packaged_weights_predict_the_same_in_both_engines(name):
    numpy_pred, torch_pred = AfpPredictor(name), AfpPredictor(name, engine="torch")
    assert numpy_pred.engine.name == "numpy" and torch_pred.engine.name == "torch"
    for seed in range(3):
        scene = sample_scene(seed)
        for box, pose in sorted(scene.placements.items())[:2]:
            q = [(box, pose, k, g) for k, g in ALL]
            assert np.abs(numpy_pred.predict(scene, q) - torch_pred.predict(scene, q)).max() < 1e-5


def test_the_digest_is_the_checkpoints():
    path = default_model_path()
    weights = read_arrays(path)
    payload = checkpoint.read(path)
    assert payload["checksum"]["sha256"] == checkpoint.state_digest(payload["state_dict"])
    dtypes = {k: str(v.dtype) for k, v in payload["state_dict"].items()}
    assert digest({k: v.numpy() for k, v in payload["state_dict"].items()}, dtypes) == \
        payload["checksum"]["sha256"]
    assert set(weights.state) == set(payload["state_dict"])
    assert PACKAGED["default"] == path


class _Boom:
    def __reduce__(self):
        return (print, ("this must never run",))


def test_a_pickle_that_asks_for_anything_else_is_refused_without_running_it(tmp_path, capsys):
    bad = tmp_path / "evil.pt"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("evil/data.pkl", pickle.dumps({"format": "afp-net", "x": _Boom()}))
    with pytest.raises(InputError) as info:
        read_arrays(bad)
    assert "refusing to load builtins.print" in str(info.value) and str(bad) in str(info.value)
    assert "never run" not in capsys.readouterr().out


@pytest.mark.parametrize("content, fragment", [
    (b"", "not a readable AFP-Net checkpoint"),
    (b"PK\x03\x04 truncated", "not a readable AFP-Net checkpoint"),
    (None, "not an AFP-Net checkpoint"),
])
def test_bad_files_name_what_is_wrong(tmp_path, content, fragment):
    path = tmp_path / "bad.pt"
    if content is None:
        buf = io.BytesIO()
        torch.save({"weights": torch.zeros(2)}, buf)
        content = buf.getvalue()
    path.write_bytes(content)
    with pytest.raises(InputError) as info:
        read_arrays(path)
    assert fragment in str(info.value) and str(path) in str(info.value)


def test_a_weight_of_the_wrong_shape_or_missing_is_named(tmp_path):
    torch.manual_seed(0)
    cfg = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1),
                       latent_dim=24, action_dim=8, hidden_dims=(16,))
    model = AFPNet(cfg)
    path = checkpoint.save(model, tmp_path / "m.pt")
    payload = torch.load(path, weights_only=True)
    payload["state_dict"]["encoder.fc.bias"] = torch.zeros(7)
    del payload["checksum"]
    torch.save(payload, tmp_path / "shape.pt")
    with pytest.raises(InputError, match="'encoder.fc.bias' has shape \\(7,\\)"):
        read_arrays(tmp_path / "shape.pt")
    del payload["state_dict"]["head.1.weight"]
    torch.save(payload, tmp_path / "missing.pt")
    with pytest.raises(InputError, match="missing weights 'head.1.weight'"):
        read_arrays(Path(tmp_path / "missing.pt"))


def test_the_split_stem_is_the_stem():
    """The packaged network's stem as two sums (scene views and box views each kept per
    distinct image, the box's views summed only where they are not zero) gives the dense
    stem's output: on a planner's batch (items of one scene and their mirror images), again
    from the kept parts, on empty box views and on box views too full for the sparse sum."""
    from learn.mirror import mirror_images

    pred = AfpPredictor("default")
    net = pred.engine.net
    assert net.split_stem is not None
    scene = sample_scene(4)
    x = pred.batch_images(scene, sorted(scene.placements.items())[:3])
    x = np.concatenate([x, mirror_images(x)])
    assert 0 < np.count_nonzero(x[:, 5:]) < 0.05 * x[:, 5:].size  # the sparse sum runs

    def dense(images):
        return net.stem(np.ascontiguousarray(images.transpose(0, 2, 3, 1)))

    for _ in range(2):  # the second time from the kept views
        assert np.allclose(net.split_stem(x), dense(x), atol=1e-5)
    assert len(net.split_stem.kept) == 2  # the scene's views and their mirror image
    # each distinct box views image (an item's, its mirror image's) is kept once
    assert len(net.split_stem.kept_boxes) == len({im[5:].tobytes() for im in x}) >= 3
    empty = x.copy()
    empty[:, 5:] = 0.0  # no box pixel at all
    assert np.allclose(net.split_stem(empty), dense(empty), atol=1e-5)
    full = x.copy()
    full[:, 5:] = np.random.default_rng(0).random(full[:, 5:].shape, dtype=np.float32)
    assert np.allclose(net.split_stem(full), dense(full), atol=1e-5)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 3), st.integers(1, 13), st.integers(1, 13), st.integers(1, 5),
       st.integers(0, 2**32 - 1))
def test_the_max_pool_is_torchs(b, h, w, c, seed):
    """The separable max pool gives torch's MaxPool2d(3, 2, 1) on any map, odd sizes and
    negative values included (padding never wins)."""
    from learn.numpy_net import _max_pool

    x = np.random.default_rng(seed).normal(size=(b, h, w, c)).astype(np.float32)
    want = torch.nn.functional.max_pool2d(torch.from_numpy(x).permute(0, 3, 1, 2), 3, 2, 1)
    np.testing.assert_array_equal(_max_pool(x), want.permute(0, 2, 3, 1).numpy())
