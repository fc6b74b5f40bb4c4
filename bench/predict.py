"""AFP-Net prediction latency on CPU and training throughput; prints a table on stdout.

    python -m bench.predict [--model M] [--engine numpy,torch] [--threads N] [--trials 200]

Uncached: one (scene, box) query with an empty cache = the inputs (the ten exact views of
`geometry.encoding.encode` and, for a model that takes them, the hand clearances of
`geometry.clearance`) + the ResNet encoder + the decoder for its 12 actions; the views, the
clearances and the encoder are also timed alone. Cached: the 12 actions of a (scene, box, pose)
whose latent is in the cache (`AfpPredictor.predict`: key lookup + decoder), and the bare
decoder call. The paper's figures (50 ms with projections, 10 ms with the cached latent) are the
anchors, the goals are 10 ms and 1 ms. Training throughput: images per second through forward,
backward and an Adam step, with batches of 128 labelled actions over the number of distinct
images that real data gives (about 4.5 actions per image, `--actions-per-image`).

Scenes are random scenes of `learn.scene_sampler` (seeded). Without `--model` the default
architecture with random weights is timed (the latency does not depend on the weights).
"""

from __future__ import annotations

import os

# as `learn/__init__.py` does, but before torch is imported here: idle OpenMP threads must not
# spin on a busy machine
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import torch

from geometry.encoding import encode
from geometry.grasp_types import ACTION_ORDER, GRASP_ORDER
from learn import checkpoint
from learn.mirror import recommended
from learn.model import AFPNet, AFPNetConfig, count_parameters
from learn.predictor import AfpPredictor
from learn.scene_sampler import sample_scene

ALL_ACTIONS = [(k, g) for k in ACTION_ORDER for g in GRASP_ORDER]


