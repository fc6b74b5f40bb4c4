"""AFP-Net inference in numpy: the same function as `learn.model.AFPNet` in eval mode, without
torch.

Why: `import torch` alone takes 3-4 s on a 2-core machine, more than a planner's whole search
on a small problem, and the network is small (a 64x64 input, a ResNet of 16-128 channels). In
numpy each convolution is one matrix product over image patches (im2col), in NHWC layout, with
every batch norm folded into the convolution before it (eval mode: a per-channel scale and
shift). The outputs agree with torch's to float32 rounding (a test compares them on the
packaged weights).

`NumpyAFPNet.from_state(config, state)` takes the `AFPNetConfig` and the state dict as numpy
arrays (`learn.weights_reader.read_arrays` reads a checkpoint into them without torch).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from learn.config import CLEARANCE_PER_GRASP, N_CLEARANCE, AFPNetConfig

CLEARANCE_SCALE = 10.0
"""As `learn.model.CLEARANCE_SCALE` (clearances enter the network in decimetres)."""

N_POSE_FEATURES = 10
"""As `learn.model.N_POSE_FEATURES`: what `pose_features` gives per pose."""

BN_EPS = 1e-5
"""torch's BatchNorm2d default epsilon, which AFP-Net uses."""

Array = np.ndarray


@dataclass(frozen=True)
class Conv:
    """A convolution with its batch norm folded in: weights (k*k*C_in, C_out) in the patch
    order of `_patches`, a bias (C_out,), the kernel size, stride and padding."""

    weight: Array
    bias: Array
    k: int
    stride: int
    pad: int

    def __call__(self, x: Array) -> Array:
        """(B, H, W, C_in) -> (B, H', W', C_out)."""
        cols = _patches(x, self.k, self.stride, self.pad)
        b, h, w, _ = cols.shape
        y = cols.reshape(b * h * w, -1) @ self.weight
        y += self.bias
        return y.reshape(b, h, w, -1)


@dataclass(frozen=True)
class Dense:
    """A linear layer: y = x @ weight + bias, weight stored (in, out)."""

    weight: Array
    bias: Array

    def __call__(self, x: Array) -> Array:
        return x @ self.weight + self.bias


@dataclass(frozen=True)
class Block:
    """A BasicBlock: two folded convolutions and a shortcut (None: the identity)."""

    conv1: Conv
    conv2: Conv
    shortcut: Conv | None

    def __call__(self, x: Array) -> Array:
        y = _relu(self.conv1(x))
        y = self.conv2(y)
        y += x if self.shortcut is None else self.shortcut(x)
        return _relu(y)


@dataclass(frozen=True)
class ShiftBlock:
    """A BasicBlock whose second convolution has no weight left (`simplified`): it adds that
    convolution's bias to the shortcut, relu(shortcut(x) + bias), whatever its first
    convolution computes."""

    bias: Array
    shortcut: Conv | None

    def __call__(self, x: Array) -> Array:
        y = x + self.bias if self.shortcut is None else self.shortcut(x) + self.bias
        return _relu(y)


DEAD = 1e-20
"""Folded weights at most this large are dropped (`simplified`). Inputs are in [0, 1] and
every activation of the network stays many orders of magnitude below 1e10, so such a weight
changes no output by as much as float32's resolution. Training with weight decay leaves whole
blocks at about 1e-28 (the packaged default weights: the second block of stages 2-4 and most
of the first convolution's channels in the others)."""


def _dead(weight: Array) -> Array:
    """(C_out,) bool: the output channels of a folded weight (rows, C_out) with no weight left."""
    return np.abs(weight).max(axis=0) <= DEAD


