"""The geometric state: where the movable boxes stand and what the hand holds.

One frozen, hashable value for "the boxes and the hand" between two actions, shared by every
layer that asks about it: the PDDL bridge makes it from a symbolic state, the predictors key
their caches on it, the verifier carries it (with the arm configuration) from step to step,
and a `Scene` (the static model) shows it with `Scene.with_state`. Equal states are the same
geometric situation, so a state can key a cache or a set of known failures.

The arm configuration is not part of it: a predictor asks about an action from the home
configuration, whatever the state, while the verifier pairs a state with the configuration
that the previous step left (`geometry.verify.PlanState`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

from geometry.scene import Pose

if TYPE_CHECKING:
    from geometry.grasps import Grasp
    from geometry.scene import Scene


class Held(NamedTuple):
    """The box in the hand and the grasp that holds it (hashable: a `Grasp` compares by type
    and parameters)."""

    box: str
    grasp: Grasp


@dataclass(frozen=True)
class BoxState:
    """Every standing box at its pose (sorted by box name) and the held box, if any.

    A held box does not stand anywhere: it is never among `placements`.
    """

    placements: tuple[tuple[str, Pose], ...] = ()
    held: Held | None = None

    @classmethod
    def of(cls, placements: Mapping[str, Pose], held: Held | None = None) -> BoxState:
        """The state with these placements (any order) and this held box."""
        return cls(tuple(sorted(placements.items())), held)

    @classmethod
    def of_scene(cls, scene: Scene, held: Held | None = None) -> BoxState:
        """The boxes as `scene` places them, and this held box."""
        return cls.of(scene.placements, held)

    def placement_map(self) -> dict[str, Pose]:
        """The placements as a new dict, box name -> pose."""
        return dict(self.placements)

    def pose(self, box: str) -> Pose | None:
        """Where `box` stands, or None (held, or not in the world)."""
        for name, pose in self.placements:
            if name == box:
                return pose
        return None
