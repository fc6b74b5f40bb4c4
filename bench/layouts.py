"""Perturbed layouts of the TAMP benchmark set: each problem's scene mirrored across the robot's
x axis or moved away from the robot, so that a change to the search is also measured on
problems it was not tuned on (`python -m bench.tamp --layouts set,mirror,forward`).

- `mirror`: y -> -y and yaw -> -yaw for the table, every surface, pose and placement.
  The Panda is not mirror-symmetric in practice (a shelf on its right takes no front grasp
  where the same shelf on its left does; benchmarks/tamp/INDEX.md), so a mirrored problem
  asks other grasps of the same task.
- `forward`: the table, every surface, pose and placement `FORWARD` m farther along x, nearer
  the edge of the arm's reach.

The PDDL problem is the original's, unchanged; the new scene is written beside a copy of it
(`PROBLEM-KIND.pddl`, `PROBLEM-KIND.scene.yaml`) in a folder the caller gives, and the domain
and its bridge are the original's. A variant keeps the original's `feasible` as designed, not
as checked: a mirror or a shift may make a feasible problem infeasible, so an unsolved variant
is a question, not by itself a failure of the search."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from geometry.scene import NamedPose, Pose, Scene, Surface
from geometry.scene_file import load_scene, save_scene

FORWARD = 0.04
"""How far (m) `forward` moves a layout away from the robot."""


def _surface(s: Surface, f: Callable[[float, float, float], tuple[float, float, float]]
             ) -> Surface:
    x, y, yaw = f(s.center[0], s.center[1], s.yaw)
    return replace(s, center=(x, y, s.center[2]), yaw=yaw)


def transformed(scene: Scene, f: Callable[[float, float, float], tuple[float, float, float]]
                ) -> Scene:
    """`scene` with (x, y, yaw) of the table, every surface, pose and placement mapped by `f`
    (everything but the robot, which stays at the origin)."""
    def pose(p: Pose) -> Pose:
        x, y, yaw = f(p.x, p.y, p.yaw)
        return Pose(x, y, p.z, yaw)

    def named(p: NamedPose) -> NamedPose:
        x, y, yaw = f(p.x, p.y, p.yaw)
        return replace(p, x=x, y=y, yaw=yaw)

    return replace(scene, table=_surface(scene.table, f),
                   surfaces=tuple(_surface(s, f) for s in scene.surfaces),
                   poses=tuple(named(p) for p in scene.poses),
                   placements={n: pose(p) for n, p in scene.placements.items()})


def _mirror(x: float, y: float, yaw: float) -> tuple[float, float, float]:
    return x, -y, -yaw if yaw else 0.0


def _forward(x: float, y: float, yaw: float) -> tuple[float, float, float]:
    return x + FORWARD, y, yaw


KINDS: dict[str, Callable[[float, float, float], tuple[float, float, float]]] = {
    "mirror": _mirror, "forward": _forward}


def write_variant(problem: Path, scene: Path, kind: str, out: Path) -> Path:
    """Write the `kind` variant of `problem` (with its scene file `scene`) into `out`; the new
    problem file's path."""
    if kind not in KINDS:
        raise ValueError(f"unknown layout {kind!r}; expected one of {', '.join(KINDS)}")
    out.mkdir(parents=True, exist_ok=True)
    stem = problem.name[:-5] if problem.name.endswith(".pddl") else problem.name
    new = out / f"{stem}-{kind}.pddl"
    new.write_text(problem.read_text())
    save_scene(transformed(load_scene(scene), KINDS[kind]), out / f"{stem}-{kind}.scene.yaml")
    return new
