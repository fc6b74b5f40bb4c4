"""Grow a trained AFP-Net into a deeper one, or one that also takes the hand clearances, that
computes exactly the same function.

Why: a network whose training loss sits at its validation loss is short of capacity rather
than of data (bench/RESULTS.md, "Growing a trained network"). Training a deeper net from scratch
costs hours on a few CPU cores; growing the trained one keeps what it learnt and lets the added
blocks start from the identity ("zero-init residual", Goyal et al. 2017), so the first epoch
starts at the old validation AUC instead of at chance.

How the identity comes about: every added block is a `BasicBlock` with an identity shortcut at
the end of its stage, and its last BatchNorm has weight and bias zero, so it computes
relu(0 + x) = x for x >= 0, which holds for the block's input (it is the output of a ReLU). All
other parameters and BatchNorm statistics are copied.

`add_clearance` gives a net the clearance inputs of `geometry.clearance` the same way: the
head's first layer gets new input columns for them, all zero, so until training moves them
the net ignores the clearances and gives the old logits exactly.

`revive` gives back to training what Adam with (coupled) weight decay took from it. A weight
whose loss gradient is zero gets only the decay term as its gradient, which Adam normalises,
so it shrinks by about the learning rate per step and reaches zero within a few hundred
steps; a block whose last BatchNorm starts at zero (as `grow` starts it) has zero loss
gradient on both of its convolutions, and they die before that BatchNorm can grow. In the
packaged default weights the blocks grown into stages 2-4 are dead that way (their weights
about 1e-28), and so are most output channels of the first convolution of the others.
`revive` re-initialises what is dead (`learn.numpy_net.DEAD`, on the batch-norm-folded
weights): a dead block gets fresh convolutions and a last BatchNorm weight of
`REVIVED_GAIN` (its bias, which is all the block still adds, is kept); a dead output channel
of a first convolution whose bias is <= 0 (its ReLU gives 0, so the second convolution's
rows for it have died too) gets fresh weights. The revived net computes nearly what the old
one did (a dead channel's new output meets weights of about 1e-28; a dead block's new branch
enters at `REVIVED_GAIN`); train it with `TrainOptions.decoupled_decay`, or it dies again.
"""

from __future__ import annotations

import copy
import math
from dataclasses import replace

import torch
from torch import nn

from learn.config import AFPNetConfig
from learn.model import AFPNet, BasicBlock
from learn.numpy_net import DEAD

REVIVED_GAIN = 0.01
"""The last BatchNorm weight a revived block starts with: small beside the identity path, large
enough that its convolutions get a gradient from the first step."""


def block_index(blocks: tuple[int, ...], stage: int, j: int) -> int:
    """Position in `ImageEncoder.stages` of the j-th block of `stage`."""
    return sum(blocks[:stage]) + j


def grown_config(config: AFPNetConfig, blocks: tuple[int, ...]) -> AFPNetConfig:
    """`config` with `blocks` per stage; every stage must keep at least its old count."""
    blocks = tuple(int(b) for b in blocks)
    if len(blocks) != len(config.blocks):
        raise ValueError(f"the model has {len(config.blocks)} stages "
                         f"({','.join(map(str, config.blocks))} blocks), got {len(blocks)}")
    if any(new < old for new, old in zip(blocks, config.blocks, strict=True)):
        raise ValueError(f"a stage can only gain blocks: "
                         f"{','.join(map(str, config.blocks))} -> {','.join(map(str, blocks))}")
    return replace(config, blocks=blocks)


def grow(model: AFPNet, blocks: tuple[int, ...]) -> AFPNet:
    """A new AFPNet with `blocks` per stage whose outputs equal `model`'s (train and eval mode
    alike, up to float rounding); `model` is left unchanged."""
    old_cfg = model.config
    new_cfg = grown_config(old_cfg, blocks)
    new = AFPNet(new_cfg)
    # everything outside the ResNet stages has the same names and shapes in both nets
    outside = {k: v for k, v in model.state_dict().items() if not k.startswith("encoder.stages.")}
    missing, unexpected = new.load_state_dict(outside, strict=False)
    assert not unexpected and all(k.startswith("encoder.stages.") for k in missing)
    for stage, n_old in enumerate(old_cfg.blocks):
        for j in range(n_old):
            src = model.encoder.stages[block_index(old_cfg.blocks, stage, j)]
            new.encoder.stages[block_index(new_cfg.blocks, stage, j)].load_state_dict(
                src.state_dict())
    with torch.no_grad():
        for stage, (n_old, n_new) in enumerate(zip(old_cfg.blocks, new_cfg.blocks, strict=False)):
            for j in range(n_old, n_new):
                block = new.encoder.stages[block_index(new_cfg.blocks, stage, j)]
                block.bn2.weight.zero_()
                block.bn2.bias.zero_()
    new.train(model.training)
    return new