def simplified(block: Block) -> Block | ShiftBlock:
    """The same function as `block` with its dead weights dropped: a `ShiftBlock` when the
    second convolution has no weight left; else the first convolution without the output
    channels that have no weight and a bias <= 0 (their ReLU output is 0 everywhere), and the
    second without their input rows. A dead channel with a positive bias stays (constant
    inside the map, it meets the second convolution's zero padding)."""
    if _dead(block.conv2.weight).all():
        return ShiftBlock(block.conv2.bias, block.shortcut)
    c1, c2 = block.conv1, block.conv2
    keep = ~(_dead(c1.weight) & (c1.bias <= 0))
    if keep.all() or not keep.any():
        return block
    n_in = c1.weight.shape[1]
    rows = (np.arange(c2.k * c2.k)[:, None] * n_in + np.flatnonzero(keep)[None, :]).ravel()
    conv1 = Conv(np.ascontiguousarray(c1.weight[:, keep]), c1.bias[keep], c1.k, c1.stride,
                 c1.pad)
    conv2 = Conv(np.ascontiguousarray(c2.weight[rows]), c2.bias, c2.k, c2.stride, c2.pad)
    return Block(conv1, conv2, block.shortcut)


def _relu(x: Array) -> Array:
    return np.maximum(x, 0.0, out=x)


def _patches(x: Array, k: int, stride: int, pad: int) -> Array:
    """(B, H, W, C) -> (B, H', W', k*k*C): the k x k patches at each output position, zero
    padded, row-major over the kernel and then the channels.

    Two ways to the same values: with 16 or more channels, one strided slice of the padded
    input per kernel offset, copied into its columns (each copy moves C contiguous floats per
    position, and there are no strided views to build: at the planner's batches of 2-8 images
    this is 1.5-4x faster on the 3x3 blocks); with fewer (the stem's 10 input channels), one
    strided view of all the patches, copied at once, which is faster when the contiguous runs
    are that short. A 1x1 kernel is a strided slice, not copied."""
    b, h, w, c = x.shape
    if pad:
        xp = np.zeros((b, h + 2 * pad, w + 2 * pad, c), x.dtype)
        xp[:, pad:pad + h, pad:pad + w] = x
    else:
        xp = x
    ho, wo = (h + 2 * pad - k) // stride + 1, (w + 2 * pad - k) // stride + 1
    if k == 1:
        return xp[:, :stride * (ho - 1) + 1:stride, :stride * (wo - 1) + 1:stride]
    if c < 16:
        sb, sh, sw, sc = xp.strides
        view = np.lib.stride_tricks.as_strided(
            xp, (b, ho, wo, k, k, c), (sb, sh * stride, sw * stride, sh, sw, sc),
            writeable=False)
        return view.reshape(b, ho, wo, k * k * c)
    cols = np.empty((b, ho, wo, k * k * c), x.dtype)
    i = 0
    for dy in range(k):
        for dx in range(k):
            cols[..., i:i + c] = xp[:, dy:dy + stride * (ho - 1) + 1:stride,
                                    dx:dx + stride * (wo - 1) + 1:stride]
            i += c
    return cols


