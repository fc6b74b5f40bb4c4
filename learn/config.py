"""The configurations of AFP-Net and of its training, as plain dataclasses (no torch here).

Kept apart from `learn.model` / `learn.train` so that the command line can show their defaults
without importing torch (which takes seconds).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from geometry.grasp_types import ACTION_ORDER, GRASP_ORDER, N_ACTIONS

HEADS = ("action", "grasp_types")
"""What `AFPNetConfig.head` may be: the decoders `learn.model.AFPNet` builds."""

CLEARANCE_PER_GRASP = 4
N_CLEARANCE = len(GRASP_ORDER) * CLEARANCE_PER_GRASP
"""`geometry.clearance.N_CLEARANCE` (4 distances per grasp type, type-major), written out so
that learn's config, model and mirror import no PyBullet (a test checks that they agree)."""


@dataclass(frozen=True)
class AFPNetConfig:
    """Everything needed to rebuild the network and to feed it correctly; stored in checkpoints.

    `grasp_order` and `action_order` pin the meaning of the one-hot, so a checkpoint trained with
    another order is detected instead of silently giving wrong answers.

    The defaults are a narrow network (widths 16..128, one block per stage) with ResNet's
    max-pool after the stem: the pool trains about twice as fast and better per epoch, and
    wider nets train slower for no gain (the measurements are in bench/RESULTS.md,
    "Network architecture defaults").
    """

    image_size: int = 64
    in_channels: int = 10
    local_extent: float = 0.0  # half-extent (m) of the zoomed channels; 0: the paper's 10
    grasp_order: tuple[str, ...] = tuple(g.value for g in GRASP_ORDER)
    action_order: tuple[str, ...] = tuple(k.value for k in ACTION_ORDER)
    stem_width: int = 16
    stem_kernel: int = 5
    stem_pool: bool = True  # ResNet's 3x3/2 max-pool after the stem (see above)
    coord_channels: bool = False  # CoordConv: 2 extra stem inputs holding the pixel coordinates
    widths: tuple[int, ...] = (16, 32, 64, 128)
    blocks: tuple[int, ...] = (1, 1, 1, 1)
    latent_dim: int = 256
    pose_dim: int = 0  # > 0: the box pose (x, y, z, yaw), FC+ReLU to pose_dim, joins the latent
    clearance_dim: int = 0  # > 0: the hand clearances (geometry.clearance), FC+ReLU, join too
    action_dim: int = 32
    hidden_dims: tuple[int, ...] = (256, 64)
    dropout: float = 0.2
    # the decoder: "action", the paper's (the action's one-hot joins the latent, one logit per
    # (latent, action)); "grasp_types", one pass of an MLP on the latent gives all 12 logits
    # (every grasp type of a pick and of a place), each plus a linear term of its own grasp
    # type's clearances, and `action_dim` is unused
    head: str = "action"

    def __post_init__(self) -> None:
        if len(self.widths) != len(self.blocks) or not self.widths:
            raise ValueError("widths and blocks must be non-empty and of the same length")
        if self.image_size % self.downsampling() != 0:
            raise ValueError(
                f"image_size {self.image_size} must be a multiple of the total stride "
                f"{self.downsampling()}"
            )
        want = 20 if self.local_extent > 0 else 10
        if self.in_channels != want:
            raise ValueError(f"{self.in_channels} input channels, but the encoding with "
                             f"local_extent {self.local_extent:g} has {want}")
        if len(self.grasp_order) * len(self.action_order) != N_ACTIONS:
            raise ValueError("grasp_order x action_order must give the 12 actions")
        if self.head not in HEADS:
            raise ValueError(f"head must be one of {', '.join(HEADS)}, not {self.head!r}")
        if self.clearance_dim < 0 or self.pose_dim < 0:
            raise ValueError("pose_dim and clearance_dim must be >= 0")
        if self.clearance_dim > 0 and self.grasp_order != tuple(g.value for g in GRASP_ORDER):
            raise ValueError("hand clearances come in the order of GRASP_ORDER; this config's "
                             f"grasp_order is {', '.join(self.grasp_order)}")

    @property
    def code_dim(self) -> int:
        """Width of what `encode` returns: the image latent, the pose code and, with
        clearances, their code followed by the scaled clearances themselves."""
        extra = self.clearance_dim + N_CLEARANCE if self.clearance_dim > 0 else 0
        return self.latent_dim + self.pose_dim + extra

    @property
    def head_widths(self) -> tuple[int, int]:
        """(inputs, outputs) of the decoder MLP: the latent, the action code and the action's
        own 4 clearances and flags, to one logit ("action"); the latent and whether each of
        the 24 clearances is free, to 12 logits ("grasp_types")."""
        with_clearance = self.clearance_dim > 0
        if self.head == "grasp_types":
            return self.code_dim + (N_CLEARANCE if with_clearance else 0), self.n_actions
        return self.code_dim + self.action_dim + (2 * CLEARANCE_PER_GRASP if with_clearance
                                                  else 0), 1

    @property
    def n_actions(self) -> int:
        return len(self.grasp_order) * len(self.action_order)

    def downsampling(self) -> int:
        """Total stride of the encoder: stem 2, optional pool 2, 2 per stage after the first."""
        return 2 * (2 if self.stem_pool else 1) * 2 ** (len(self.widths) - 1)

    def feature_map_size(self) -> int:
        return self.image_size // self.downsampling()

    def to_dict(self) -> dict:
        """Plain types only (lists for tuples), for a `weights_only` checkpoint."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict) -> AFPNetConfig:
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown config keys: {', '.join(sorted(unknown))}")
        kwargs = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        return cls(**kwargs)


@dataclass
class TrainOptions:
    """The paper's set-up by default (Adam lr 5e-4, batch 128, weight decay 1e-4)."""

    epochs: int = 30
    batch_size: int = 128
    lr: float = 5e-4
    weight_decay: float = 1e-4
    patience: int = 5        # epochs without a better validation AUC before stopping
    min_delta: float = 1e-4  # an AUC gain below this does not count as better
    seed: int = 0
    threads: int | None = None  # torch intra-op threads; None: all cores
    device: str = "cpu"
    max_minutes: float | None = None  # stop after the epoch that passes this budget
    eval_batch: int = 512  # images per encoder call in validation
    augment_mirror: bool = False  # mirror half of each batch's images across the x-z plane
    lr_drop: float = 1.0  # after an epoch without a better validation AUC, lr *= lr_drop
    # with `resume`: continue at this learning rate with a fresh patience count (a warm
    # restart, e.g. after growing the data); None keeps the optimizer's rate and count
    restart_lr: float | None = None
    progress: bool = True  # tqdm bar on stderr
    # AdamW: the decay acts on the weights directly (w -= lr * weight_decay * w). False: Adam
    # with the decay added to the gradient (the paper's), which Adam normalises, so a weight
    # with no loss gradient shrinks by about lr per step (see learn.grow.revive)
    decoupled_decay: bool = False


@dataclass(frozen=True)
class HeadOptions:
    """How `learn.head_training` fits a grasp-type head on a frozen encoder (AdamW)."""

    hidden_dims: tuple[int, ...] = (256, 128)
    dropout: float = 0.2
    epochs: int = 60
    batch_size: int = 256
    lr: float = 1e-3
    weight_decay: float = 1e-4  # AdamW's (decoupled)
    patience: int = 8  # epochs without a better validation AUC before stopping
    distill: float = 1.0  # weight of the cross entropy against the teacher's probabilities
    seed: int = 0
    eval_batch: int = 512  # images per encoder call while computing the latents
