"""The y-mirror of a scene (y -> -y, across the robot's x-z plane) as the network sees it.

It serves two purposes: training augmentation (`TrainOptions.augment_mirror`) and mirror
averaging at prediction time (`predict_logits(..., mirror=True)`, `AfpPredictor(mirror=...)`),
where a query's logit is the mean of the logits of the scene and of its mirror image.

The mirror is geometrically valid only with the matching changes: every view is flipped
left-right, the left and right views (and their masks) swap places, the `left` and `right` grasps
swap (top_x, top_y, front, rear are defined by world axes that the mirror keeps), and the box
pose becomes (x, -y, z, -yaw). The Panda's joint limits are symmetric for the joints that the
mirror negates and each grasp type may use the hand flipped by 180 degrees, so a mirrored action
is feasible exactly when the original is, up to the labels' own sampling noise.
`tests/test_train.py` checks the image part exactly against `geometry.encoding.encode` of a
mirrored scene.
"""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np

from geometry.encoding import CHANNEL_NAMES, channel_names
from geometry.grasp_types import GRASP_ORDER, GraspType
from geometry.scene import Pose, Scene, Surface
from learn.config import CLEARANCE_PER_GRASP


def _mirror_channel_order(local: bool) -> list[int]:
    """Channel permutation of the y-mirror: left <-> right, mask left <-> mask right (and the
    same among the local zoom's channels, which mirror like the global ones: the zoom is
    centred on the box, whose mirror image is centred on the mirrored box)."""
    names = channel_names(1.0 if local else 0.0)
    order = list(range(len(names)))
    pairs = [("left", "right"), ("mask left", "mask right")]
    if local:
        pairs += [(f"local {a}", f"local {b}") for a, b in pairs]
    for a, b in pairs:
        i, j = names.index(a), names.index(b)
        order[i], order[j] = j, i
    return order


def _is_tensor(x) -> bool:
    """Whether `x` is a torch tensor, without importing torch (if torch is not imported, no
    tensor exists)."""
    torch = sys.modules.get("torch")
    return torch is not None and isinstance(x, torch.Tensor)


MIRROR_CHANNELS = {len(CHANNEL_NAMES): _mirror_channel_order(False),
                   2 * len(CHANNEL_NAMES): _mirror_channel_order(True)}


def mirror_images(x):
    """The encoding of the y-mirrored scene: (..., C, H, W) numpy array or tensor, C = 10 or 20
    (with the local zoom)."""
    order = MIRROR_CHANNELS[x.shape[-3]]
    if _is_tensor(x):
        return x[..., order, :, :].flip(-1)
    return np.ascontiguousarray(x[..., order, :, ::-1])


def mirror_actions(actions, grasp_order: tuple[str, ...] = tuple(g.value for g in GRASP_ORDER)):
    """Action indices of the y-mirrored scene: the left and right grasps swap, the kind stays."""
    n = len(grasp_order)
    swap = list(range(n))
    i, j = grasp_order.index(GraspType.LEFT.value), grasp_order.index(GraspType.RIGHT.value)
    swap[i], swap[j] = j, i
    swap_all = [k - k % n + swap[k % n] for k in range(2 * n)]
    if _is_tensor(actions):
        import torch

        return torch.tensor(swap_all, device=actions.device)[actions.long()]
    return np.asarray(swap_all)[np.asarray(actions, dtype=np.int64)]


_CLEARANCE_ORDER = [int(g) * CLEARANCE_PER_GRASP + k
                    for g in mirror_actions(np.arange(len(GRASP_ORDER)))
                    for k in range(CLEARANCE_PER_GRASP)]


def mirror_clearance(clearance: np.ndarray) -> np.ndarray:
    """Hand clearances (..., 24) of the y-mirrored scene: the `left` and `right` grasp types'
    rows swap (`geometry.clearance`'s hand model is symmetric, so nothing else changes)."""
    return np.ascontiguousarray(np.asarray(clearance)[..., _CLEARANCE_ORDER])


def mirror_poses(poses: np.ndarray) -> np.ndarray:
    """Box poses (x, y, z, yaw) of the y-mirrored scene: (x, -y, z, -yaw)."""
    return poses * np.array([1.0, -1.0, 1.0, -1.0], np.float32)


def mirror_scene(scene: Scene) -> Scene:
    """The scene mirrored across the robot's x-z plane: every surface and box pose has y and
    yaw negated (boxes and surfaces are symmetric solids, so their sizes stay)."""
    def surf(s: Surface) -> Surface:
        return replace(s, center=(s.center[0], -s.center[1], s.center[2]), yaw=-s.yaw)

    return replace(scene, table=surf(scene.table),
                   surfaces=tuple(surf(s) for s in scene.surfaces),
                   placements={n: Pose(p.x, -p.y, p.z, -p.yaw)
                               for n, p in scene.placements.items()})


def recommended(meta: dict) -> bool:
    """Whether a checkpoint's predictions should be mirror-averaged by default: yes when it was
    trained with mirror augmentation (`meta` is `learn.checkpoint.load`'s second value), since
    then both halves of the average are in-distribution."""
    opts = meta.get("options") if isinstance(meta, dict) else None
    return bool(isinstance(opts, dict) and opts.get("augment_mirror"))
