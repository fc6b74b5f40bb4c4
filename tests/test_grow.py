"""learn.grow: a trained AFP-Net grown deeper computes exactly what it did, then trains on;
`afp-pddl train --init-from` starts a new run from a model, grown or not."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_train import (  # noqa: F401  (fixtures: one thread for every test; real datasets)
    LEARN,
    one_thread,
    rule_datasets,
    synthetic,
)

from learn import checkpoint
from learn.grow import grow, grown_config
from learn.model import AFPNet, AFPNetConfig
from learn.train import TrainOptions, predict_logits, split_by_scene, train


def _trained_looking(cfg: AFPNetConfig, seed: int = 0) -> AFPNet:
    """A network with non-trivial BatchNorm statistics and affine parameters, as after training
    (fresh BatchNorms are the identity, which would hide a wrong copy)."""
    torch.manual_seed(seed)
    net = AFPNet(cfg)
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
                m.running_mean.uniform_(-0.1, 0.1)
                m.running_var.uniform_(0.5, 2.0)
    return net


def _inputs(cfg: AFPNetConfig, n: int = 12):
    g = torch.Generator().manual_seed(1)
    x = torch.rand(n, cfg.in_channels, cfg.image_size, cfg.image_size, generator=g)
    p = torch.rand(n, 4, generator=g)
    a = torch.randint(0, cfg.n_actions, (n,), generator=g)
    return x, a, p


@pytest.mark.parametrize("blocks", [(2, 2, 2, 2), (1, 3, 1, 2)])
def test_grown_network_computes_the_same_function(blocks):
    cfg = AFPNetConfig(image_size=32, pose_dim=8)
    net = _trained_looking(cfg)
    before = {k: v.clone() for k, v in net.state_dict().items()}
    big = grow(net, blocks)
    for k, v in net.state_dict().items():  # the source network is untouched
        assert torch.equal(v, before[k]), k
    assert big.config.blocks == blocks and len(big.encoder.stages) == sum(blocks)
    assert sum(p.numel() for p in big.parameters()) > sum(p.numel() for p in net.parameters())
    x, a, p = _inputs(cfg)
    for mode in ("eval", "train"):
        net.train(mode == "train")
        big.train(mode == "train")
        torch.manual_seed(5)
        want = net(x, a, p)
        torch.manual_seed(5)  # the same dropout masks
        got = big(x, a, p)
        torch.testing.assert_close(got, want, rtol=0, atol=1e-6)


def test_added_blocks_learn():
    """The identity start is not a dead end: one optimiser step makes the new blocks matter."""
    cfg = AFPNetConfig(image_size=32)
    big = grow(_trained_looking(cfg), (1, 2, 1, 1))
    new_block = big.encoder.stages[2]
    opt = torch.optim.Adam(big.parameters(), lr=1e-2)
    x, a, _ = _inputs(cfg, 32)
    y = (torch.arange(32) % 2).float()
    for _ in range(3):
        loss = torch.nn.functional.binary_cross_entropy_with_logits(big(x, a), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert new_block.bn2.weight.abs().max() > 0
    assert new_block.conv1.weight.grad.abs().max() > 0


@pytest.mark.parametrize("blocks, message", [((2, 2, 2), "4 stages"),
                                             ((0, 1, 1, 1), "only gain")])
def test_grown_config_refuses_what_is_not_a_deepening(blocks, message):
    with pytest.raises(ValueError, match=message):
        grown_config(AFPNetConfig(), blocks)


def test_training_a_grown_network_starts_where_the_small_one_ended(tmp_path):
    data = synthetic(40)
    tr, va = split_by_scene(data, 0.25, seed=0)
    opts = TrainOptions(epochs=2, patience=5, seed=0, progress=False, threads=1,
                        batch_size=32, lr=2e-3)
    small = train(tr, va, tmp_path / "small.pt", LEARN, opts)
    net, _ = checkpoint.load(small.best_path)
    big = grow(net, (2, 2))
    np.testing.assert_allclose(predict_logits(big, va), predict_logits(net, va), atol=1e-5)
    res = train(tr, va, tmp_path / "big.pt", None, TrainOptions(
        epochs=1, seed=0, progress=False, threads=1, batch_size=32, lr=1e-4), initial=big)
    grown, _ = checkpoint.load(res.best_path)
    assert grown.config.blocks == (2, 2)
    # a small learning rate from the grown start stays near the small net's validation AUC
    assert res.history[0].val_auc > small.best_auc - 0.05
    with pytest.raises(Exception, match="not both"):
        train(tr, va, tmp_path / "x.pt", None, opts, resume=small.last_path, initial=big)


def test_cli_init_from_grows_and_records_it(rule_datasets, tmp_path, capsys):  # noqa: F811
    from afp_pddl.cli.main import main

    small = ["--widths", "8,16", "--stem-width", "8", "--latent-dim", "32", "--hidden", "32",
             "--threads", "1", "--no-progress", "--batch-size", "32", "--epochs", "1"]
    data = ["--data", str(rule_datasets / "train"), "--val", str(rule_datasets / "val")]
    first = tmp_path / "first.pt"
    assert main(["train", *data, "--out", str(first), "--blocks", "1,1", *small]) == 0
    capsys.readouterr()
    grown = tmp_path / "grown.pt"
    rc = main(["train", *data, "--out", str(grown), "--init-from", str(first),
               "--blocks", "2,3", "--lr", "1e-4", *small])
    err = capsys.readouterr().err
    assert rc == 0, err
    net, meta = checkpoint.load(grown)
    assert net.config.blocks == (2, 3) and net.config.widths == (8, 16)
    assert meta["init_from"] == {"path": str(first), "blocks": [1, 1]}
    # a resumed run still says where its network came from
    rest = small[:-2]  # without "--epochs 1"
    assert main(["train", *data, "--out", str(grown), "--resume",
                 str(tmp_path / "grown.last.pt"), "--epochs", "2", *rest]) == 0
    net, meta = checkpoint.load(grown)
    assert len(meta["history"]) == 2 and net.config.blocks == (2, 3)
    assert meta["init_from"] == {"path": str(first), "blocks": [1, 1]}
    # without --blocks the checkpoint's shape is kept (here: fine-tuning the grown model)
    again = tmp_path / "again.pt"
    assert main(["train", *data, "--out", str(again), "--init-from", str(grown), *small]) == 0
    assert checkpoint.load(again)[0].config.blocks == (2, 3)
    capsys.readouterr()
    for extra, words in ((["--blocks", "1,1"], "only gain"), (["--blocks", "2"], "2 stages"),
                         (["--resume", str(tmp_path / "first.last.pt")], "--init-from")):
        rc = main(["train", *data, "--out", str(tmp_path / "bad.pt"), "--init-from",
                   str(grown), *extra, *small])
        err = capsys.readouterr().err
        assert rc == 2 and words in err, err
    assert not (tmp_path / "bad.pt").exists()


def _clearances(n: int = 12) -> torch.Tensor:
    g = torch.Generator().manual_seed(2)
    return torch.rand(n, 24, generator=g) * 0.15 - 0.05


def test_a_model_given_the_hand_clearances_computes_what_it_did_then_learns_from_them():
    from learn.grow import add_clearance

    cfg = AFPNetConfig(image_size=32, pose_dim=8)
    net = _trained_looking(cfg).eval()
    wider = add_clearance(net, 16).eval()
    assert wider.config.clearance_dim == 16 and net.config.clearance_dim == 0
    x, a, p = _inputs(cfg)
    c = _clearances()
    torch.testing.assert_close(wider(x, a, p, c), net(x, a, p), rtol=0, atol=1e-6)
    torch.testing.assert_close(wider(x, a, p, -c), net(x, a, p), rtol=0, atol=1e-6)
    # labels that only the clearances explain: a few steps make the network use them
    wider.train()
    opt = torch.optim.Adam(wider.parameters(), lr=1e-2)
    own = c.view(-1, 6, 4)[torch.arange(len(a)), a % 6]
    y = (own[:, 0] > 0.025).float()
    for _ in range(40):
        loss = torch.nn.functional.binary_cross_entropy_with_logits(wider(x, a, p, c), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    wider.eval()
    assert not torch.allclose(wider(x, a, p, c), wider(x, a, p, -c))
    with pytest.raises(ValueError, match="already"):
        add_clearance(wider, 16)
    with pytest.raises(ValueError, match="hand clearances"):
        wider.encode(x, p)


def test_cli_init_from_adds_the_clearances(rule_datasets, tmp_path, capsys):  # noqa: F811
    from afp_pddl.cli.main import main
    from learn.predictor import AfpPredictor

    small = ["--widths", "8,16", "--stem-width", "8", "--latent-dim", "32", "--hidden", "32",
             "--threads", "1", "--no-progress", "--batch-size", "32", "--epochs", "1",
             "--blocks", "1,1"]
    data = ["--data", str(rule_datasets / "train"), "--val", str(rule_datasets / "val")]
    first, second = tmp_path / "first.pt", tmp_path / "second.pt"
    assert main(["train", *data, "--out", str(first), *small]) == 0
    rc = main(["train", *data, "--out", str(second), "--init-from", str(first),
               "--clearance-dim", "8", "--lr", "1e-4", *small])
    err = capsys.readouterr().err
    assert rc == 0, err
    net, _ = checkpoint.load(second)
    assert net.config.clearance_dim == 8
    # and the planner's predictor feeds them: cached and uncached agree
    from learn.scene_sampler import sample_scene
    scene = sample_scene(5, 2)
    box = scene.boxes[0].name
    q = [(box, scene.placements[box], "pick", g) for g in ("top_x", "front", "left")]
    got = AfpPredictor(second, cache_size=8).predict(scene, q)
    assert np.array_equal(got, AfpPredictor(second, cache_size=0).predict(scene, q))
    assert main(["train", *data, "--out", str(tmp_path / "x.pt"), "--clearance-dim", "-1",
                 *small]) == 2
    assert "--clearance-dim" in capsys.readouterr().err


def _dead_looking(cfg: AFPNetConfig) -> AFPNet:
    """A grown network as Adam with coupled weight decay leaves it: the added block's weights
    at ~1e-30 and its first BatchNorm's variance at 0, and in another block three first-
    convolution channels with no weight and a negative bias."""
    net = grow(_trained_looking(cfg), (1, 2, 1, 1))
    with torch.no_grad():
        dead = net.encoder.stages[2]
        for p in (dead.conv1.weight, dead.conv2.weight, dead.bn1.weight, dead.bn2.weight):
            p.mul_(1e-30)
        dead.bn1.running_var.zero_()
        dead.bn2.bias.uniform_(0.0, 0.05)
        part = net.encoder.stages[3]
        part.conv1.weight[:3].mul_(1e-30)
        part.bn1.bias[:3] = -0.5
    return net


def test_revive_reinitialises_the_dead_parts_and_keeps_the_function():
    from learn.grow import REVIVED_GAIN, revive

    cfg = AFPNetConfig(image_size=32)
    net = _dead_looking(cfg).eval()
    before = {k: v.clone() for k, v in net.state_dict().items()}
    new, report = revive(net, seed=0)
    assert report == {"blocks": [2], "channels": {3: 3}}
    assert all(torch.equal(v, net.state_dict()[k]) for k, v in before.items())  # not touched
    block, part = new.encoder.stages[2], new.encoder.stages[3]
    assert block.conv1.weight.abs().min() > 0 and block.conv2.weight.abs().max() > 0.01
    assert torch.all(block.bn2.weight == REVIVED_GAIN)
    assert torch.equal(block.bn2.bias, net.encoder.stages[2].bn2.bias)
    assert part.conv1.weight[:3].abs().max() > 0.01
    assert torch.equal(part.conv1.weight[3:], net.encoder.stages[3].conv1.weight[3:])
    same = [k for k in before if not k.startswith(("encoder.stages.2.", "encoder.stages.3."))]
    assert all(torch.equal(new.state_dict()[k], before[k]) for k in same)
    x, a, p = _inputs(cfg, 16)
    with torch.no_grad():
        want, got = net(x, a), new.eval()(x, a)
    assert (got - want).abs().max() < 0.1 * want.abs().mean()
    # and the revived convolutions learn: one AdamW step moves them
    new.train()
    opt = torch.optim.AdamW(new.parameters(), lr=1e-3, weight_decay=1e-4)
    w0 = block.conv1.weight.clone()
    loss = torch.nn.functional.binary_cross_entropy_with_logits(new(x, a),
                                                                (torch.arange(16) % 2).float())
    loss.backward()
    opt.step()
    assert block.conv1.weight.grad.abs().max() > 0
    assert not torch.equal(block.conv1.weight, w0)


def test_cli_revive_records_what_it_revived(rule_datasets, tmp_path, capsys):  # noqa: F811
    from afp_pddl.cli.main import main

    small = ["--widths", "8,16", "--stem-width", "8", "--latent-dim", "32", "--hidden", "32",
             "--threads", "1", "--no-progress", "--batch-size", "32", "--epochs", "1"]
    data = ["--data", str(rule_datasets / "train"), "--val", str(rule_datasets / "val")]
    cfg = AFPNetConfig(image_size=rule_datasets_image_size(rule_datasets), widths=(8, 16),
                       stem_width=8, latent_dim=32, hidden_dims=(32,), blocks=(1, 1))
    net = grow(_trained_looking(cfg), (1, 2))
    with torch.no_grad():
        dead = net.encoder.stages[2]
        for p in (dead.conv1.weight, dead.conv2.weight, dead.bn2.weight):
            p.mul_(1e-30)
    start = checkpoint.save(net, tmp_path / "start.pt")
    out = tmp_path / "revived.pt"
    rc = main(["train", *data, "--out", str(out), "--init-from", str(start), "--revive",
               "--decoupled-decay", "--lr", "1e-4", *small])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "revived blocks [2]" in err
    _, meta = checkpoint.load(out)
    assert meta["init_from"]["revived"] == {"blocks": [2], "channels": {}}
    assert meta["options"]["decoupled_decay"] is True
    rc = main(["train", *data, "--out", str(tmp_path / "bad.pt"), "--revive", *small])
    err = capsys.readouterr().err
    assert rc == 2 and "--revive" in err and "--init-from" in err, err
    assert not (tmp_path / "bad.pt").exists()


def rule_datasets_image_size(root) -> int:
    """The image size of the `rule_datasets` fixture's data."""
    from learn import dataset

    return int(dataset.load(root / "train").images.shape[-1])
