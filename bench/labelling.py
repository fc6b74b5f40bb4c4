"""Labelling throughput of the dataset generator, beside the paper's ~15 hours for 5000 scenes.

    python -m bench.labelling [--scenes 12] [--seed 900] [--workers 1,2] [--image-size 64]
                              [--no-one]

Both runs label the same scenes. 1 worker: scenes labelled in this process
(`learn.labels.label_scene` with the real checks), so the per-check times are exact; K workers:
`learn.generate.generate` on the local process pool into a temporary directory (what
`afp-pddl dataset generate --workers K` does), wall clock; and 1 worker again with
`--place-grasps one` (one grasp type per place target, the paper's protocol) unless --no-one.
"Per core" = scenes / (wall seconds x workers). The machine may be shared: the figures are upper
bounds on the time a quiet core needs. Prints tables on stdout.

The paper (Ait Bouhsain et al., ICRA 2023): 5000 scenes (3000 train, 1000 val, 1000 test) in
"nearly 15 hours" = 10.8 s per scene, at most 12 labels per box (24 per 2-box scene), so
0.45 s per label; its number of cores is not stated, so it is compared here as one core.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

PAPER_SECONDS_PER_SCENE = 15 * 3600 / 5000
PAPER_LABELS_PER_SCENE = 24


def _table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    line = "  ".join(f"{{:<{w}}}" for w in widths)
    out = [line.format(*header), line.format(*("-" * w for w in widths))]
    out += [line.format(*r) for r in rows]
    return "\n".join(out)


def bench_inline(seeds: list[int], image_size: int, place_grasps: str = "all") -> dict:
    from learn.labels import GeometryChecker, label_scene

    checker = GeometryChecker()
    label_scene(seeds[0] - 1, 2, image_size, checker)  # warm-up (imports, first World)
    parts = []
    t0, c0 = time.perf_counter(), time.process_time()
    for s in seeds:
        parts.append(label_scene(s, 2, image_size, checker, place_grasps))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    checker.close()
    return {"wall": wall, "cpu": cpu, "parts": parts}


def bench_pool(seeds_seed: int, n: int, workers: int, image_size: int) -> tuple[float, float]:
    """(wall seconds, CPU seconds per scene in the workers) of a pool run."""
    from learn.backends import LocalBackend
    from learn.generate import GenerateConfig, generate

    cfg = GenerateConfig(scenes=n, seed=seeds_seed, n_boxes=2, image_size=image_size,
                         scenes_per_shard=max(1, n // 2))
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        man = generate(cfg, Path(tmp), LocalBackend(workers), chunk_size=1)
        return time.perf_counter() - t0, man["time"]["cpu_seconds_per_scene"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=12)
    ap.add_argument("--seed", type=int, default=900)
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--no-one", action="store_true",
                    help="skip the extra 1-worker run with --place-grasps one")
    args = ap.parse_args(argv)
    from learn.generate import scene_seed

    seeds = [scene_seed(args.seed, i) for i in range(args.scenes)]
    res = bench_inline(seeds, args.image_size)
    parts = res["parts"]
    n_labels = sum(p.n_labels for p in parts)
    n_items = sum(p.n_items for p in parts)
    labels = np.concatenate([p.label for p in parts])
    actions = np.concatenate([p.action for p in parts])
    reasons = [r for p in parts for r in p.reason]
    secs = np.concatenate([p.check_seconds for p in parts])
    scene_secs = np.array([p.seconds for p in parts])

    rows = []

    def row(name: str, wall: float, workers: int, cpu_per_scene: float | None) -> list[str]:
        per_core = wall * workers / args.scenes
        cpu = "-" if cpu_per_scene is None else (
            f"{cpu_per_scene:.2f} ({PAPER_SECONDS_PER_SCENE / cpu_per_scene:.1f}x)")
        return [name, f"{args.scenes}", f"{wall:.1f}", f"{1 / per_core:.3f}", f"{per_core:.2f}",
                f"{PAPER_SECONDS_PER_SCENE / per_core:.1f}x", cpu]

    rows.append(row(f"1 (inline, {n_labels / args.scenes:.0f} labels/scene)", res["wall"], 1,
                    res["cpu"] / args.scenes))
    for w in [int(x) for x in args.workers.split(",") if x.strip()]:
        if w == 1:
            continue
        wall, cpu = bench_pool(args.seed, args.scenes, w, args.image_size)  # the same scenes
        rows.append(row(f"{w} (process pool)", wall, w, cpu))
    if not args.no_one:
        one = bench_inline(seeds, args.image_size, "one")
        n_one = sum(p.n_labels for p in one["parts"])
        rows.append(row(f"1, place-grasps one ({n_one / args.scenes:.0f} labels/scene)",
                        one["wall"], 1, one["cpu"] / args.scenes))
    rows.append(["paper (~24 labels/scene)", "5000", f"{15 * 3600}",
                 f"{1 / PAPER_SECONDS_PER_SCENE:.3f}", f"{PAPER_SECONDS_PER_SCENE:.2f}", "1.0x",
                 "-"])
    print(f"Labelling throughput ({args.scenes} scenes of 2 boxes, {args.image_size} px, "
          f"seeds {seeds[0]}..); load average at the end {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores")
    print(_table(["workers", "scenes", "wall s", "scenes/s/core", "wall s/scene/core",
                  "vs paper", "CPU s/scene (vs paper)"], rows))
    print("CPU s/scene: CPU time of the labelling process(es) per scene, what a core that is "
          "not shared needs;\nthe wall figures include waiting for the cores of a busy machine.")
    print()
    per_label = res["wall"] / n_labels
    paper_label = PAPER_SECONDS_PER_SCENE / PAPER_LABELS_PER_SCENE
    print(_table(["", "ours (1 worker)", "paper"], [
        ["labels per scene", f"{n_labels / args.scenes:.1f}", f"<= {PAPER_LABELS_PER_SCENE}"],
        ["images per scene", f"{n_items / args.scenes:.1f}", "-"],
        ["s per label", f"{per_label * 1e3:.0f} ms",
         f"{paper_label * 1e3:.0f} ms ({paper_label / per_label:.1f}x)"],
        ["s per scene median / max", f"{np.median(scene_secs):.2f} / {scene_secs.max():.2f}",
         f"{PAPER_SECONDS_PER_SCENE:.1f} (mean)"],
        ["feasible share", f"{labels.mean():.1%}", "-"],
        ["feasible share picks / places",
         f"{labels[actions < 6].mean():.1%} / {labels[actions >= 6].mean():.1%}", "-"],
    ]))
    print()
    print_time_split(actions, reasons, secs, labels, res["wall"])
    return 0


def print_time_split(actions: np.ndarray, reasons: list[str], secs: np.ndarray,
                     labels: np.ndarray, wall: float) -> None:
    """Print where the labelling time goes: per kind of check and outcome, and the checks'
    share of the wall time."""
    groups: dict[tuple[str, str], list[float]] = defaultdict(list)
    for a, r, t in zip(actions, reasons, secs, strict=False):
        groups[("pick" if a < 6 else "place", r or "feasible")].append(float(t))
    n_inf = int((labels == 0).sum())
    rows = []
    for (kind, reason), ts in sorted(groups.items()):
        share = f"{len(ts) / n_inf:.1%}" if reason != "feasible" and n_inf else "-"
        rows.append([kind, reason, str(len(ts)), share, f"{np.median(ts) * 1e3:.0f}",
                     f"{np.mean(ts) * 1e3:.0f}", f"{np.sum(ts):.1f}"])
    print("Where the time goes (per check, 1 worker); share = of the infeasible labels")
    print(_table(["kind", "outcome", "n", "share", "median ms", "mean ms", "total s"], rows))
    check_total = float(secs.sum())
    print(f"checks {check_total:.1f} s of {wall:.1f} s "
          f"({check_total / wall:.0%}); the rest: scene sampling, World, encoding")


if __name__ == "__main__":
    sys.exit(main())
