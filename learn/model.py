"""AFP-Net: the action-feasibility classifier (plain torch, no torchvision).

Image encoder: a small ResNet (BasicBlocks) with a 10-channel stride-2 stem, then *flatten* and
FC+ReLU to a latent vector. Action encoder: FC+ReLU on the 12-dim one-hot. The two are
concatenated and an MLP with dropout gives one logit (sigmoid outside the network).

Defaults (`AFPNetConfig` says why): widths
(16, 32, 64, 128), one BasicBlock per stage, a 5x5 stride-2 stem followed by ResNet's 3x3/2
max-pool, so a 64x64 input ends as a 2x2x128 map; latent 256, action 32, MLP (256, 64).

Why flatten and not global average pooling: the encoding is a set of orthographic views of a
fixed workspace, so *where* something is in the image is exactly what decides reachability (how
far the box is from the robot, whether a plate hangs above it). Global pooling throws the
position away (convolutions are translation-equivariant); flattening the last feature map keeps
it, at the cost of a larger first FC layer (2x2x128 = 512 inputs at the defaults, negligible).

The network is split into `encode(images) -> latent` and `decode(latent, actions) -> logits` so
the latent of one (scene configuration, box, pose) is computed once and reused for all 12
actions and for every later query; `decode_all` scores all 12 actions for a batch of latents.

With `AFPNetConfig.head = "grasp_types"` (issue 17's grasp-type head, after AGFP-Net) there is no
action encoder: one MLP pass on the latent (and whether each hand clearance is free) gives the
12 logits of a (box, pose), every grasp type of a pick and of a place, each plus a linear term
of its own grasp type's four clearances and flags (`own_weight`, which plays the part of the
action head's own-clearance input). `learn.head_training` fits it on a trained network's
frozen encoder.
"""

from __future__ import annotations

import torch
from torch import nn

from learn.config import CLEARANCE_PER_GRASP, N_CLEARANCE, AFPNetConfig

CLEARANCE_SCALE = 10.0
"""Clearances enter the network in decimetres (-0.5 .. 1), near the scale of the other inputs."""


