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
"""

from __future__ import annotations

from dataclasses import replace

import torch

from learn.config import AFPNetConfig
from learn.model import AFPNet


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
