"""Rank the plans of the K* top-k planner by predicted feasibility, verify them in that order.

    python examples/rank_kstar_plans.py [PROBLEM] [K]

PROBLEM is one of domains/pick-place-strips (default swap-2), K the number of plans asked of
K* (default 30; needs `pip install -e ".[planners]"`). K* lists the K cheapest task plans, grasp
variants included; AFP-Net gives each step a p in the state the plan has reached, a plan's
score is the log of the product of its p; the plans are verified by the motion planner best
first, and the first feasible one is printed, then what K*'s own first plan gives.
`afp-pddl plan ... --task-planner kstar` does the same, asking for more plans when all of them
fail.
"""

import sys
from pathlib import Path

from afp_pddl.external.feasibility import PlanFeasibility
from afp_pddl.external.kstar_topk import kstar_topk
from afp_pddl.tamp.predictors import make_predictor
from afp_pddl.tamp.solve import load_problem, verify_plan

FOLDER = Path(__file__).resolve().parents[1] / "domains" / "pick-place-strips"
name = sys.argv[1] if len(sys.argv) > 1 else "swap-2"
k = int(sys.argv[2]) if len(sys.argv) > 2 else 30

problem = load_problem(FOLDER / "domain.pddl", FOLDER / f"{name}.pddl")
feasibility = PlanFeasibility(problem, make_predictor("afpnet", problem.bridge))
top = kstar_topk(FOLDER / "domain.pddl", FOLDER / f"{name}.pddl", k)
plans = [[feasibility.operator(a.split()[0], a.split()[1:]) for a in actions]
         for actions in top.plans]
ranking = feasibility.rank(plans)
print(f"K* gave {len(plans)} plans in {top.time:.1f} s; best and worst by predicted feasibility:")
for rank, (i, log_p) in enumerate(ranking, 1):
    if rank <= 3 or rank > len(ranking) - 2:
        grasps = " ".join(op.args[1] for op in plans[i][::2])
        print(f"  rank {rank:2d}: K* plan {i + 1:2d}, log p {log_p:7.2f}, grasps {grasps}")

for rank, (i, _log_p) in enumerate(ranking, 1):
    check = verify_plan(problem, plans[i], seed=0)
    if check.ok:
        print(f"rank {rank} (K* plan {i + 1}) is feasible:")
        print("\n".join("  " + op.label for op in plans[i]))
        break
    v = check.verdict
    where = f"step {v.failed_index + 1}" if v and v.failed_index is not None else "-"
    print(f"rank {rank} (K* plan {i + 1}) fails at {where}: "
          f"{v.reason.value if v and v.reason else check.symbolic_error}")
else:
    print(f"none of the {len(plans)} plans is feasible: ask K* for more")

if plans and ranking[0][0] != 0:  # what K*'s own order would have verified first
    v = verify_plan(problem, plans[0], seed=0).verdict
    print("K* plan 1, unranked: " + ("feasible" if v and v.ok else
          f"fails at step {v.failed_index + 1}: {v.reason.value}" if v and v.reason else "-"))
