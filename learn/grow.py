"""Grow a trained AFP-Net into a deeper one that computes exactly the same function.

Why: on the 10000-scene set the default network's training loss sat at its validation loss
(0.32 against 0.34), so it was short of capacity rather than of data. Training a deeper net from
scratch costs hours on 2 cores; growing the trained one keeps what it learnt and lets the added
blocks start from the identity ("zero-init residual", Goyal et al. 2017), so the first epoch
starts at the old validation AUC instead of at chance.

How the identity comes about: every added block is a `BasicBlock` with an identity shortcut at
the end of its stage, and its last BatchNorm has weight and bias zero, so it computes
relu(0 + x) = x for x >= 0, which holds for the block's input (it is the output of a ReLU). All
other parameters and BatchNorm statistics are copied.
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
    if any(new < old for new, old in zip(blocks, config.blocks)):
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
        for stage, (n_old, n_new) in enumerate(zip(old_cfg.blocks, new_cfg.blocks)):
            for j in range(n_old, n_new):
                block = new.encoder.stages[block_index(new_cfg.blocks, stage, j)]
                block.bn2.weight.zero_()
                block.bn2.bias.zero_()
    new.train(model.training)
    return new
