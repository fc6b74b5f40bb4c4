"""`afp-pddl dataset generate` and `afp-pddl dataset show`: labelled training data for AFP-Net.

`generate --scenes N --seed S --out DIR` samples N random scenes (scene i has seed
S * 1000000 + i), labels every box's picks and places with the real action checks, and writes
shards and `manifest.json` to DIR (see `learn.generate`). A progress bar with the rate in
scenes/s goes to stderr; Ctrl-C stops cleanly, keeping every finished shard, and the same
command run again resumes where it stopped. `--backend ray [--address A]` runs the labelling on
a Ray cluster (or a local Ray instance) with the same results. stdout gets a short summary.

`show DIR [--out DIR2]` checks every shard against the manifest (size and SHA-256; exit 2
naming each damaged or missing shard), prints the manifest's summary (counts, class balance,
reasons, per action and per placement type, timing) on stdout and writes a few sample encodings
as contact sheets (`sample-*.png`) to DIR2 (default: DIR).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.outputs import check_output
from geometry.errors import InputError, Location

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    ds = subparsers.add_parser("dataset", help="generate and inspect labelled training data",
                               description="Generate and inspect AFP-Net training data.")
    sub = ds.add_subparsers(dest="dataset_command", metavar="SUBCOMMAND", required=True)

    gen = sub.add_parser(
        "generate", help="sample and label random scenes into a dataset directory",
        description="Sample random scenes, label their pick and place actions with the motion "
                    "checks, and write shards and a manifest. Rerun the same command to resume "
                    "an interrupted run.")
    gen.add_argument("--scenes", type=int, required=True, metavar="N", help="number of scenes")
    gen.add_argument("--seed", type=int, required=True, metavar="S",
                     help="dataset seed (scene i gets seed S*1000000+i; use other seeds for "
                          "validation and test sets)")
    gen.add_argument("--out", type=Path, required=True, metavar="DIR", help="dataset directory")
    gen.add_argument("--workers", type=int, default=None, metavar="K",
                     help="parallel workers (default: all CPU cores; for ray: all of the "
                          "cluster's)")
    gen.add_argument("--backend", choices=("local", "ray"), default="local",
                     help="local process pool (default) or Ray")
    gen.add_argument("--address", metavar="A",
                     help="Ray cluster address (e.g. ray://head:10001 or auto); default: start "
                          "a local Ray instance")
    gen.add_argument("--boxes", type=int, default=2, metavar="B",
                     help="boxes per scene (default 2; 5 for the generalisation test set)")
    gen.add_argument("--image-size", type=int, default=64, metavar="PX",
                     help="encoding size in pixels (default 64)")
    gen.add_argument("--scenes-per-shard", type=int, default=50, metavar="P",
                     help="scenes per shard file (default 50)")
    gen.add_argument("--place-grasps", choices=("all", "one"), default="all",
                     help="label every graspable grasp type per place target (default), or one "
                          "drawn per target (the paper's 12 labels per box; faster)")
    gen.add_argument("--local-extent", type=float, default=0.0, metavar="M",
                     help="add 10 channels zoomed on the box: the same views of the cube of "
                          "half-extent M metres around it (0.32: 1 cm a pixel at 64 px; "
                          "default 0: the paper's 10 channels)")
    gen.add_argument("--layout", default="paper", metavar="NAME",
                     help="scene distribution (learn.scene_sampler.LAYOUTS): paper, the paper's "
                          "random scenes (default); cupboards, with stacked shelves and "
                          "boxes under them on lower shelves; reach, with boxes from the "
                          "robot's base out to 1.2 m, beyond the arm's reach; or rows, with a "
                          "tight row of boxes on a tray, often under a rack's upper level, and "
                          "boxes under plates just above their tops")
    gen.add_argument("--chunk", type=int, default=2, metavar="C",
                     help="scenes per task (default 2)")
    gen.set_defaults(func=run_generate)

    rec = sub.add_parser("reencode", help="give a labelled dataset another image encoding, or "
                                          "add the hand clearances",
                         description="Re-create every image of a dataset from its scene seeds "
                                     "with another image size or local zoom, keeping its "
                                     "labels (no action is checked again). The result is the "
                                     "dataset that `dataset generate` with those options "
                                     "writes.")
    rec.add_argument("data", type=Path, metavar="DIR", help="the labelled dataset")
    rec.add_argument("--out", type=Path, required=True, metavar="DIR")
    rec.add_argument("--image-size", type=int, metavar="PX", help="default: the dataset's")
    rec.add_argument("--local-extent", type=float, metavar="M",
                     help="half-extent of the zoomed channels (0: none; default: the dataset's)")
    rec.add_argument("--workers", type=int, default=None, metavar="K",
                     help="parallel workers (default: all CPU cores)")
    rec.set_defaults(func=run_reencode)

    show = sub.add_parser("show", help="summarise a dataset and draw a few samples",
                          description="Print a dataset's manifest summary and write contact "
                                      "sheets of a few samples.")
    show.add_argument("data", type=Path, metavar="DIR")
    show.add_argument("--out", type=Path, metavar="DIR",
                      help="where the sample pictures go (default: the dataset directory)")
    show.add_argument("--samples", type=int, default=4, metavar="N",
                      help="number of sample pictures (default 4)")
    show.set_defaults(func=run_show)


def run_reencode(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from learn.backends import make_backend
    from learn.reencode import reencode

    check_output("--out", args.out, directory=True)
    backend = make_backend("local", workers=args.workers, address=None)
    bar = None

    def progress(n: int) -> None:
        nonlocal bar
        if bar is None:  # only once the source has been read and checked
            bar = tqdm(unit="scene", desc="encoding", file=sys.stderr, dynamic_ncols=True)
        bar.update(n)

    try:
        manifest = reencode(args.data, args.out, args.image_size, args.local_extent, backend,
                            progress=progress)
    finally:
        if bar is not None:
            bar.close()
        backend.close()
    cfg = manifest["config"]
    print(f"{args.out}: {manifest['counts']['items']} images re-encoded at "
          f"{cfg['image_size']} px, local zoom {cfg.get('local_extent', 0.0):g} m; labels "
          f"of {args.data} kept")
    return ExitCode.OK


def run_generate(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from learn.backends import make_backend
    from learn.generate import GenerateConfig, generate

    cfg = GenerateConfig(scenes=args.scenes, seed=args.seed, n_boxes=args.boxes,
                         image_size=args.image_size, scenes_per_shard=args.scenes_per_shard,
                         place_grasps=args.place_grasps, local_extent=args.local_extent,
                         layout=args.layout)
    cfg.validate()
    if args.chunk < 1:
        raise InputError(f"--chunk must be at least 1, got {args.chunk}", key="chunk")
    check_output("--out", args.out, directory=True)
    backend = make_backend(args.backend, workers=args.workers, address=args.address)
    bar = None

    def progress(n: int) -> None:
        nonlocal bar
        if bar is None:  # the first call reports the scenes already on disk
            bar = tqdm(total=cfg.scenes, initial=n, unit="scene", desc="labelling",
                       file=sys.stderr, dynamic_ncols=True, smoothing=0.05,
                       bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} "
                                  "[{elapsed}<{remaining}, {rate_noinv_fmt}]")
        else:
            bar.update(n)

    try:
        manifest = generate(cfg, args.out, backend, chunk_size=args.chunk, progress=progress)
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
        done = len(list(Path(args.out).glob("shard-*.npz")))
        print(f"interrupted: {done} of {cfg.n_shards} shards are finished and kept in "
              f"{args.out}; run the same command again to finish the rest", file=sys.stderr)
        return ExitCode.INTERRUPTED
    finally:
        if bar is not None:
            bar.close()
        backend.close()
    c, t = manifest["counts"], manifest["time"]
    rate = manifest["rate"]["scenes_per_second_per_core"]
    print(f"{args.out}: {c['scenes']} scenes, {c['items']} images, {c['labels']} labels "
          f"({manifest['balance']['feasible_fraction']:.1%} feasible); "
          f"{t['last_run_scenes']} scenes labelled in {t['last_run_wall_seconds']:.1f} s"
          + (f", {rate:.3g} scenes/s per core" if rate else ""))
    return ExitCode.OK


def _pct(n: int, d: int) -> str:
    return f"{n / d:.1%}" if d else "-"


def summary_lines(directory: Path) -> list[str]:
    """The text that `dataset show` prints."""
    from learn.dataset import breakdown, read_manifest

    man = read_manifest(directory)
    cfg = man.get("config", {})
    info = breakdown(directory)
    s = info["summary"]
    seeds = man.get("scene_seeds", {})
    n_shards = len(list(Path(directory).glob("shard-*.npz")))
    lines = [(f"dataset {directory}: {'complete' if man.get('complete') else 'INCOMPLETE'}, "
              f"{n_shards} of {man.get('n_shards', '?')} shards")]
    lines.append(f"  generator        {man.get('generator', '?')} "
                 f"v{cfg.get('generator_version', '?')} (sampler "
                 f"v{cfg.get('sampler_version', '?')}, labels v{cfg.get('labels_version', '?')})")
    lines.append(f"  seed             {cfg.get('seed', '?')} (scene seeds "
                 f"{seeds.get('first', '?')}..{seeds.get('last', '?')}, "
                 f"{seeds.get('rule', '?')})")
    lines.append(f"  scenes           {man.get('counts', {}).get('scenes', '?')} with "
                 f"{cfg.get('n_boxes', '?')} boxes; images {cfg.get('image_size', '?')} px")
    lines.append(f"  images (items)   {man.get('counts', {}).get('items', '?')}")
    lines.append(f"  labels           {s['labels']}: {s['feasible']} feasible "
                 f"({_pct(s['feasible'], s['labels'])}), {s['infeasible']} infeasible")
    lines.append(f"  picks / places   {s['picks']} ({s['pick_feasible_fraction']:.1%} "
                 f"feasible) / {s['places']} ({s['place_feasible_fraction']:.1%} feasible)")
    lines.append("reasons of the infeasible labels")
    for name, v in sorted(s["reasons"].items(), key=lambda kv: -kv[1]["count"]):
        lines.append(f"  {name:<20} {v['count']:>8}  {v['share']:.1%}")
    lines.append("per action            n  feasible")
    for (kind, grasp), (n, f) in info["per_action"].items():
        lines.append(f"  {kind:<5} {grasp:<7} {n:>8}  {_pct(f, n):>7}")
    lines.append("places per target placement type")
    for kind, (n, f) in info["per_placement"].items():
        lines.append(f"  {kind:<13} {n:>8}  {_pct(f, n):>7}")
    t, r = man.get("time", {}), man.get("rate", {})
    if t:
        per = t.get("seconds_per_scene_per_core")
        lines.append(
            f"time             {t.get('labelling_seconds', 0):.1f} s of labelling for "
            f"{t.get('timed_scenes', 0)} scenes" + (f" = {per:.2f} s per scene per core" if per
                                                     else ""))
        if t.get("cpu_seconds_per_scene"):
            lines.append(f"  CPU              {t['cpu_seconds_per_scene']:.2f} s per scene (the "
                         f"labelling processes' own CPU time)")
        if r.get("scenes_per_second"):
            lines.append(f"  last run         {t.get('last_run_scenes')} scenes in "
                         f"{t.get('last_run_wall_seconds', 0):.1f} s = "
                         f"{r['scenes_per_second']:.3g} scenes/s on "
                         f"{t.get('last_run_workers')} {t.get('last_run_backend')} worker(s)")
    return lines


def write_samples(directory: Path, out: Path, n: int) -> list[Path]:
    """Contact sheets of `n` samples from the first shard: pick and place items alternately,
    each titled with its scene, box, kind and labelled actions."""
    import numpy as np

    from geometry.grasp_types import GRASP_ORDER
    from geometry.render import contact_sheet
    from learn.dataset import read_shard, shard_paths
    from learn.labels import ITEM_PICK
    from learn.scene_sampler import PLACEMENT_ORDER

    paths = shard_paths(directory)
    if not paths or n <= 0:
        return []
    data = read_shard(paths[0])
    picks = np.flatnonzero(data["item_kind"] == ITEM_PICK)
    places = np.flatnonzero(data["item_kind"] != ITEM_PICK)
    chosen: list[int] = []
    for pool, k in ((picks, (n + 1) // 2), (places, n // 2)):
        if len(pool) and k:
            chosen += [int(pool[i]) for i in np.linspace(0, len(pool) - 1, k).astype(int)]
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for j, it in enumerate(dict.fromkeys(chosen)):
        rows = np.flatnonzero(data["item"] == it)
        acts = []
        for r in rows:
            a = int(data["action"][r])
            acts.append(f"{GRASP_ORDER[a % 6].value}{'+' if data['label'][r] else '-'}")
        kind = "pick" if data["item_kind"][it] == ITEM_PICK else (
            f"place ({PLACEMENT_ORDER[int(data['item_placement'][it])].value})")
        title = (f"scene {int(data['item_scene'][it])} box b{int(data['item_box'][it])} {kind}: "
                 + (" ".join(acts) or "no labels"))
        path = out / f"sample-{j}.png"
        contact_sheet(data["images"][it].astype(np.float32) / 255.0, path, title=title)
        written.append(path)
    return written


def _check_shards(directory: Path) -> None:
    """InputError naming every damaged or missing shard; a note on stderr when the shards have
    no checksums to check (`learn.shard_check`)."""
    from learn.dataset import check_shards, read_manifest

    check = check_shards(directory, read_manifest(directory))
    check.raise_if_damaged()
    note = check.unchecked_note()
    if note:
        print(f"note: {note}", file=sys.stderr)


def run_show(args: argparse.Namespace) -> int:
    directory = args.data
    if not directory.is_dir():
        raise InputError("expected a dataset directory", Location(str(directory)))
    check_output("--out", args.out, directory=True)
    _check_shards(directory)
    for line in summary_lines(directory):
        print(line)
    for path in write_samples(directory, args.out or directory, args.samples):
        print(f"wrote {path}")
    return ExitCode.OK