class SplitStem:
    """The stem convolution of a 10-channel input (five scene views, then the five views of the
    box alone: `geometry.encoding.encode`) as two sums, each kept per distinct image: the scene
    views' part (every item of one scene shares its views, and a planner meets the same scene
    again and again) and the box views' part (a planner asks about the same box at the same
    few poses in many scenes). A box views' part is computed only where they are not zero (a
    box fills a few pixels of each view, and an empty view is 0), by adding each such pixel's
    weights into the outputs its kernel reaches. The same function as the stem, summed in
    another order (float32 rounding apart)."""

    DENSE_BEYOND = 0.05
    """Box views with more than this fraction of non-zero pixels take the dense convolution."""

    def __init__(self, stem: Conv, n_scene: int, keep: int = 128) -> None:
        """`stem` split after its first `n_scene` input channels; at most `keep` parts of each
        kind are kept (64 KB each at 64 px), the oldest dropped first."""
        k, c_in = stem.k, stem.weight.shape[0] // (stem.k * stem.k)
        w = stem.weight.reshape(k, k, c_in, -1)
        self.stem, self.n_scene, self.keep = stem, n_scene, keep
        self.scene = Conv(np.ascontiguousarray(w[:, :, :n_scene].reshape(-1, w.shape[-1])),
                          np.zeros_like(stem.bias), k, stem.stride, stem.pad)
        self.boxes = Conv(np.ascontiguousarray(w[:, :, n_scene:].reshape(-1, w.shape[-1])),
                          np.zeros_like(stem.bias), k, stem.stride, stem.pad)
        self.w_box = np.ascontiguousarray(w[:, :, n_scene:])  # (k, k, C_box, C_out)
        self.offsets = tuple(a.reshape(-1) for a in np.meshgrid(np.arange(k), np.arange(k),
                                                                indexing="ij"))
        self.kept: dict[bytes, Array] = {}  # scene views' parts
        self.kept_boxes: dict[bytes, Array] = {}  # box views' parts

    def __call__(self, images: Array) -> Array:
        """(B, 10, H, W) float in [0, 1] or uint8 (x / 255; each image is then kept by its
        uint8 bytes, a quarter of the float32 bytes to hash) -> (B, H', W', C_out): the stem's
        output, before its ReLU."""
        scene, box = images[:, :self.n_scene], images[:, self.n_scene:]
        out = self._kept_parts(scene, self.kept, self._scene_parts)
        out += self._kept_parts(box, self.kept_boxes, self._box_parts)
        out += self.stem.bias
        return out

    def _kept_parts(self, images: Array, kept: dict[bytes, Array], compute) -> Array:
        """(B, H', W', C_out): the part of each of the (B, C, H, W) `images` from `kept`, the
        missing ones computed by `compute` in one batch and kept."""
        keys: list[bytes] = []
        for i in range(len(images)):
            # the items of one scene share their views: one key for a run of equal images
            same = i and np.array_equal(images[i], images[i - 1])
            keys.append(keys[-1] if same else images[i].tobytes())
        missing = {k: i for i, k in enumerate(keys) if k not in kept}
        found: dict[bytes, Array] = {}
        if missing:
            fresh = compute(np.ascontiguousarray(images[list(missing.values())]))
            for k, part in zip(missing, fresh, strict=True):
                if len(kept) >= self.keep:
                    kept.pop(next(iter(kept)))
                kept[k] = found[k] = part.copy()  # not a view that keeps the whole batch
        return np.stack([found[k] if k in found else kept[k] for k in keys])

    def _scene_parts(self, scene: Array) -> Array:
        return self.scene(np.ascontiguousarray(_floats(scene).transpose(0, 2, 3, 1)))

    def _box_parts(self, box: Array) -> Array:
        """(N, C_box, H, W) box views -> (N, H', W', C_out): their part of the stem."""
        box = _floats(box)
        b, _, h, w = box.shape
        st, k, pad = self.stem.stride, self.stem.k, self.stem.pad
        ho, wo = (h + 2 * pad - k) // st + 1, (w + 2 * pad - k) // st + 1
        lines = box.reshape(-1, w)  # image rows: few hold any of the box's pixels
        busy = np.flatnonzero(lines.any(axis=1))
        line, xb = np.nonzero(lines[busy])
        if len(xb) > self.DENSE_BEYOND * box.size:
            return self.boxes(np.ascontiguousarray(box.transpose(0, 2, 3, 1)))
        out = np.zeros((b, ho, wo, self.w_box.shape[-1]), np.float32)
        if not len(xb):
            return out
        vals = lines[busy[line], xb]
        nb, cb, yb = np.unravel_index(busy[line], box.shape[:3])
        # each non-zero pixel reaches the outputs (oy, ox) with oy * stride + ky = y + pad
        ky, kx = self.offsets
        oy, ry = np.divmod(yb[:, None] + pad - ky, st)
        ox, rx = np.divmod(xb[:, None] + pad - kx, st)
        hit = (ry == 0) & (rx == 0) & (oy >= 0) & (oy < ho) & (ox >= 0) & (ox < wo)
        px, off = np.nonzero(hit)
        rows = (nb[px] * ho + oy[px, off]) * wo + ox[px, off]
        order = np.argsort(rows, kind="stable")
        rows = rows[order]
        weights = self.w_box[ky[off[order]], kx[off[order]], cb[px[order]]] * \
            vals[px[order], None]
        first = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
        out.reshape(-1, out.shape[-1])[rows[first]] += np.add.reduceat(weights, first, axis=0)
        return out


