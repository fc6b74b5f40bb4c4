"""Time the geometric verification of one task plan (a plan file of the problem), per seed.

Usage: python -m bench.verify_plan DOMAIN PROBLEM PLAN [--seeds 4] [--precheck]

Each seed verifies the whole plan in a fresh verifier (no cache), so the rows compare the
verifier itself (motion planning, the clearance checks, the pre-check) on a fixed plan, free of
the search around it. Prints per seed: feasible or the failing step, wall seconds, collision
checks, steps planned, and the median.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from afp_pddl.pddl.plan_io import read_plan
from afp_pddl.tamp.solve import load_problem, plan_operators
from afp_pddl.tamp.verifier import GeometricVerifier
from geometry.motion import MotionSettings


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.verify_plan", description=__doc__)
    ap.add_argument("domain")
    ap.add_argument("problem")
    ap.add_argument("plan", help="an IPC plan file (e.g. the plan a `plan` run printed)")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--precheck", action="store_true",
                    help="check the local parts of every step first, as the search does")
    args = ap.parse_args(argv)
    tp = load_problem(args.domain, args.problem)
    ops = plan_operators(tp, read_plan(args.plan))
    print("| seed | verdict | s | collision checks | steps planned |")
    print("|---|---|---|---|---|")
    times = []
    for seed in range(args.seeds):
        with GeometricVerifier(tp.bridge, MotionSettings(seed=seed), cache=False,
                               precheck=args.precheck) as v:
            n0 = v.world.n_checks
            t0 = time.perf_counter()
            verdict = v.verify(ops)
            times.append(time.perf_counter() - t0)
            what = "feasible" if verdict.ok else f"step {(verdict.failed_index or 0) + 1} " \
                                                  f"{verdict.reason}"
            print(f"| {seed} | {what} | {times[-1]:.3f} | {v.world.n_checks - n0} | "
                  f"{verdict.motion_calls} |")
    print(f"\nmedian {statistics.median(times):.3f} s over {len(times)} seeds", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