def timed(fn, trials: int, warmup: int = 5) -> list[float]:
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(trials):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def stats_ms(samples: list[float]) -> tuple[float, float]:
    ms = np.asarray(samples) * 1000.0
    return float(np.median(ms)), float(np.percentile(ms, 90))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", help="checkpoint (default: the default architecture, random "
                                    "weights)")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch threads for the latency part (default 1: a planner's worker)")
    ap.add_argument("--train-threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--scenes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--train-steps", type=int, default=30)
    ap.add_argument("--actions-per-image", type=float, default=4.5)
    ap.add_argument("--engine", default="numpy,torch",
                    help="comma-separated engines to time (learn.engines: numpy, torch)")
    ap.add_argument("--mirror", action=argparse.BooleanOptionalAction, default=None,
                    help="mirror averaging (default: as the checkpoint recommends, i.e. on for "
                         "a model trained with --augment-mirror; off without --model)")
    args = ap.parse_args()

    torch.manual_seed(args.seed)
    if args.model:
        model, meta = checkpoint.load(args.model)
    else:
        model, meta = AFPNet(AFPNetConfig()).eval(), {}
    mirror = recommended(meta) if args.mirror is None else args.mirror
    cfg = model.config
    scenes = [sample_scene(args.seed * 1000 + i) for i in range(args.scenes)]
    cases = [(s, name, s.placements[name]) for s in scenes for name in sorted(s.placements)]
    torch.set_num_threads(args.threads)
    path = args.model
    if path is None:  # the engines read a checkpoint file
        import tempfile

        path = checkpoint.save(model, Path(tempfile.mkdtemp()) / "random.pt")
    for engine in args.engine.split(","):
        print_latency(model, path, engine, cases, mirror, args)
        print()
    if args.train_steps < 1:  # latency only
        return
    print_training_throughput(cfg, args)


def print_latency(model: AFPNet, path, engine: str, cases: list, mirror: bool, args) -> None:
    """Time each row of `latency_rows` (`args.trials` times) with the predictor of `path`
    run by `engine` and print the table."""
    cfg = model.config
    size = cfg.image_size
    pred = AfpPredictor(path, cache_size=4 * len(cases) + 16, mirror=mirror,
                        threads=args.threads, engine=engine)
    rows = latency_rows(pred, cases)
    print(f"AFP-Net CPU latency: {count_parameters(model) / 1e6:.2f} M parameters, widths "
          f"{','.join(map(str, cfg.widths))}, blocks {','.join(map(str, cfg.blocks))}, "
          f"{size}x{size}, engine {engine} (torch {torch.__version__}, numpy "
          f"{np.__version__}), {args.threads} thread(s), "
          f"{len(cases)} (scene, box) cases, {args.trials} trials, mirror averaging "
          f"{'on' if mirror else 'off'}")
    print(f"{'what':<50} {'median ms':>10} {'p90 ms':>8} {'paper ms':>9} {'goal ms':>8}")
    print("-" * 89)
    for name, fn, setup, paper, goal in rows:
        if setup is not None:
            setup()
        med, p90 = stats_ms(timed(fn, args.trials))
        print(f"{name:<50} {med:10.3f} {p90:8.3f} {paper:>9} {goal:>8}")
    info = pred.cache_info()
    print(f"cache after the cached run: {info.size} latents, {info.hits} hits, "
          f"{info.misses} misses")


def latency_rows(pred: AfpPredictor, cases: list) -> list[tuple]:
    """(name, timed call, setup before timing or None, paper ms, goal ms) per table row; the
    calls go round the (scene, box, pose) cases."""
    cfg = pred.config
    size = cfg.image_size
    it = iter(range(10 ** 9))

    def uncached():
        s, box, pose = cases[next(it) % len(cases)]
        pred.clear_cache()
        pred.predict(s, [(box, pose, k, g) for k, g in ALL_ACTIONS])

    def views_only():
        s, box, pose = cases[next(it) % len(cases)]
        encode(s, box, pose, size, cfg.local_extent)

    x1 = pred.images(*cases[0])[None]
    p0 = cases[0][2]
    p1 = np.array([[p0.x, p0.y, p0.z, p0.yaw]], np.float32)
    c1 = None
    if cfg.clearance_dim > 0:
        from geometry.clearance import hand_clearance

        c1 = hand_clearance(*cases[0])[None]

        def clearance_only():
            s, box, pose = cases[next(it) % len(cases)]
            hand_clearance(s, box, pose)

    def encoder_only():
        pred.engine.encode(x1, p1, c1)

    def fill_cache():
        for s, box, pose in cases:
            pred.predict(s, [(box, pose, k, g) for k, g in ALL_ACTIONS])

    def cached():
        s, box, pose = cases[next(it) % len(cases)]
        pred.predict(s, [(box, pose, k, g) for k, g in ALL_ACTIONS])

    z1 = pred.latents(*cases[0][:1], [cases[0][1:]])
    z1 = z1.reshape(-1, z1.shape[-1])  # both latents with mirror averaging

    def decoder_only():
        pred.engine.decode_all(z1)

    return [
        ("uncached: inputs + encoder + decoder, 12 actions", uncached, None, "50", "10"),
        (f"  views only (encode, {cfg.in_channels} channels)", views_only, None, "", ""),
        *([("  hand clearances only (geometry.clearance)", clearance_only, None, "", "")]
          if cfg.clearance_dim > 0 else []),
        ("  encoder only (1 image)", encoder_only, None, "", ""),
        ("cached: predict 12 actions (key + decoder)", cached, fill_cache, "10", "1"),
        ("  decoder only (decode_all, 12 actions)", decoder_only, None, "", ""),
    ]


def print_training_throughput(cfg: AFPNetConfig, args) -> None:
    """Images and actions per second through forward, backward and an Adam step, with one
    thread and with `args.train_threads`."""
    size = cfg.image_size
    n_img = max(1, round(128 / args.actions_per_image))
    print()
    print(f"training throughput, batches of 128 actions over {n_img} images "
          f"(OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}):")
    print(f"{'threads':>7} {'images/s':>9} {'actions/s':>10} {'ms/step':>8}")
    for threads in sorted({1, args.train_threads}):
        torch.set_num_threads(threads)
        train_model = AFPNet(cfg).train()
        opt = torch.optim.Adam(train_model.parameters(), lr=5e-4, weight_decay=1e-4)
        x = torch.rand(n_img, cfg.in_channels, size, size)
        inv = torch.randint(0, n_img, (128,))
        a = torch.randint(0, cfg.n_actions, (128,))
        y = torch.randint(0, 2, (128,)).float()
        poses = torch.rand(n_img, 4) if cfg.pose_dim > 0 else None
        clear = torch.rand(n_img, 24) * 0.15 - 0.05 if cfg.clearance_dim > 0 else None

        def step(m=train_model, o=opt, x=x, inv=inv, a=a, y=y, poses=poses, clear=clear):
            loss = torch.nn.functional.binary_cross_entropy_with_logits(
                m.decode(m.encode(x, poses, clear)[inv], a), y)
            o.zero_grad()
            loss.backward()
            o.step()

        per = statistics.median(timed(step, args.train_steps, warmup=3))
        print(f"{threads:>7} {n_img / per:9.0f} {128 / per:10.0f} {per * 1000:8.1f}")


if __name__ == "__main__":
    main()
