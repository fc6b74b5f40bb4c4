"""The two ways AFP-Net runs for a predictor: numpy (the default) and torch.

Both take and give numpy arrays, so the predictor's cache, mirror averaging and calibration do
not depend on which one runs:
    encode(images (B, C, H, W), poses (B, 4), clearance (B, 24) or None) -> (B, code_dim)
        (images float in [0, 1], or uint8 as the datasets store them: x / 255)
    decode(latents (B, code_dim), action indices (B,)) -> (B,) logits
    decode_all(latents (B, code_dim)) -> (B, 12) logits

`NumpyEngine` runs `learn.numpy_net` on a checkpoint read by `learn.weights_reader`: no torch
import (3-4 s on a 2-core machine), the same outputs to float32 rounding. `TorchEngine` runs an
`AFPNet` (a model a caller built or trained, or a checkpoint read with torch) on any device.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from learn import blas_threads
from learn.config import AFPNetConfig
from learn.numpy_net import NumpyAFPNet


class NumpyEngine:
    """AFP-Net in numpy with at most `threads` BLAS threads while it computes."""

    name = "numpy"

    def __init__(self, net: NumpyAFPNet, threads: int | None) -> None:
        self.net, self.threads = net, threads
        self.config: AFPNetConfig = net.config
        blas_threads.current()  # finds OpenBLAS now (a few ms), not in the first prediction

    @classmethod
    def load(cls, path: str | Path, threads: int | None) -> tuple[NumpyEngine, dict]:
        """(engine, checkpoint meta) of a checkpoint file; InputError if it is bad."""
        from learn.weights_reader import read_arrays

        weights = read_arrays(path)
        return cls(NumpyAFPNet.from_state(weights.config, weights.state), threads), weights.meta

    def encode(self, images: np.ndarray, poses: np.ndarray,
               clearance: np.ndarray | None) -> np.ndarray:
        with blas_threads.limit(self.threads):
            return self.net.encode(images, poses, clearance)

    def decode(self, latent: np.ndarray, actions: np.ndarray) -> np.ndarray:
        with blas_threads.limit(self.threads):
            return self.net.decode(latent, actions)

    def decode_all(self, latent: np.ndarray) -> np.ndarray:
        with blas_threads.limit(self.threads):
            return self.net.decode_all(latent)


class TorchEngine:
    """An `AFPNet` in eval mode on `device`, with `threads` torch intra-op threads while it
    computes (torch's setting is restored afterwards)."""

    name = "torch"

    def __init__(self, model, threads: int | None, device: str = "cpu") -> None:
        import torch

        self.torch = torch
        self.device = torch.device(device)
        self.model = model.to(self.device).eval()
        self.config: AFPNetConfig = model.config
        self.threads = threads

    @classmethod
    def load(cls, path: str | Path, threads: int | None,
             device: str = "cpu") -> tuple[TorchEngine, dict]:
        from learn import checkpoint

        model, meta = checkpoint.load(path)
        return cls(model, threads, device), meta

    def _tensor(self, x: np.ndarray):
        return self.torch.from_numpy(np.ascontiguousarray(x)).to(self.device)

    def encode(self, images: np.ndarray, poses: np.ndarray,
               clearance: np.ndarray | None) -> np.ndarray:
        if images.dtype == np.uint8:
            images = images.astype(np.float32) / 255
        with self._threads(), self.torch.no_grad():
            z = self.model.encode(self._tensor(images), self._tensor(poses),
                                  None if clearance is None else self._tensor(clearance))
        return z.cpu().numpy()

    def decode(self, latent: np.ndarray, actions: np.ndarray) -> np.ndarray:
        with self._threads(), self.torch.no_grad():
            out = self.model.decode(self._tensor(latent),
                                    self._tensor(np.asarray(actions, np.int64)))
        return out.cpu().numpy()

    def decode_all(self, latent: np.ndarray) -> np.ndarray:
        with self._threads(), self.torch.no_grad():
            return self.model.decode_all(self._tensor(latent)).cpu().numpy()

    def _threads(self):
        return _TorchThreads(self.torch, self.threads)


class _TorchThreads:
    """Set torch's intra-op thread count for a block and restore it afterwards."""

    def __init__(self, torch, n: int | None) -> None:
        self.torch, self.n, self.before = torch, n, 0

    def __enter__(self) -> None:
        import os

        self.before = self.torch.get_num_threads()
        if self.n:
            want = max(1, min(self.n, os.cpu_count() or 1))
            if want != self.before:
                self.torch.set_num_threads(want)

    def __exit__(self, *exc) -> None:
        if self.torch.get_num_threads() != self.before:
            self.torch.set_num_threads(self.before)
