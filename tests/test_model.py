"""learn.model: shapes, the encode/decode split, the all-actions decoder, config round trip."""

from __future__ import annotations

import math

import pytest
import torch

from geometry.grasp_types import GRASP_ORDER
from learn.model import AFPNet, AFPNetConfig, count_parameters

SMALL = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=24,
                     action_dim=8, hidden_dims=(16,))


def test_default_config_shapes():
    torch.manual_seed(0)
    model = AFPNet().eval()
    cfg = model.config
    assert (cfg.in_channels, cfg.image_size) == (10, 64)
    assert cfg.grasp_order == tuple(g.value for g in GRASP_ORDER)
    assert cfg.feature_map_size() == 2
    x = torch.rand(3, 10, 64, 64)
    z = model.encode(x)
    assert z.shape == (3, cfg.latent_dim) and (z >= 0).all()  # FC+ReLU
    logits = model.decode(z, torch.tensor([0, 5, 11]))
    assert logits.shape == (3,)
    assert 100_000 < count_parameters(model) < 5_000_000  # well under the 20 MB budget


def test_decode_all_matches_per_action_decode_and_onehot():
    torch.manual_seed(1)
    model = AFPNet(SMALL).eval()
    z = model.encode(torch.rand(4, 10, 32, 32))
    with torch.no_grad():
        table = model.decode_all(z)
        assert table.shape == (4, 12)
        for a in range(12):
            by_index = model.decode(z, torch.full((4,), a))
            onehot = torch.nn.functional.one_hot(torch.full((4,), a), 12).float()
            torch.testing.assert_close(table[:, a], by_index)
            torch.testing.assert_close(model.decode(z, onehot), by_index)
        # the actions really matter: not all columns equal
        assert (table.std(dim=1) > 0).all()


def test_forward_is_decode_of_encode_and_batch_independent_in_eval():
    torch.manual_seed(2)
    model = AFPNet(SMALL).eval()
    x = torch.rand(5, 10, 32, 32)
    a = torch.tensor([0, 1, 6, 7, 11])
    with torch.no_grad():
        full = model(x, a)
        single = torch.stack([model(x[i:i + 1], a[i:i + 1])[0] for i in range(5)])
    torch.testing.assert_close(full, single, rtol=1e-4, atol=1e-5)


def test_position_is_kept_by_flatten():
    """The same blob at two places must give different latents (global pooling would not)."""
    torch.manual_seed(3)
    model = AFPNet(SMALL).eval()
    x = torch.zeros(2, 10, 32, 32)
    x[0, :, 2:6, 2:6] = 1.0
    x[1, :, 22:26, 22:26] = 1.0
    with torch.no_grad():
        z = model.encode(x)
    assert not torch.allclose(z[0], z[1])


def test_gradients_reach_every_parameter():
    torch.manual_seed(4)
    model = AFPNet(SMALL).train()
    loss = model(torch.rand(6, 10, 32, 32), torch.arange(6)).sum()
    loss.backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in model.parameters())


def test_shape_errors():
    model = AFPNet(SMALL)
    with pytest.raises(ValueError, match="images must be"):
        model.encode(torch.rand(2, 10, 64, 64))
    with pytest.raises(ValueError, match="images must be"):
        model.encode(torch.rand(10, 32, 32))
    z = torch.rand(3, SMALL.latent_dim)
    with pytest.raises(ValueError, match="3 latents need 3 actions"):
        model.decode(z, torch.tensor([0, 1]))


def test_config_round_trip_and_validation():
    d = SMALL.to_dict()
    assert isinstance(d["widths"], list) and isinstance(d["grasp_order"], list)
    assert AFPNetConfig.from_dict(d) == SMALL
    with pytest.raises(ValueError, match="unknown config keys"):
        AFPNetConfig.from_dict({**d, "colour": 3})
    with pytest.raises(ValueError, match="multiple of the total stride"):
        AFPNetConfig(image_size=36, widths=(8, 16, 32), blocks=(1, 1, 1))
    with pytest.raises(ValueError, match="same length"):
        AFPNetConfig(widths=(8, 16), blocks=(1,))
    assert AFPNetConfig(stem_pool=False).feature_map_size() == 4


def test_coord_channels_variant():
    torch.manual_seed(5)
    cfg = AFPNetConfig(**{**SMALL.to_dict(), "coord_channels": True,
                          "widths": (8, 16), "blocks": (1, 1)})
    model = AFPNet(cfg).eval()
    assert model.encoder.stem[0].in_channels == 12
    x = torch.zeros(2, 10, 32, 32)  # an empty image still gives position-dependent features
    with torch.no_grad():
        assert model.encode(x).shape == (2, cfg.latent_dim)
    # configs without the key (older checkpoints) load with the default, off
    d = SMALL.to_dict()
    d.pop("coord_channels")
    assert AFPNetConfig.from_dict(d).coord_channels is False


def test_pose_code_joins_the_latent_and_changes_the_answer():
    from dataclasses import replace

    cfg = replace(SMALL, pose_dim=8)
    torch.manual_seed(5)
    model = AFPNet(cfg).eval()
    x = torch.rand(2, 10, 32, 32)
    near = torch.tensor([[0.4, 0.0, 0.05, 0.0], [0.4, 0.0, 0.05, 0.0]])
    far = torch.tensor([[0.4, 0.0, 0.05, 0.0], [0.2, -0.7, 0.45, 1.0]])
    with torch.no_grad():
        a, b = model.encode(x, near), model.encode(x, far)
    assert a.shape == (2, cfg.code_dim) == (2, SMALL.latent_dim + 8)
    assert torch.equal(a[0], b[0]) and not torch.equal(a[1], b[1])
    # turning a box by 180 degrees is no change; by 90 degrees it is
    turned = far.clone()
    turned[:, 3] += math.pi
    with torch.no_grad():
        torch.testing.assert_close(model.encode(x, turned), b)
    with pytest.raises(ValueError, match="box poses"):
        model.encode(x)
    loss = model.train()(x, torch.tensor([0, 7]), far).sum()
    loss.backward()
    assert all(p.grad is not None for p in model.parameters())
    assert AFPNetConfig.from_dict({k: v for k, v in SMALL.to_dict().items()
                                   if k != "pose_dim"}).pose_dim == 0  # older checkpoints