def _floats(images: Array) -> Array:
    """float32 images: uint8 ones as x / 255 (the datasets' quantisation), others as float32."""
    if images.dtype == np.uint8:
        return images.astype(np.float32) / 255
    return np.asarray(images, np.float32)


def _max_pool(x: Array, k: int = 3, stride: int = 2, pad: int = 1) -> Array:
    """torch's MaxPool2d(k, stride, pad) on (B, H, W, C): padding never wins the max. The max
    is separable: first over the k rows of each output row, then over the k columns, 2k
    strided slices (one ufunc each), which is faster than the k*k slices of the window and
    several times faster than a max over the window axes of a strided view."""
    b, h, w, c = x.shape
    xp = np.full((b, h + 2 * pad, w + 2 * pad, c), -np.inf, x.dtype)
    xp[:, pad:pad + h, pad:pad + w] = x
    ho, wo = (h + 2 * pad - k) // stride + 1, (w + 2 * pad - k) // stride + 1
    rows = xp[:, :stride * (ho - 1) + 1:stride].copy()
    for dy in range(1, k):
        np.maximum(rows, xp[:, dy:dy + stride * (ho - 1) + 1:stride], out=rows)
    out = rows[:, :, :stride * (wo - 1) + 1:stride].copy()
    for dx in range(1, k):
        np.maximum(out, rows[:, :, dx:dx + stride * (wo - 1) + 1:stride], out=out)
    return out


def _fold(state: dict[str, Array], conv: str, bn: str, stride: int, pad: int) -> Conv:
    """Conv `conv` (no bias) followed by batch norm `bn`, as one `Conv`."""
    w = state[f"{conv}.weight"].astype(np.float64)  # (C_out, C_in, k, k)
    gamma, beta = state[f"{bn}.weight"], state[f"{bn}.bias"]
    mean, var = state[f"{bn}.running_mean"], state[f"{bn}.running_var"]
    scale = gamma.astype(np.float64) / np.sqrt(var.astype(np.float64) + BN_EPS)
    c_out, c_in, k, _ = w.shape
    folded = (w * scale[:, None, None, None]).transpose(2, 3, 1, 0).reshape(k * k * c_in, c_out)
    bias = beta - mean * scale
    return Conv(np.ascontiguousarray(folded, np.float32), bias.astype(np.float32), k, stride,
                pad)


def _dense(state: dict[str, Array], name: str) -> Dense:
    return Dense(np.ascontiguousarray(state[f"{name}.weight"].T, np.float32),
                 state[f"{name}.bias"].astype(np.float32))


def pose_features(poses: Array) -> Array:
    """`learn.model.pose_features` in numpy: (B, 4) x, y, z, yaw -> (B, 10) float32."""
    p = np.asarray(poses, np.float32)
    x, y, z, yaw = p[:, 0], p[:, 1], p[:, 2], p[:, 3]
    bearing = np.arctan2(y, x)
    return np.stack([x, y, z, np.hypot(x, y), np.cos(bearing), np.sin(bearing),
                     np.cos(2 * yaw), np.sin(2 * yaw), np.cos(4 * yaw), np.sin(4 * yaw)],
                    axis=1).astype(np.float32)


