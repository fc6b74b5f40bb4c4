"""AFP-Net's p on the actions of a box beyond the arm's reach, for one or more checkpoints.

    python -m bench.reach_ring --models default,new.pt [--scenes 40] [--seed 9]
        [--radius 0.9,1.1] [--labels LABELS.npz] [--threads 1]

Scenes: `learn.scene_sampler.sample_scene(seed * 1_000_000 + i)` (the paper's layout), its first
box moved onto the table at a radius drawn uniformly in `--radius` (metres from the base axis),
at a uniform angle and yaw, redrawn until the scene is collision-free and the box stands on the
table. Actions: every graspable pick of the box there, and every graspable place of it there
(into the scene without it), each labelled by the real check (`learn.labels.GeometryChecker`
from the home configuration). The labels depend on the scenes only, so `--labels` keeps them
in an npz and a later run with the same scenes reuses them (labelling is the slow part).

For each model, mirror averaging as its checkpoint recommends (as the planner predicts), it
prints the share of the infeasible actions with p < 0.1 (the goal: at least 95%), < 0.5 and
< 0.05, the median p of the feasible and of the infeasible ones, and the share p < 0.1 per
radius bin, once from the raw logits and once with the checkpoint's calibration
(`learn.calibrate.calibration_of`), whatever the predictor of the day applies itself.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geometry.grasp_types import GRASP_ORDER, ActionKind
from geometry.scene import Box, Pose, Scene

# A logit of a p that rounds to 1.0 in float64 (|z| > ~37); only thresholds far below matter.
LOGIT_CAP = 40.0


@dataclass(frozen=True)
class FarBox:
    """Scene i with its first box moved to `pose` (`moved`), and the scene it came from."""

    index: int
    seed: int
    scene: Scene
    moved: Scene
    box: Box
    pose: Pose
    radius: float


def far_box(seed: int, index: int, radius: tuple[float, float]) -> FarBox | None:
    """The scene of `index` with its first box moved out to `radius`; None if 200 draws found
    no collision-free pose on the table."""
    from learn.scene_sampler import box_solid, footprint_inside, sample_scene, scene_collisions

    scene_seed = seed * 1_000_000 + index
    scene = sample_scene(scene_seed)
    rng = np.random.default_rng([scene_seed, 17])
    box = scene.boxes[0]
    for _ in range(200):
        r = float(rng.uniform(*radius))
        th, yaw = float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(-math.pi, math.pi))
        pose = Pose(r * math.cos(th), r * math.sin(th), scene.table.top + box.size[2] / 2, yaw)
        moved = scene.with_placements({**scene.placements, box.name: pose})
        if not scene_collisions(moved) and footprint_inside(box_solid(box, pose).corners_xy(),
                                                            scene.table):
            return FarBox(index, scene_seed, scene, moved, box, pose, r)
    return None


def actions(fb: FarBox, graspable) -> list[tuple[ActionKind, object]]:
    """(kind, grasp) of every graspable pick and place of the far box, in a fixed order."""
    return [(kind, g) for kind in (ActionKind.PICK, ActionKind.PLACE) for g in GRASP_ORDER
            if graspable(fb.box, fb.pose, g)]


def label(boxes: list[FarBox]) -> dict[str, np.ndarray]:
    """The real check of every action of `boxes`: arrays index, kind, grasp, radius,
    feasible, reason (one entry per action)."""
    from learn.labels import GeometryChecker

    checker = GeometryChecker()
    rows = []
    try:
        for fb in boxes:
            acts = actions(fb, checker.graspable)
            for kind, world in ((ActionKind.PICK, fb.moved), (ActionKind.PLACE, fb.scene)):
                grasps = [g for k, g in acts if k is kind]
                if grasps:
                    checker.begin_scene(world)
                for g in grasps:
                    o = (checker.pick(world, fb.box.name, g, fb.seed) if kind is ActionKind.PICK
                         else checker.place(world, fb.box.name, g, fb.pose, fb.seed))
                    rows.append((fb.index, kind.value, g.value, fb.radius, o.feasible,
                                 o.reason))
    finally:
        checker.close()
    cols = list(zip(*rows, strict=True)) if rows else [[]] * 6
    names = ("index", "kind", "grasp", "radius", "feasible", "reason")
    return {n: np.asarray(c) for n, c in zip(names, cols, strict=True)}


def logits_of(model_path: Path, boxes: list[FarBox], threads: int
              ) -> tuple[np.ndarray, dict]:
    """Raw logits (after mirror averaging as the checkpoint recommends) of every action of
    `boxes`, in `label`'s order, and the checkpoint's metadata."""
    from geometry.grasps import graspable
    from learn import checkpoint
    from learn.mirror import recommended
    from learn.predictor import AfpPredictor

    net, meta = checkpoint.load(model_path)
    # a bare network: the predictor applies no calibration, so the logits are raw
    pred = AfpPredictor(net, threads=threads, mirror=recommended(meta))
    out = []
    for fb in boxes:
        acts = actions(fb, graspable)
        for kind, scene in ((ActionKind.PICK, fb.moved), (ActionKind.PLACE, fb.scene)):
            qs = [(fb.box.name, fb.pose, k, g) for k, g in acts if k is kind]
            if not qs:
                continue
            qscene = scene if kind is ActionKind.PICK else _without(scene, fb.box.name)
            p = np.asarray(pred.predict(qscene, qs), dtype=np.float64)
            with np.errstate(divide="ignore"):
                z = np.log(p) - np.log1p(-p)
            out.append(np.clip(z, -LOGIT_CAP, LOGIT_CAP))
    return (np.concatenate(out) if out else np.zeros(0)), meta


def _without(scene: Scene, box: str) -> Scene:
    from learn.scene_sampler import without_box

    return without_box(scene, box)


def report(name: str, p: np.ndarray, lab: dict[str, np.ndarray], radius: tuple[float, float]
           ) -> str:
    """One model's line and its per-radius shares."""
    feas = lab["feasible"].astype(bool)
    inf = ~feas

    def share(sel: np.ndarray, t: float) -> float:
        return float(np.mean(p[sel] < t)) if sel.any() else float("nan")

    def med(sel: np.ndarray) -> float:
        return float(np.median(p[sel])) if sel.any() else float("nan")

    lines = [f"{name:44} infeasible {int(inf.sum()):4d}: p<0.1 {share(inf, 0.1):.3f}  "
             f"p<0.5 {share(inf, 0.5):.3f}  p<0.05 {share(inf, 0.05):.3f}  median "
             f"{med(inf):.3f} | feasible {int(feas.sum()):3d}: median {med(feas):.3f} | "
             f"all: p<0.1 {float(np.mean(p < 0.1)):.3f}"]
    edges = np.linspace(radius[0], radius[1], 5)
    parts = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = inf & (lab["radius"] >= lo) & (lab["radius"] < hi + (hi == edges[-1]) * 1e-9)
        parts.append(f"{lo:.2f}-{hi:.2f} m: {share(sel, 0.1):.3f} of {int(sel.sum())}")
    lines.append(f"{'':44} infeasible p<0.1 by radius: " + "; ".join(parts))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", required=True, help="comma-separated checkpoints or names")
    ap.add_argument("--scenes", type=int, default=40)
    ap.add_argument("--seed", type=int, default=9, help="never one used for training")
    ap.add_argument("--radius", default="0.9,1.1", help="lo,hi metres from the base axis")
    ap.add_argument("--labels", type=Path, help="npz that keeps the labels between runs")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    lo, hi = (float(v) for v in args.radius.split(","))
    t0 = time.perf_counter()
    boxes = [fb for i in range(args.scenes) if (fb := far_box(args.seed, i, (lo, hi)))]
    key = np.array([args.seed, args.scenes, lo, hi])
    lab = None
    if args.labels is not None and args.labels.is_file():
        got = dict(np.load(args.labels))
        if np.array_equal(got.pop("key"), key):
            lab = got
    if lab is None:
        lab = label(boxes)
        if args.labels is not None:
            np.savez(args.labels, key=key, **lab)
    t1 = time.perf_counter()
    reasons = dict(zip(*np.unique(lab["reason"][~lab["feasible"].astype(bool)],
                                  return_counts=True), strict=True))
    print(f"{len(boxes)} far boxes (seed {args.seed}, {args.scenes} scenes, {lo}-{hi} m), "
          f"{len(lab['feasible'])} actions, {int((~lab['feasible'].astype(bool)).sum())} "
          f"infeasible {({str(k): int(v) for k, v in reasons.items()})}; labels "
          f"{t1 - t0:.1f} s")
    from learn.calibrate import calibration_of
    from learn.predictor import resolve_model

    for name in args.models.split(","):
        path = resolve_model(name)
        z, meta = logits_of(path, boxes, args.threads)
        if z.shape != lab["feasible"].shape:
            print(f"{name}: {z.size} predictions for {lab['feasible'].size} labels",
                  file=sys.stderr)
            return 1
        cal = calibration_of(meta, path)
        print(report(f"{name} raw", 1.0 / (1.0 + np.exp(-z)), lab, (lo, hi)))
        if not cal.is_identity:
            print(report(f"{name} {cal.describe()}", cal.probabilities(z), lab, (lo, hi)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
