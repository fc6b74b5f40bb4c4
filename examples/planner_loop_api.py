"""A symbolic planner of your own, with the feasibility bridge inside its loop.

    python examples/planner_loop_api.py [PROBLEM] [--predictor afpnet|oracle|none]

A best-first search over PDDL atoms (its own successor function for the pick/place domain)
asks `FeasibilityBridge.predict` for p of each child action, tries likely-feasible actions
first (key: depth + unsatisfied goals, then -log p of the plan so far), and sends each plan
that reaches the goal to `verify`; a plan that fails there is dropped and the search goes on.
PROBLEM is one of domains/pick-place/*.pddl (default reorder-2).
"""

import argparse
import heapq
import math
from pathlib import Path

from afp_pddl import FeasibilityBridge

ROOT = Path(__file__).resolve().parents[1] / "domains" / "pick-place"
ap = argparse.ArgumentParser()
ap.add_argument("problem", nargs="?", default="reorder-2")
ap.add_argument("--predictor", default="afpnet")
args = ap.parse_args()

fb = FeasibilityBridge.open(ROOT / "domain.pddl", ROOT / f"{args.problem}.pddl",
                            predictor=args.predictor)
# What the planner's own PDDL parser would give it: objects, initial atoms, goal atoms.
pddl = fb.problem.problem
boxes = [o.name for o in pddl.objects if "box" in o.types]
poses = [o.name for o in pddl.objects if "pose" in o.types]
grasps = [c.name for c in fb.problem.domain.constants]


def text(atom):
    return f"({' '.join([atom.predicate, *(t.name for t in atom.args)])})"


init = frozenset(text(a) for a in pddl.init)
goal = {text(a) for a in pddl.goal.parts}


def successors(state):
    """(action, next state) for every applicable pick and place."""
    held = [a for a in state if a.startswith("(holding ")]
    free = [p for p in poses if not any(a.endswith(f" {p})") for a in state)]
    for a in sorted(state):
        if a.startswith("(at ") and not held:
            _, b, p = a[1:-1].split()
            for g in grasps:
                yield (f"(pick {b} {g} {p})",
                       state - {a, "(handempty)"} | {f"(holding {b} {g})"})
    for a in held:
        _, b, g = a[1:-1].split()
        for p in free:
            yield f"(place {b} {g} {p})", state - {a} | {f"(at {b} {p})", "(handempty)"}


queue, tie, tried = [(len(goal - init), 0.0, 0, init, [])], 0, 0
while queue:
    _, neg_log_p, _, state, plan = heapq.heappop(queue)
    if goal <= state:
        tried += 1
        verdict = fb.verify(plan, seed=0)
        print(f"plan {tried}: {len(plan)} steps, p = {math.exp(-neg_log_p):.3f}, "
              + ("feasible" if verdict.feasible else
                 f"infeasible at step {verdict.failed_step}: {verdict.reason}"))
        if verdict.feasible:
            print("\n".join(plan))
            break
        continue
    children = list(successors(state))
    if len(plan) >= 2 * len(boxes) + 2 or not children:
        continue
    ps = fb.predict(sorted(state), [a for a, _ in children])
    for (action, nxt), p in zip(children, ps, strict=True):
        tie += 1
        cost = len(plan) + 1 + len(goal - nxt)
        heapq.heappush(queue, (cost, neg_log_p - math.log(max(p, 1e-9)), tie, nxt,
                               plan + [action]))
fb.close()
