"""Plan a bundled problem from Python and compare predictors on the paper's statistics.

    python examples/plan_from_python.py [PROBLEM] [--seeds N]

PROBLEM is one of domains/pick-place/*.pddl (default reorder-2). Prints each run's plan length
and the Table I columns; the trajectory of the last verified plan goes to trajectory.json in a
temporary directory (its path is printed).
"""

import argparse
import json
import tempfile
from pathlib import Path

from afp_pddl.tamp.solve import load_problem, solve

ROOT = Path(__file__).resolve().parents[1] / "domains" / "pick-place"

ap = argparse.ArgumentParser()
ap.add_argument("problem", nargs="?", default="reorder-2")
ap.add_argument("--seeds", type=int, default=2)
ap.add_argument("--predictors", default="none,oracle")
args = ap.parse_args()

problem = load_problem(ROOT / "domain.pddl", ROOT / f"{args.problem}.pddl")
print(f"{args.problem}: {len(problem.task.operators)} ground actions, "
      f"{len(problem.bridge.boxes)} boxes, {len(problem.bridge.poses)} poses")
for predictor in args.predictors.split(","):
    for seed in range(args.seeds):
        run = solve(problem, predictor=predictor, seed=seed, time_limit=300)
        s = run.result.stats
        print(f"{predictor:>7} seed {seed}: {run.result.status.value}, length {s.plan_length}, "
              f"infeasible task plans {s.infeasible_task_plans}, motion-planning calls "
              f"{s.motion_planning_calls}, expanded {s.expanded_nodes}, "
              f"{s.time_total:.1f} s ({s.time_motion:.1f} s motion)")
if run.solved:
    out = Path(tempfile.mkdtemp()) / "trajectory.json"
    out.write_text(json.dumps(run.trajectory_json()))
    print("last plan:\n" + run.plan_text() + f"trajectory: {out}")
