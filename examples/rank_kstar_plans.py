"""Rank the plans of the K* top-k planner by predicted feasibility, verify them in that order.

    python examples/rank_kstar_plans.py [PROBLEM] [K]

PROBLEM is one of domains/pick-place-strips (default swap-2), K the number of plans asked of
K* (default 30; needs `pip install -e ".[planners]"`). K* lists the K cheapest task plans, grasp
variants included, as PDDL text; the feasibility bridge (`afp_pddl.FeasibilityBridge`) scores
each by AFP-Net (log of the product of each step's p, in the state the plan has reached) and
ranks them; the motion planner verifies them best first, and the first feasible one is
printed, then what K*'s own first plan gives. `afp-pddl plan ... --task-planner kstar` does the
same inside the planner, asking for more plans when all of them fail.
"""

import sys
from pathlib import Path

from afp_pddl import FeasibilityBridge
from afp_pddl.external.kstar_topk import kstar_topk

FOLDER = Path(__file__).resolve().parents[1] / "domains" / "pick-place-strips"
name = sys.argv[1] if len(sys.argv) > 1 else "swap-2"
k = int(sys.argv[2]) if len(sys.argv) > 2 else 30
domain, problem = FOLDER / "domain.pddl", FOLDER / f"{name}.pddl"

top = kstar_topk(domain, problem, k)
plans = [[f"({action})" for action in actions] for actions in top.plans]
with FeasibilityBridge.open(domain, problem, predictor="afpnet") as fb:
    ranking = fb.rank(plans)
    print(f"K* gave {len(plans)} plans in {top.time:.1f} s; best and worst by predicted "
          "feasibility:")
    for rank, i in enumerate(ranking.order, 1):
        if rank <= 3 or rank > len(plans) - 2:
            grasps = " ".join(step.split()[2] for step in plans[i][::2])
            print(f"  rank {rank:2d}: K* plan {i + 1:2d}, log p "
                  f"{max(ranking.scores[i].log_p, -99):7.2f}, grasps {grasps}")

    for rank, i in enumerate(ranking.order, 1):
        verdict = fb.verify(plans[i], seed=0)
        if verdict.feasible:
            print(f"rank {rank} (K* plan {i + 1}) is feasible:")
            print("\n".join("  " + step for step in plans[i]))
            break
        print(f"rank {rank} (K* plan {i + 1}) fails at step {verdict.failed_step + 1}: "
              f"{verdict.reason.value if verdict.reason else verdict.detail}")
    else:
        print(f"none of the {len(plans)} plans is feasible: ask K* for more")

    if plans and ranking.order[0] != 0:  # what K*'s own order would have verified first
        v = fb.verify(plans[0], seed=0)
        print("K* plan 1, unranked: " + ("feasible" if v.feasible else
              f"fails at step {v.failed_step + 1}: {v.reason.value if v.reason else v.detail}"))