class NumpyAFPNet:
    """`AFPNet.encode`, `decode` and `decode_all` (eval mode) on numpy arrays."""

    def __init__(self, config: AFPNetConfig, stem: Conv, blocks: list[Block | ShiftBlock],
                 fc: Dense, pose: Dense | None, clearance: Dense | None, action: Dense | None,
                 head: list[Dense], own_weight: Array | None = None) -> None:
        """`action`: the action encoder of the "action" head (None for "grasp_types");
        `own_weight`: the (12, 8) own-clearance weights of a "grasp_types" head."""
        self.config = config
        self.stem, self.blocks, self.fc = stem, blocks, fc
        self.pose, self.clearance, self.action, self.head = pose, clearance, action, head
        # the own-clearance term as one product: [raw clearances, their free flags] (B, 48)
        # times (48, 12), row g * 4 + k (and 24 + g * 4 + k) of action a nonzero iff a's
        # grasp type is g
        self._own_matrix = None
        if own_weight is not None:
            n, g = config.n_actions, len(config.grasp_order)
            m = np.zeros((2, g, CLEARANCE_PER_GRASP, n), np.float32)
            for a in range(n):
                m[0, a % g, :, a] = own_weight[a, :CLEARANCE_PER_GRASP]
                m[1, a % g, :, a] = own_weight[a, CLEARANCE_PER_GRASP:]
            self._own_matrix = m.reshape(2 * g * CLEARANCE_PER_GRASP, n)
        self.split_stem = (SplitStem(stem, config.in_channels // 2)
                           if config.in_channels == 10 and not config.coord_channels else None)

    @classmethod
    def from_state(cls, config: AFPNetConfig, state: dict[str, Array]) -> NumpyAFPNet:
        """The network of `config` with the weights of a state dict (names as `AFPNet`'s);
        KeyError for a missing weight (`learn.weights_reader` checks names and shapes
        first)."""
        c = config
        stem = _fold(state, "encoder.stem.0", "encoder.stem.1", 2, c.stem_kernel // 2)
        blocks, i, width = [], 0, c.stem_width
        for s, (out, n) in enumerate(zip(c.widths, c.blocks, strict=True)):
            for j in range(n):
                stride = 2 if (s > 0 and j == 0) else 1
                p = f"encoder.stages.{i}"
                short = (_fold(state, f"{p}.shortcut.0", f"{p}.shortcut.1", stride, 0)
                         if stride != 1 or width != out else None)
                blocks.append(simplified(Block(_fold(state, f"{p}.conv1", f"{p}.bn1", stride, 1),
                                               _fold(state, f"{p}.conv2", f"{p}.bn2", 1, 1),
                                               short)))
                i, width = i + 1, out
        n_head = len(c.hidden_dims) + 1
        head = [_dense(state, f"head.{3 * k + 1}") for k in range(n_head)]
        grasp_types = c.head == "grasp_types"
        own = (np.asarray(state["own_weight"], np.float32)
               if grasp_types and c.clearance_dim > 0 else None)
        return cls(c, stem, blocks, _dense(state, "encoder.fc"),
                   _dense(state, "pose_encoder.0") if c.pose_dim > 0 else None,
                   _dense(state, "clearance_encoder.0") if c.clearance_dim > 0 else None,
                   None if grasp_types else _dense(state, "action_encoder.0"), head, own)

    def encode_images(self, images: Array) -> Array:
        """(B, C, H, W) float32 in [0, 1] (or uint8: x / 255) -> (B, latent_dim): the image
        encoder."""
        c = self.config
        split = self.split_stem
        x = images if split is not None and images.dtype == np.uint8 else _floats(images)
        if c.coord_channels:
            b, _, h, w = x.shape
            grid = np.stack(np.meshgrid(np.linspace(-1, 1, h, dtype=np.float32),
                                        np.linspace(-1, 1, w, dtype=np.float32),
                                        indexing="ij"))
            x = np.concatenate([x, np.broadcast_to(grid, (b, 2, h, w))], axis=1)
        if split is not None and not c.coord_channels:
            x = _relu(split(x))
        else:
            x = _relu(self.stem(np.ascontiguousarray(x.transpose(0, 2, 3, 1))))
        if c.stem_pool:
            x = _max_pool(x)
        for block in self.blocks:
            x = block(x)
        flat = x.transpose(0, 3, 1, 2).reshape(x.shape[0], -1)  # torch flattens C, H, W
        return _relu(self.fc(flat))

    def encode(self, images: Array, poses: Array | None = None,
               clearance: Array | None = None) -> Array:
        """`AFPNet.encode`: (B, C, H, W) images (float in [0, 1], or uint8: x / 255), (B, 4)
        poses, (B, 24) clearances -> (B, code_dim) float32 latents; ValueError for inputs of
        the wrong shape."""
        c = self.config
        expected = (c.in_channels, c.image_size, c.image_size)
        if images.ndim != 4 or tuple(images.shape[1:]) != expected:
            raise ValueError(f"images must be (B, {expected}), got {tuple(images.shape)}")
        b = images.shape[0]
        parts = [self.encode_images(images)]
        if self.pose is not None:
            if poses is None or tuple(poses.shape) != (b, 4):
                got = None if poses is None else tuple(poses.shape)
                raise ValueError(f"this model needs the ({b}, 4) box poses, got {got}")
            parts.append(_relu(self.pose(pose_features(poses))))
        if self.clearance is not None:
            if clearance is None or tuple(clearance.shape) != (b, N_CLEARANCE):
                got = None if clearance is None else tuple(clearance.shape)
                raise ValueError(f"this model needs the ({b}, {N_CLEARANCE}) hand clearances, "
                                 f"got {got}")
            scaled = np.asarray(clearance, np.float32) * np.float32(CLEARANCE_SCALE)
            parts += [_relu(self.clearance(scaled)), scaled]
        return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=1)

    def decode(self, latent: Array, actions: Array) -> Array:
        """`AFPNet.decode` for (B,) integer action indices: (B, code_dim) -> (B,) logits."""
        a = np.asarray(actions, np.int64)
        if a.shape != (latent.shape[0],):
            raise ValueError(f"{latent.shape[0]} latents need {latent.shape[0]} actions, got "
                             f"{a.shape}")
        if self.action is None:  # the "grasp_types" head gives all 12 in one pass
            return self.decode_all(latent)[np.arange(len(a)), a]
        # a one-hot times the action layer's weight is that weight's row
        parts = [latent, _relu(self.action.weight[a] + self.action.bias)]
        if self.clearance is not None:
            grasp = a % len(self.config.grasp_order)
            raw = latent[:, -N_CLEARANCE:].reshape(len(a), -1, CLEARANCE_PER_GRASP)
            own = raw[np.arange(len(a)), grasp]
            parts += [own, (own > 0).astype(np.float32)]
        x = np.concatenate(parts, axis=1)
        for layer in self.head[:-1]:
            x = _relu(layer(x))
        return self.head[-1](x)[:, 0]

    def decode_all(self, latent: Array) -> Array:
        """(B, code_dim) -> (B, 12) logits: every action for every latent in one pass."""
        b, n = latent.shape[0], self.config.n_actions
        if self.action is None:  # "grasp_types": one MLP pass, 12 outputs
            x = latent
            if self._own_matrix is not None:
                free = (latent[:, -N_CLEARANCE:] > 0).astype(np.float32)
                x = np.concatenate([latent, free], axis=1)
            h = x
            for layer in self.head[:-1]:
                h = _relu(layer(h))
            logits = self.head[-1](h)
            if self._own_matrix is not None:  # x ends with the raw clearances and the flags
                logits += x[:, -2 * N_CLEARANCE:] @ self._own_matrix
            return logits
        actions = np.tile(np.arange(n), b)
        return self.decode(np.repeat(latent, n, axis=0), actions).reshape(b, n)
