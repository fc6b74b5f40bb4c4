"""Library callers of `learn.predictor.AfpPredictor` predict on one torch thread unless they
ask for more, and torch's own setting is back after each prediction."""

from __future__ import annotations

import torch

from geometry.grasp_types import ActionKind, GraspType
from geometry.scene import Box, Pose, Scene, Surface
from learn.model import AFPNet, AFPNetConfig
from learn.predictor import DEFAULT_THREADS, AfpPredictor

CFG = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=24,
                   action_dim=8, hidden_dims=(16,))


class _Seen(AFPNet):
    """Records torch's thread count while it encodes."""

    threads: list[int] = []

    def encode(self, *args, **kwargs):
        self.threads.append(torch.get_num_threads())
        return super().encode(*args, **kwargs)


def test_one_thread_by_default_and_torch_setting_restored():
    assert DEFAULT_THREADS == 1
    torch.manual_seed(0)
    model = _Seen(CFG).eval()
    scene = Scene(Surface("table", (0.0, 0.0, -0.02), (2.0, 2.0, 0.04)),
                  boxes=(Box("a", (0.05, 0.06, 0.12)),),
                  placements={"a": Pose(0.5, 0.0, 0.06, 0.3)})
    pred = AfpPredictor(model)
    assert pred.threads == 1
    before = torch.get_num_threads()
    pred.predict(scene, [("a", scene.placements["a"], ActionKind.PICK, GraspType.TOP_Y)])
    assert model.threads == [1]
    assert torch.get_num_threads() == before
