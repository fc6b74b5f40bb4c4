"""How often grasp repair turns a symbolic planner's plan into a geometrically feasible one.

    python -m bench.repair [--problems reorder-5,unpack-5,swap-5] [--seeds 5] [--budget S]

For each bundled problem, the classical planner (no geometry) gives a task plan; each seed then
draws the grasp of every pick/place pair uniformly (the pair kept consistent), as a planner
that knows nothing of geometry would. The table counts how many of those plans the motion
planner verifies as they are, and after `FeasibilityBridge.repair` with AFP-Net (the default
weights), with the time of repair and of verifying the repaired plan (verifier seed 0).
"""

from __future__ import annotations

import argparse
import random
import time
from pathlib import Path

from afp_pddl.planning.planner import plan as classical_plan
from afp_pddl.tamp.feasibility_api import FeasibilityBridge
from geometry.motion import DEFAULT_BUDGET

ROOT = Path(__file__).resolve().parents[1] / "domains" / "pick-place"


def blind_grasps(steps: list[list[str]], grasps: list[str], rng: random.Random) -> list[str]:
    """The plan with a random grasp per pick, the same for the place that follows it."""
    held: dict[str, str] = {}
    out = []
    for name, box, _grasp, pose in steps:
        if name == "pick":
            held[box] = rng.choice(grasps)
        out.append(f"({name} {box} {held[box]} {pose})")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", default="reorder-5,unpack-5,swap-5")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--budget", type=float, default=DEFAULT_BUDGET)
    args = ap.parse_args()
    print("| problem | plans | feasible as drawn | feasible after repair | steps changed | "
          "repair (s) | verify repaired (s) |")
    print("|---|---|---|---|---|---|---|")
    for name in args.problems.split(","):
        domain, problem = ROOT / "domain.pddl", ROOT / f"{name}.pddl"
        symbolic = classical_plan(domain, problem)
        steps = [[op.name, *op.args] for op in symbolic.plan or []]
        before = after = changed = 0
        t_repair = t_verify = 0.0
        with FeasibilityBridge.open(domain, problem) as fb:
            grasps = sorted(fb.problem.bridge.binding.grasps)
            for seed in range(args.seeds):
                plan = blind_grasps(steps, grasps, random.Random(seed))
                before += fb.verify(plan, budget=args.budget).feasible
                t0 = time.perf_counter()
                fixed = fb.repair(plan)
                t1 = time.perf_counter()
                after += fb.verify(list(fixed.plan), budget=args.budget).feasible
                t_repair += t1 - t0
                t_verify += time.perf_counter() - t1
                changed += len(fixed.changed)
        n = args.seeds
        print(f"| {name} | {n} | {before} | {after} | {changed / n:.1f} of {len(steps)} | "
              f"{t_repair / n:.2f} | {t_verify / n:.2f} |", flush=True)


if __name__ == "__main__":
    main()
