"""The six grasp types of the paper and the two action kinds, in the one fixed order that the
classifier's 12-dim one-hot uses (kind-major: pick x 6 grasps, then place x 6 grasps)."""

from __future__ import annotations

from enum import Enum


class GraspType(str, Enum):  # noqa: UP042 (a StrEnum would change str()/format() of a member)
    """Seen from the robot (x forward, y left, z up)."""

    TOP_X = "top_x"  # from above, fingers closing along x
    TOP_Y = "top_y"  # from above, fingers closing along y
    FRONT = "front"  # from the side facing the robot (-x side), gripper horizontal
    REAR = "rear"    # from the far side (+x side)
    LEFT = "left"    # from the +y side
    RIGHT = "right"  # from the -y side

    @classmethod
    def parse(cls, name: str) -> GraspType:
        try:
            return cls(name.lower())
        except ValueError:
            raise ValueError(
                f"unknown grasp type {name!r}; expected one of {', '.join(g.value for g in cls)}"
            ) from None


class ActionKind(str, Enum):  # noqa: UP042 (a StrEnum would change str()/format() of a member)
    PICK = "pick"
    PLACE = "place"


GRASP_ORDER: tuple[GraspType, ...] = (
    GraspType.TOP_X, GraspType.TOP_Y, GraspType.FRONT, GraspType.REAR, GraspType.LEFT,
    GraspType.RIGHT,
)
ACTION_ORDER: tuple[ActionKind, ...] = (ActionKind.PICK, ActionKind.PLACE)
N_ACTIONS = len(ACTION_ORDER) * len(GRASP_ORDER)


def action_index(kind: ActionKind, grasp: GraspType) -> int:
    """Position of (kind, grasp) in the 12-dim one-hot."""
    return ACTION_ORDER.index(kind) * len(GRASP_ORDER) + GRASP_ORDER.index(grasp)
