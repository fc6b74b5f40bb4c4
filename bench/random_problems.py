"""Random TAMP problems of the bundled pick-place domain, for judging weights and searches on
problems that no choice of theirs has seen.

The 20 problems of benchmarks/tamp/ were written by hand, and the default weights and search
settings were chosen on them, so they favour what was chosen. This module draws as many new
problems as asked from the dataset's scene sampler (`learn.scene_sampler`, any `--layout`):
a scene with `boxes + spare` boxes, whose placements become the named poses; the spare boxes
are then taken away, and each remaining box gets a goal pose drawn without replacement from
all the poses (its own start included, so some boxes stay), with at least one box moving.
Only problems that pass the screen are kept (IK alone: every box can be picked and put down
where the goal needs it, for some grasp type), the seeds drawn in turn; most random scenes
have a box out of reach or hemmed in. Whether a plan exists is still not known: an unsolved
problem is a question, not a failure.

    python -m bench.random_problems --out runs/random --count 50 --seed 100 --boxes 3
    python -m bench.tamp --set runs/random/set.yaml --seeds 2 --predictors none,afpnet

Each problem is `random-SEED.pddl` with `random-SEED.scene.yaml` beside it, and `set.yaml` lists
them in the format of benchmarks/tamp/set.yaml (absolute paths), for `bench.tamp --set`. With
several layouts or box counts (`--layout paper,rows --boxes 3,4`), `--count` problems are drawn
for each pair, from the same first seed, each named `LAYOUT-BOXES-SEED`, all in one set file.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from geometry.scene import NamedPose, Scene
from geometry.scene_file import save_scene

ROOT = Path(__file__).resolve().parents[1]
DOMAIN = ROOT / "domains" / "pick-place" / "domain.pddl"


def _support(scene: Scene, name: str) -> str:
    """The surface a placed box stands on (its bottom at the surface's top, its centre over
    the surface's footprint), the table if none."""
    from learn.scene_sampler import _support_of

    return _support_of(scene, scene.box(name), scene.placements[name]).name


def make_problem(seed: int, boxes: int = 3, spare: int = 2, layout: str = "paper",
                 name: str | None = None) -> tuple[str, Scene]:
    """(PDDL problem text, its scene) of one random problem (`name`: the PDDL problem's name,
    random-SEED by default); the same arguments always give the same problem."""
    from learn.scene_sampler import layout_config, sample_scene

    if boxes < 1 or spare < 0:
        raise ValueError(f"need at least one box and no negative spare count, got {boxes}, "
                         f"{spare}")
    full = sample_scene(seed, boxes + spare, layout_config(layout))
    names = [b.name for b in full.boxes]
    poses = tuple(NamedPose(f"p{i}", _support(full, n), full.placements[n].x,
                            full.placements[n].y, full.placements[n].yaw)
                  for i, n in enumerate(names))
    kept = names[:boxes]
    scene = replace(full, boxes=tuple(b for b in full.boxes if b.name in kept), poses=poses,
                    placements={n: full.placements[n] for n in kept},
                    source=f"bench.random_problems seed {seed}")
    rng = np.random.default_rng(seed)
    start = {n: f"p{i}" for i, n in enumerate(kept)}
    while True:
        goal = dict(zip(kept, (poses[i].name for i in rng.permutation(len(poses))[:boxes]),
                        strict=True))
        if goal != start:
            break
    objects = " ".join(kept) + " - box  " + " ".join(p.name for p in poses) + " - pose"
    init = " ".join(f"(at {n} {p})" for n, p in start.items())
    goals = " ".join(f"(at {n} {p})" for n, p in goal.items() if p != start[n]) + " " + \
        " ".join(f"(at {n} {p})" for n, p in goal.items() if p == start[n])
    text = (f"; A random problem: bench.random_problems, seed {seed}, layout {layout}, "
            f"{boxes} boxes, {spare} spare poses.\n"
            f"(define (problem {name or f'random-{seed}'})\n  (:domain pick-place)\n"
            f"  (:objects {objects})\n  (:init (handempty) {init})\n"
            f"  (:goal (and {goals.strip()})))\n")
    return text, scene


def passes_screen(domain: Path, problem: Path) -> bool:
    """Whether the screen (`afp_pddl.tamp.screen`: IK alone, no predictor, no search) leaves
    the problem a relaxed plan; a problem it rejects ends at once with any predictor and says
    nothing about them."""
    from afp_pddl.tamp.screen import screen_task
    from afp_pddl.tamp.solve import load_problem

    tp = load_problem(domain, problem)
    return not screen_task(tp.task, tp.bridge).dead


def write_set(out: Path, first_seed: int, count: int, boxes: int = 3, spare: int = 2,
              layout: str = "paper", screened: bool = True) -> Path:
    """Write `count` problems, from seed `first_seed` on, and their scenes to `out`, and
    `out/set.yaml` listing them; with `screened`, only those that pass the screen, the seeds
    drawn in turn until `count` have (at most 50 times as many tried). The set file's path."""
    return write_sets(out, first_seed, count, [(layout, boxes)], spare, screened, "random")


def write_sets(out: Path, first_seed: int, count: int, kinds: list[tuple[str, int]],
               spare: int = 2, screened: bool = True, prefix: str | None = None) -> Path:
    """`write_set` for each (layout, boxes) of `kinds`, into one folder and one set file; the
    problems are named PREFIX-SEED (`prefix` given, one kind) or LAYOUT-BOXES-SEED."""
    out.mkdir(parents=True, exist_ok=True)
    entries: list[dict] = []
    for layout, boxes in kinds:
        entries += _write_kind(out, first_seed, count, boxes, spare, layout, screened,
                               prefix or f"{layout}-{boxes}")
    path = out / "set.yaml"
    path.write_text("# Random problems of bench.random_problems; whether each has a plan is "
                    "not known.\n" + yaml.safe_dump({"problems": entries}, sort_keys=False),
                    encoding="utf-8")
    return path


def _write_kind(out: Path, first_seed: int, count: int, boxes: int, spare: int, layout: str,
                screened: bool, prefix: str) -> list[dict]:
    entries = []
    seed = first_seed
    while len(entries) < count and seed < first_seed + 50 * count:
        name = f"{prefix}-{seed}"
        text, scene = make_problem(seed, boxes, spare, layout, name)
        problem = out / f"{name}.pddl"
        problem.write_text(text, encoding="utf-8")
        save_scene(scene, out / f"{name}.scene.yaml")
        if screened and not passes_screen(DOMAIN, problem):
            problem.unlink()
            (out / f"{name}.scene.yaml").unlink()
        else:
            entries.append({"name": name, "domain": str(DOMAIN),
                            "problem": str(problem.resolve()), "task": "random",
                            "feasible": True,  # as a question: whether a plan exists is unknown
                            "tests": f"random, layout {layout}, {boxes} boxes, {spare} spare"})
        seed += 1
    return entries


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="folder for the problems")
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--seed", type=int, default=100, help="the first problem's seed")
    ap.add_argument("--boxes", default="3", help="box count, or a comma list of them")
    ap.add_argument("--spare", type=int, default=2, help="free poses besides the starts")
    ap.add_argument("--layout", default="paper",
                    help="the scene sampler's layout (paper, cupboards, reach, rows), or a comma "
                         "list of them")
    ap.add_argument("--all", action="store_true",
                    help="keep the problems the screen rejects too (they end at once)")
    args = ap.parse_args(argv)
    kinds = [(layout, int(b)) for layout in args.layout.split(",") if layout
             for b in args.boxes.split(",") if b]
    path = write_sets(args.out, args.seed, args.count, kinds, args.spare, not args.all,
                      "random" if len(kinds) == 1 else None)
    n = len(yaml.safe_load(path.read_text())["problems"])
    print(f"{n} problems in {args.out}; run them with `python -m bench.tamp --set {path}`")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
