"""Time the classifier's input encoding (geometry.encoding): views, masks, encode, one-hot.

Usage: python -m bench.views [--repeats 2000] [--seed 0] [--sizes 32 64 128]

The scene: the table, 4 shelves and 10 boxes, sampled with the seed and checked with
`validate_placements` (boxes on the table and on the shelves, some under them). Prints a table
of the median and 90th percentile per call, in microseconds. Goal: encode <= 2 ms at 64 x 64.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from geometry.encoding import action_onehot, encode, object_masks, scene_views
from geometry.grasp_types import ActionKind, GraspType
from geometry.scene import Box, NamedPose, Pose, Scene, Surface
from geometry.scene_file import validate_placements


def bench_scene(seed: int, n_shelves: int = 4, n_boxes: int = 10) -> Scene:
    rng = np.random.default_rng(seed)
    table = Surface("table", (0.0, 0.0, -0.025), (2.0, 2.0, 0.05))
    shelves = []
    for i in range(n_shelves):
        a = 2 * math.pi * i / n_shelves + rng.uniform(-0.3, 0.3)
        r, z = rng.uniform(0.45, 0.7), rng.uniform(0.2, 0.45)
        shelves.append(Surface(f"shelf{i}", (r * math.cos(a), r * math.sin(a), z),
                               (0.3, 0.5, 0.02), a))
    scene = Scene(table=table, surfaces=tuple(shelves))
    boxes: list[Box] = []
    placements: dict[str, Pose] = {}
    while len(boxes) < n_boxes:
        box = Box(f"b{len(boxes)}", tuple(rng.uniform(0.03, 0.07, 2)) + (rng.uniform(0.06, 0.15),))
        surface = scene.all_surfaces()[rng.integers(len(scene.all_surfaces()))]
        u, v = rng.uniform(-0.5, 0.5, 2) * np.array(surface.size[:2]) * 0.8
        x, y = surface.to_world(u, v)
        if math.hypot(x, y) > 0.85 or math.hypot(x, y) < 0.25:
            continue
        pose = NamedPose("p", surface.name, x, y, rng.uniform(-math.pi, math.pi))
        trial = Scene(table, tuple(shelves), (*boxes, box), (), placements)
        trial = trial.with_placements({**placements, box.name: trial.resolve(pose, box)})
        if not validate_placements(trial):
            boxes.append(box)
            placements = dict(trial.placements)
    return Scene(table, tuple(shelves), tuple(boxes), (), placements)


def timeit(fn, repeats: int) -> tuple[float, float]:
    fn()  # warm up
    samples = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples[i] = time.perf_counter() - t0
    return float(np.median(samples)) * 1e6, float(np.percentile(samples, 90)) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sizes", type=int, nargs="+", default=[32, 64, 128])
    args = parser.parse_args()
    scene = bench_scene(args.seed)
    name, pose = next(iter(scene.placements.items()))
    print(f"scene: table + {len(scene.surfaces)} shelves, {len(scene.placements)} boxes "
          f"(seed {args.seed}); {args.repeats} repeats")
    print(f"{'operation':<28} {'size':>5} {'median us':>10} {'p90 us':>10}")
    for size in args.sizes:
        rows = [
            ("scene_views (5 channels)", lambda n=size: scene_views(scene, n)),
            ("object_masks (5 channels)", lambda n=size: object_masks(scene, name, pose, n)),
            ("encode (10 channels)", lambda n=size: encode(scene, name, pose, n)),
        ]
        for label, fn in rows:
            med, p90 = timeit(fn, args.repeats if size <= 64 else max(args.repeats // 4, 10))
            print(f"{label:<28} {size:>5} {med:>10.1f} {p90:>10.1f}")
    med, p90 = timeit(lambda: action_onehot(ActionKind.PLACE, GraspType.LEFT), args.repeats)
    print(f"{'action_onehot (12)':<28} {'-':>5} {med:>10.1f} {p90:>10.1f}")


if __name__ == "__main__":
    main()
