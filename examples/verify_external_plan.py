"""Check a plan written by another planner (any IPC-format plan file) geometrically.

    python examples/verify_external_plan.py [PLAN]

Without PLAN it writes a plausible-looking plan for Reorder-2 that a purely symbolic planner
could produce (a top grasp of a box under a shelf) and shows where and why it fails; the same
check is `afp-pddl verify DOMAIN PROBLEM PLAN`.
"""

import sys
import tempfile
from pathlib import Path

from afp_pddl.pddl.plan_io import read_plan
from afp_pddl.tamp.solve import load_problem, plan_operators, verify_plan

ROOT = Path(__file__).resolve().parents[1] / "domains" / "pick-place"

if len(sys.argv) > 1:
    plan_file = Path(sys.argv[1])
else:
    plan_file = Path(tempfile.mkdtemp()) / "symbolic.plan"
    plan_file.write_text("(pick red top-x a-low-1)\n(place red top-x b-up-1)\n"
                         "(pick green front a-up-1)\n(place green front b-low-1)\n"
                         "; cost = 4 (unit cost)\n")

problem = load_problem(ROOT / "domain.pddl", ROOT / "reorder-2.pddl")
ops = plan_operators(problem, read_plan(plan_file))
check = verify_plan(problem, ops, seed=0)
if check.symbolic_error:
    print(f"not even symbolically valid: {check.symbolic_error}")
elif check.ok:
    print(f"feasible: every one of the {len(ops)} steps was verified by the motion planner")
else:
    k = check.verdict.failed_index
    print(f"infeasible at step {k + 1} {ops[k].label}: {check.verdict.reason} "
          f"({check.verdict.detail})")