class BasicBlock(nn.Module):
    """Two 3x3 conv-BN layers with an identity (or 1x1 projection) shortcut, as in ResNet-18."""

    def __init__(self, c_in: int, c_out: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(c_in, c_out, 3, stride=stride, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(c_out)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, stride=1, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(c_out)
        self.shortcut: nn.Module = nn.Identity()
        if stride != 1 or c_in != c_out:
            self.shortcut = nn.Sequential(
                nn.Conv2d(c_in, c_out, 1, stride=stride, bias=False), nn.BatchNorm2d(c_out)
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = torch.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return torch.relu(y + self.shortcut(x))


class ImageEncoder(nn.Module):
    """ResNet trunk -> flatten -> FC+ReLU."""

    def __init__(self, cfg: AFPNetConfig) -> None:
        super().__init__()
        k = cfg.stem_kernel
        self.coord_channels = cfg.coord_channels
        c_in = cfg.in_channels + (2 if cfg.coord_channels else 0)
        stem: list[nn.Module] = [
            nn.Conv2d(c_in, cfg.stem_width, k, stride=2, padding=k // 2, bias=False),
            nn.BatchNorm2d(cfg.stem_width),
            nn.ReLU(inplace=True),
        ]
        if cfg.stem_pool:
            stem.append(nn.MaxPool2d(3, stride=2, padding=1))
        self.stem = nn.Sequential(*stem)
        stages: list[nn.Module] = []
        c = cfg.stem_width
        for i, (width, n) in enumerate(zip(cfg.widths, cfg.blocks, strict=False)):
            for j in range(n):
                stages.append(BasicBlock(c, width, stride=2 if (i > 0 and j == 0) else 1))
                c = width
        self.stages = nn.Sequential(*stages)
        side = cfg.feature_map_size()
        self.fc = nn.Linear(c * side * side, cfg.latent_dim)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        if self.coord_channels:
            images = torch.cat([images, _coords(images)], dim=1)
        x = self.stages(self.stem(images))
        return torch.relu(self.fc(torch.flatten(x, 1)))


def _coords(images: torch.Tensor) -> torch.Tensor:
    """(B, 2, H, W): row and column coordinates in [-1, 1] (CoordConv, Liu et al. 2018), so
    the first convolutions know where in the workspace they are looking."""
    b, _, h, w = images.shape
    rows = torch.linspace(-1.0, 1.0, h, device=images.device, dtype=images.dtype)
    cols = torch.linspace(-1.0, 1.0, w, device=images.device, dtype=images.dtype)
    grid = torch.stack(torch.meshgrid(rows, cols, indexing="ij"))
    return grid.unsqueeze(0).expand(b, -1, -1, -1)


N_POSE_FEATURES = 10


def pose_features(poses: torch.Tensor) -> torch.Tensor:
    """(B, 4) box poses (x, y, z, yaw) -> (B, 10): x, y, z, the distance r from the base axis,
    the bearing (cos, sin), and yaw as cos/sin of 2 yaw and 4 yaw (a box turned by 180 degrees
    is the same box; by 90 degrees, the same with its sides swapped)."""
    x, y, z, yaw = poses.unbind(1)
    r = torch.hypot(x, y)
    bearing = torch.atan2(y, x)
    return torch.stack([x, y, z, r, torch.cos(bearing), torch.sin(bearing), torch.cos(2 * yaw),
                        torch.sin(2 * yaw), torch.cos(4 * yaw), torch.sin(4 * yaw)], dim=1)


class AFPNet(nn.Module):
    """The classifier; `forward(images, actions)` is `decode(encode(images), actions)`.

    With `pose_dim > 0` (an extension of the paper), `encode` also takes the box poses shown in
    the masks: the views are 3.1 cm a pixel, but reachability turns on the exact position and
    yaw, which the scene model knows anyway. The pose code joins the latent, so `decode` and
    the latent cache of the predictor (keyed by scene, box and pose) are unchanged.

    With `clearance_dim > 0` (a further extension), `encode` also takes the 24 hand clearances
    of `geometry.clearance` (how far the fingers, palm and wrist of each grasp type's nominal
    grasp are from anything): an FC code of them and the scaled clearances themselves join the
    latent, and `decode` hands the head the four of the action's grasp type. They depend on
    (scene, box, pose) only, like the images, so the cache key stays the same.
    """

    def __init__(self, cfg: AFPNetConfig | None = None) -> None:
        super().__init__()
        self.config = cfg or AFPNetConfig()
        c = self.config
        self.encoder = ImageEncoder(c)
        self.pose_encoder = (nn.Sequential(nn.Linear(N_POSE_FEATURES, c.pose_dim), nn.ReLU())
                             if c.pose_dim > 0 else None)
        self.clearance_encoder = (nn.Sequential(nn.Linear(N_CLEARANCE, c.clearance_dim),
                                                nn.ReLU()) if c.clearance_dim > 0 else None)
        layers: list[nn.Module] = []
        self.action_encoder: nn.Module | None = None
        self.own_weight: nn.Parameter | None = None
        width, n_out = c.head_widths  # what `decode` and `decode_all` hand the MLP
        if c.head == "action":
            self.action_encoder = nn.Sequential(nn.Linear(c.n_actions, c.action_dim), nn.ReLU())
        elif c.clearance_dim > 0:
            # per action, a linear term of its own grasp type's 4 clearances and flags
            self.own_weight = nn.Parameter(torch.zeros(c.n_actions, 2 * CLEARANCE_PER_GRASP))
        for h in c.hidden_dims:
            layers += [nn.Dropout(c.dropout), nn.Linear(width, h), nn.ReLU()]
            width = h
        layers += [nn.Dropout(c.dropout), nn.Linear(width, n_out)]
        self.head = nn.Sequential(*layers)

    def encode(self, images: torch.Tensor, poses: torch.Tensor | None = None,
               clearance: torch.Tensor | None = None) -> torch.Tensor:
        """(B, C, H, W) float images in [0, 1] (and, with `pose_dim`, the (B, 4) box poses
        x, y, z, yaw of their masks; with `clearance_dim`, their (B, 24) hand clearances of
        `geometry.clearance.hand_clearance` in metres) -> (B, code_dim) latents."""
        c = self.config
        expected = (c.in_channels, c.image_size, c.image_size)
        if images.dim() != 4 or tuple(images.shape[1:]) != expected:
            raise ValueError(f"images must be (B, {expected}), got {tuple(images.shape)}")
        parts = [self.encoder(images)]
        b, dtype = images.shape[0], parts[0].dtype
        if self.pose_encoder is not None:
            if poses is None or tuple(poses.shape) != (b, 4):
                got = None if poses is None else tuple(poses.shape)
                raise ValueError(f"this model needs the ({b}, 4) box poses, got {got}")
            parts.append(self.pose_encoder(pose_features(poses.to(dtype))))
        if self.clearance_encoder is not None:
            if clearance is None or tuple(clearance.shape) != (b, N_CLEARANCE):
                got = None if clearance is None else tuple(clearance.shape)
                raise ValueError(f"this model needs the ({b}, {N_CLEARANCE}) hand clearances, "
                                 f"got {got}")
            scaled = clearance.to(dtype) * CLEARANCE_SCALE
            parts += [self.clearance_encoder(scaled), scaled]
        return parts[0] if len(parts) == 1 else torch.cat(parts, dim=1)

    def decode(self, latent: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """B latents and B actions -> B logits.

        `actions` is either a (B,) integer tensor of action indices (0..11, `action_index` order)
        or a (B, 12) float one-hot.
        """
        if self.config.head == "grasp_types":
            index = actions.long() if actions.dim() == 1 else actions.argmax(1)
            if index.shape != (latent.shape[0],):
                raise ValueError(f"{latent.shape[0]} latents need {latent.shape[0]} actions, "
                                 f"got {tuple(actions.shape)}")
            return self.decode_all(latent).gather(1, index[:, None]).squeeze(1)
        assert self.action_encoder is not None
        if actions.dim() == 1:
            onehot = nn.functional.one_hot(actions.long(), self.config.n_actions).to(latent.dtype)
        else:
            onehot = actions.to(latent.dtype)
        if onehot.shape != (latent.shape[0], self.config.n_actions):
            raise ValueError(
                f"{latent.shape[0]} latents need {latent.shape[0]} actions, got "
                f"{tuple(actions.shape)}"
            )
        parts = [latent, self.action_encoder(onehot)]
        if self.clearance_encoder is not None:
            # the four clearances of the action's own grasp type, and whether each is free:
            # the head need not learn to pick them out of all 24
            grasp = onehot.argmax(1) % len(self.config.grasp_order)
            raw = latent[:, -N_CLEARANCE:].view(latent.shape[0], -1, CLEARANCE_PER_GRASP)
            own = raw[torch.arange(latent.shape[0], device=latent.device), grasp]
            parts += [own, (own > 0).to(latent.dtype)]
        return self.head(torch.cat(parts, dim=1)).squeeze(1)

    def decode_all(self, latent: torch.Tensor) -> torch.Tensor:
        """(B, latent_dim) -> (B, 12) logits, all actions for every latent in one decoder pass
        (with the "action" head, one batch of B * 12 rows)."""
        b, n = latent.shape[0], self.config.n_actions
        if self.config.head == "grasp_types":
            if self.clearance_encoder is None:
                return self.head(latent)
            raw = latent[:, -N_CLEARANCE:]
            free = (raw > 0).to(latent.dtype)
            logits = self.head(torch.cat([latent, free], dim=1))
            assert self.own_weight is not None
            g = len(self.config.grasp_order)
            own = torch.cat([raw.view(b, g, -1), free.view(b, g, -1)], dim=2)  # (B, 6, 8)
            own = own.repeat(1, n // g, 1)  # action k * 6 + j has grasp type j
            return logits + (own * self.own_weight).sum(2)
        actions = torch.arange(n, device=latent.device).repeat(b)
        return self.decode(latent.repeat_interleave(n, dim=0), actions).view(b, n)

    def forward(self, images: torch.Tensor, actions: torch.Tensor,
                poses: torch.Tensor | None = None,
                clearance: torch.Tensor | None = None) -> torch.Tensor:
        return self.decode(self.encode(images, poses, clearance), actions)


def count_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
