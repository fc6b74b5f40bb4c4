"""Time the geometric core: collision checks, IK, pick/place checks, plan verification, encoding.

Usage: python -m bench.geometry_speed [--seed 0] [--repeats 1] [--budget 0.25]

The scene: a 2 m table, 4 shelves (two in front of the robot, one on each side) and 10 boxes of
4-6 cm section and 6-12 cm height, on the table, on the shelves and under them. Prints one table
(median and 90th percentile per call, milliseconds or microseconds) on stdout. Goals: collision
check <= 30 us; check_pick / check_place <= 50 ms when feasible and <= 300 ms when infeasible;
a 10-step plan verified in <= 1 s; encode at 64x64 <= 2 ms.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from geometry.actions import check_pick, check_place
from geometry.grasp_types import ActionKind, GraspType
from geometry.motion import MotionSettings
from geometry.robot import HOME_Q, LOWER, UPPER
from geometry.scene import Box, Pose, Scene, Surface
from geometry.verify import Step, verify
from geometry.world import World


def bench_scene(seed: int) -> Scene:
    rng = np.random.default_rng(seed)
    table = Surface("table", (0.3, 0.0, -0.025), (2.0, 2.0, 0.05))
    shelves = (
        Surface("shelf_fl", (0.60, 0.30, 0.24), (0.26, 0.26, 0.02)),
        Surface("shelf_fr", (0.60, -0.30, 0.30), (0.26, 0.26, 0.02)),
        Surface("shelf_l", (0.05, 0.60, 0.22), (0.26, 0.26, 0.02)),
        Surface("shelf_r", (0.05, -0.60, 0.26), (0.26, 0.26, 0.02)),
    )
    spots = [  # (surface, x, y)
        ("table", 0.45, 0.0), ("table", 0.55, 0.12), ("table", 0.40, -0.15),
        ("table", 0.62, 0.30), ("table", 0.62, -0.30), ("table", 0.30, 0.35),
        ("shelf_fl", 0.60, 0.30), ("shelf_fr", 0.60, -0.30), ("shelf_l", 0.05, 0.60),
        ("shelf_r", 0.05, -0.60),
    ]
    boxes, placements = [], {}
    tops = {s.name: s.top for s in (table, *shelves)}
    for i, (surf, x, y) in enumerate(spots):
        sx, sy = rng.uniform(0.04, 0.06, size=2)
        sz = rng.uniform(0.06, 0.12) if surf != "table" or i < 3 else rng.uniform(0.06, 0.09)
        b = Box(f"box{i}", (float(sx), float(sy), float(sz)))
        boxes.append(b)
        placements[b.name] = Pose(x, y, tops[surf] + sz / 2, float(rng.uniform(-0.3, 0.3)))
    return Scene(table, shelves, tuple(boxes), (), placements)


def stats(xs) -> tuple[float, float, float, int]:
    """(median, 90th percentile, mean, count)."""
    a = np.asarray(xs, float)
    if a.size == 0:
        return (float("nan"), float("nan"), float("nan"), 0)
    return (float(np.median(a)), float(np.percentile(a, 90)), float(np.mean(a)), int(a.size))


def timed(fn, *a, **kw):
    t = time.perf_counter()
    out = fn(*a, **kw)
    return out, time.perf_counter() - t


def free_targets(scene: Scene, box: Box, rng, n: int) -> list[Pose]:
    """Random upright poses on the table in reach, away from the other boxes."""
    out = []
    while len(out) < n:
        x, y = rng.uniform(0.3, 0.7), rng.uniform(-0.45, 0.45)
        ok = all(np.hypot(x - p.x, y - p.y) > 0.09 for p in scene.placements.values())
        ok = ok and all(np.hypot(x - t.x, y - t.y) > 0.09 for t in out)
        if ok:
            out.append(Pose(float(x), float(y), box.size[2] / 2, float(rng.uniform(-0.5, 0.5))))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--budget", type=float, default=0.25, help="OMPL seconds per action")
    ap.add_argument("--collision-samples", type=int, default=5000)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    scene = bench_scene(args.seed)
    rows: list[tuple] = []
    reasons: dict = {}

    world, t_build = timed(World, scene)
    rows.append(("World(scene) build", *stats([t_build]), "ms"))
    rows += collision_rows(world, rng, args.collision_samples)
    rows.append(ik_row(world, rng))
    pick_rows, feasible_picks = check_pick_rows(world, scene, args, reasons)
    rows += pick_rows
    rows += check_place_rows(world, scene, feasible_picks, rng, args, reasons)
    plan = verified_plan(world, scene, rng, args.budget)
    ver_rows, ver_fail = verify_rows(world, scene, plan, args.budget)
    rows += ver_rows
    world.close()

    try:
        from geometry.encoding import encode
    except ImportError:
        encode = None
    if encode is not None:
        enc_t = []
        for _ in range(300):
            b = scene.boxes[int(rng.integers(len(scene.boxes)))]
            _, dt = timed(encode, scene, b.name, scene.placements[b.name], 64)
            enc_t.append(dt)
        rows.append(("encoding.encode 64x64", *stats(enc_t), "ms"))

    scale = {"us": 1e6, "ms": 1e3}
    print(f"{'what':58s} {'median':>10s} {'p90':>10s} {'mean':>10s} {'n':>6s}")
    for name, med, p90, mean, n, unit in rows:
        k = scale[unit]
        print(f"{name:58s} {med * k:8.2f}{unit} {p90 * k:8.2f}{unit} {mean * k:8.2f}{unit} {n:6d}")
    print(f"infeasible reasons: {dict(sorted(reasons.items()))}", file=sys.stderr)
    print(f"load average at the end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs; "
          f"OMPL budget {args.budget} s per action", file=sys.stderr)
    if ver_fail:
        print(f"verify failures (seed, step, reason): {ver_fail}", file=sys.stderr)
    return 0


def collision_rows(world: World, rng, n: int) -> list[tuple]:
    """Collision checks of random configurations and of configurations near the home pose."""
    rows = []
    qs = rng.uniform(LOWER, UPPER, size=(n, 7))
    near = HOME_Q + rng.normal(0, 0.3, size=(n, 7))
    near = np.clip(near, LOWER, UPPER)
    for label, batch in (("random q", qs), ("near home", near)):
        free_t, all_t = [], []
        for q in batch:
            c, dt = timed(world.collision, q)
            all_t.append(dt)
            if c is None:
                free_t.append(dt)
        rows.append((f"collision check, {label}, all", *stats(all_t), "us"))
        rows.append((f"collision check, {label}, free", *stats(free_t), "us"))
    return rows


def ik_row(world: World, rng) -> tuple:
    """IK of reachable hand poses (the FK of random configurations)."""
    ik_t, ik_ok = [], 0
    for q in rng.uniform(LOWER * 0.9, UPPER * 0.9, size=(200, 7)):
        pos, quat = world.robot.fk(q)
        sol, dt = timed(world.robot.ik, pos, quat, rng)
        ik_t.append(dt)
        ik_ok += sol is not None
    return (f"IK solve, reachable pose ({ik_ok}/200 solved)", *stats(ik_t), "ms")


def check_pick_rows(world: World, scene: Scene, args, reasons: dict
                    ) -> tuple[list[tuple], list]:
    """Picks of every box with every grasp type from HOME_Q: the rows and the feasible picks
    as (box, grasp type, result); the reasons of the infeasible ones are counted in
    `reasons`."""
    pick_f, pick_i = [], []
    feasible_picks = []
    for b in scene.boxes:
        for g in GraspType:
            res, dt = timed(check_pick, world, b.name, g, HOME_Q, seed=args.seed,
                            budget=args.budget)
            (pick_f if res.feasible else pick_i).append(dt)
            if res.feasible:
                feasible_picks.append((b, g, res))
            else:
                reasons[res.reason] = reasons.get(res.reason, 0) + 1
    return [("check_pick feasible", *stats(pick_f), "ms"),
            ("check_pick infeasible", *stats(pick_i), "ms")], feasible_picks


def check_place_rows(world: World, scene: Scene, feasible_picks, rng, args,
                     reasons: dict) -> list[tuple]:
    """Places after each of the first 20 feasible picks, at 4 random table targets."""
    place_f, place_i = [], []
    for b, _g, pick in feasible_picks[:20]:
        world.set_q(pick.q_end)
        world.attach(b.name, pick.grasp)
        try:
            for target in free_targets(scene, b, rng, 4):
                res, dt = timed(check_place, world, b.name, pick.grasp, target, pick.q_end,
                                seed=args.seed, budget=args.budget)
                (place_f if res.feasible else place_i).append(dt)
                if not res.feasible:
                    reasons["place:" + res.reason] = reasons.get("place:" + res.reason, 0) + 1
        finally:
            world.detach(scene.placements[b.name])
    return [("check_place feasible", *stats(place_f), "ms"),
            ("check_place infeasible", *stats(place_i), "ms")]


def verified_plan(world: World, scene: Scene, rng, budget: float) -> list[Step]:
    """A plan of up to 10 steps: boxes in turn, each picked with some type and placed at a
    free table target, every pair chosen so that it verifies (seed 0) from the state the
    previous pairs left."""
    plan: list[Step] = []
    state = None
    cur = dict(scene.placements)
    for b in scene.boxes:
        if len(plan) >= 10:
            break
        done = False
        for g in GraspType:
            for tgt in free_targets(scene.with_placements(cur), b, rng, 4):
                pair = [Step(ActionKind.PICK, b.name, g, cur[b.name]),
                        Step(ActionKind.PLACE, b.name, g, tgt)]
                r = verify(scene.with_placements(cur), pair, start=state, world=world,
                           motion=MotionSettings(budget=budget), first_index=len(plan))
                if r.ok:
                    plan += pair
                    state = r.step_results[-1].state
                    cur[b.name] = tgt
                    done = True
                    break
            if done:
                break
    return plan


def verify_rows(world: World, scene: Scene, plan: list[Step], budget: float
                ) -> tuple[list[tuple], list]:
    """The plan verified 5 times with seed 0 and once with each of seeds 1-5 (the World
    reused): the rows and the failures as (seed, failed step, reason)."""
    rows = []
    ver_t, ver_ok, ver_fail = [], 0, []
    for _ in range(5):
        r, dt = timed(verify, scene, plan, world=world,
                      motion=MotionSettings(seed=0, budget=budget))
        ver_t.append(dt)
        ver_ok += r.ok
    rows.append((f"verify {len(plan)}-step plan, World reused, seed 0 ({ver_ok}/5 ok)",
                 *stats(ver_t), "ms"))
    other_t = []
    for s in range(1, 6):
        r, dt = timed(verify, scene, plan, world=world,
                      motion=MotionSettings(seed=s, budget=budget))
        other_t.append(dt)
        if not r.ok:
            ver_fail.append((s, r.failed_step, r.reason))
    rows.append((f"verify {len(plan)}-step plan, seeds 1-5 ({5 - len(ver_fail)}/5 ok)",
                 *stats(other_t), "ms"))
    return rows, ver_fail


if __name__ == "__main__":
    raise SystemExit(main())