def add_clearance(model: AFPNet, clearance_dim: int) -> AFPNet:
    """A new AFPNet that takes the hand clearances (`clearance_dim` > 0) and computes what
    `model` (which takes none) does; `model` is left unchanged."""
    old_cfg = model.config
    if old_cfg.clearance_dim > 0:
        raise ValueError(f"the model already takes hand clearances (clearance_dim "
                         f"{old_cfg.clearance_dim})")
    if clearance_dim <= 0:
        raise ValueError(f"clearance_dim must be positive, got {clearance_dim}")
    if old_cfg.head != "action":
        raise ValueError(f"clearances can be added to the action head only, not to a "
                         f"{old_cfg.head!r} head (fit one on the grown model with train-head)")
    new = AFPNet(replace(old_cfg, clearance_dim=clearance_dim))
    old_state = model.state_dict()
    first = _first_linear(new)
    key = f"head.{first}.weight"
    missing, unexpected = new.load_state_dict(
        {k: v for k, v in old_state.items() if k != key}, strict=False)
    assert not unexpected and all(k == key or k.startswith("clearance_encoder.")
                                  for k in missing)
    old_w = old_state[key]
    code = old_cfg.code_dim
    added = new.config.code_dim - code   # the clearance code and the scaled clearances
    with torch.no_grad():
        w = new.head[first].weight
        w.zero_()
        w[:, :code] = old_w[:, :code]                                  # latent and pose code
        w[:, code + added:code + added + old_cfg.action_dim] = old_w[:, code:]  # action code
        # the columns of the clearances and of the action's own grasp's four stay zero
    new.train(model.training)
    return new


def _first_linear(model: AFPNet) -> int:
    return next(i for i, m in enumerate(model.head) if isinstance(m, torch.nn.Linear))


def _folded(conv: nn.Conv2d, bn: nn.BatchNorm2d) -> torch.Tensor:
    """(C_out, C_in, k, k): the convolution's weight times its BatchNorm's eval-mode scale."""
    scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
    return conv.weight * scale[:, None, None, None]


def _dead_channels(conv: nn.Conv2d, bn: nn.BatchNorm2d) -> torch.Tensor:
    """(C_out,) bool: output channels whose folded weights are all dead."""
    return _folded(conv, bn).abs().flatten(1).amax(1) <= DEAD


def _folded_bias(bn: nn.BatchNorm2d) -> torch.Tensor:
    """(C,): the BatchNorm's eval-mode output for a zero input, bias - mean * scale."""
    return bn.bias - bn.running_mean * bn.weight / torch.sqrt(bn.running_var + bn.eps)


def _all(conv: nn.Conv2d) -> torch.Tensor:
    """(C_out,) True: every output channel of `conv`."""
    return torch.ones(conv.out_channels, dtype=torch.bool)


def _fresh(conv: nn.Conv2d, bn: nn.BatchNorm2d, channels: torch.Tensor,
           generator: torch.Generator) -> None:
    """Re-initialise output `channels` of `conv` (He-normal, as for a ReLU) and of its
    BatchNorm (weight 1, bias 0, running mean 0, running variance 1)."""
    fan_in = conv.weight[0].numel()
    idx = torch.nonzero(channels).flatten()
    w = torch.randn((len(idx), *conv.weight.shape[1:]), generator=generator)
    conv.weight[idx] = w * math.sqrt(2.0 / fan_in)
    bn.weight[idx] = 1.0
    bn.bias[idx] = 0.0
    bn.running_mean[idx] = 0.0
    bn.running_var[idx] = 1.0


def revive(model: AFPNet, seed: int = 0) -> tuple[AFPNet, dict]:
    """A copy of `model` with its dead blocks and dead first-convolution channels
    re-initialised (module docstring), and what was revived: {"blocks": [stage indices],
    "channels": {stage index: count}}. `model` is left unchanged."""
    new = copy.deepcopy(model)
    gen = torch.Generator().manual_seed(seed)
    report: dict = {"blocks": [], "channels": {}}
    with torch.no_grad():
        for i, block in enumerate(new.encoder.stages):
            assert isinstance(block, BasicBlock)
            if bool(_dead_channels(block.conv2, block.bn2).all()):
                bias = _folded_bias(block.bn2)  # all that the dead block adds; it stays
                _fresh(block.conv1, block.bn1, _all(block.conv1), gen)
                _fresh(block.conv2, block.bn2, _all(block.conv2), gen)
                block.bn2.weight.fill_(REVIVED_GAIN)
                block.bn2.bias.copy_(bias)
                report["blocks"].append(i)
                continue
            dead = _dead_channels(block.conv1, block.bn1) & (_folded_bias(block.bn1) <= 0)
            if bool(dead.any()):
                _fresh(block.conv1, block.bn1, dead, gen)
                report["channels"][i] = int(dead.sum())
    new.train(model.training)
    return new, report
