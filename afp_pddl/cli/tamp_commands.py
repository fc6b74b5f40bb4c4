"""`afp-pddl plan` for problems with a scene (task and motion planning), and `afp-pddl verify`.

`plan DOMAIN PROBLEM` plans symbolically when the problem has no scene; when it has one (the
sidecar `PROBLEM.scene.yaml` or `--scene`), it runs the TAMP search: the plan that the motion
planner verified goes to stdout in IPC format, the statistics table to stderr, and `--out`,
`--trajectory`, `--stats` and `--render` write files. Exit codes: 0 plan found, 1 no plan,
2 bad input, 3 time or node limit.

`verify DOMAIN PROBLEM PLAN` checks a plan file from any planner: symbolically, then
geometrically; it reports the first infeasible step and why. Exit 0 feasible, 1 infeasible,
2 bad input.
"""

from __future__ import annotations

import argparse
import math
import sys

from afp_pddl.errors import InputError, Location
from afp_pddl.tamp.binding import default_scene_path
from afp_pddl.tamp.predictors import PREDICTORS
from afp_pddl.tamp.search import CLASSIFIER_FEASIBILITY_WEIGHT

EXIT_OK, EXIT_NO_PLAN, EXIT_BAD_INPUT, EXIT_TIME_LIMIT = 0, 1, 2, 3


def _add_geometry_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scene", metavar="S", default=None,
                   help="scene file (default: PROBLEM.scene.yaml next to the problem)")
    p.add_argument("--bridge", metavar="B", default=None,
                   help="domain binding (default: bridge.yaml next to the domain)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (0)")
    p.add_argument("--budget", type=float, default=None, metavar="S",
                   help="OMPL time per motion plan, seconds (default: geometry's)")
    p.add_argument("--trajectory", metavar="T.json", default=None,
                   help="write the joint trajectory of the verified plan as JSON")


def register(subparsers: argparse._SubParsersAction) -> None:
    # Extend the `plan` command of pddl_commands (registered before this module).
    plan = subparsers._name_parser_map.get("plan")  # argparse has no public getter
    if plan is not None:
        g = plan.add_argument_group("task and motion planning (problems with a scene)")
        _add_geometry_arguments(g)
        g.add_argument("--predictor", choices=PREDICTORS, default="none",
                       help="feasibility predictor ordering the search: none (p = 1), oracle "
                            "(the geometric check itself), afpnet (AFP-Net; default weights "
                            "or --model)")
        g.add_argument("--model", default=None,
                       help="AFP-Net checkpoint for --predictor afpnet, or a packaged name: "
                            "default, or small (1.5-2x faster predictions, test AUC 0.957 "
                            "against 0.960)")
        g.add_argument("--stats", metavar="S.json", default=None,
                       help="write the statistics as JSON")
        g.add_argument("--render", metavar="DIR", default=None,
                       help="write a picture of the scene after each step")
        g.add_argument("--remember-failures", action="store_true",
                       help="treat an action that failed once as infeasible in the same "
                            "configuration everywhere (off: the paper's pruning only)")
        g.add_argument("--feasibility-weight", type=float, default=None, metavar="W",
                       help="add W * -log p of each action to the search cost, so that plans "
                            "through actions predicted infeasible come after detours "
                            f"(default {CLASSIFIER_FEASIBILITY_WEIGHT:g} with afpnet, 0 with the "
                            "oracle; 0 is the paper's search, where p only breaks ties)")
        g.add_argument("--symbolic", action="store_true",
                       help="ignore any scene: plan symbolically")
        symbolic = plan.get_default("func")

        def dispatch(args: argparse.Namespace) -> int:
            has_scene = args.scene is not None or default_scene_path(args.problem).exists()
            if args.symbolic or not has_scene:
                return symbolic(args)
            return tamp_plan_command(args)

        plan.set_defaults(func=dispatch)

    v = subparsers.add_parser(
        "verify", help="check a plan file geometrically (from any planner)",
        description="Replay a plan (IPC format) symbolically, then with the motion planner in "
                    "the problem's scene; report the first infeasible step and why. Exit "
                    "codes: 0 feasible, 1 infeasible, 2 bad input.")
    v.add_argument("domain", metavar="DOMAIN")
    v.add_argument("problem", metavar="PROBLEM")
    v.add_argument("plan", metavar="PLAN")
    _add_geometry_arguments(v)
    v.set_defaults(func=verify_command)


def _budget_kw(args) -> dict:
    if args.budget is None:
        return {}
    if args.budget <= 0:
        raise InputError("--budget must be positive", Location("--budget"))
    return {"budget": args.budget}


def _feasibility_weight(args) -> float | None:
    w = args.feasibility_weight
    if w is None:
        return None  # the predictor's own default
    if not (w >= 0 and math.isfinite(w)):
        raise InputError(f"must be a finite number >= 0, got {w:g}",
                         Location("--feasibility-weight"))
    return w


def tamp_plan_command(args: argparse.Namespace) -> int:
    from afp_pddl.pddl.plan_io import write_plan
    from afp_pddl.planning.search.engine import SearchStatus
    from afp_pddl.tamp.solve import load_problem, render_steps, solve, write_json

    if args.time_limit is not None and args.time_limit <= 0:
        raise InputError("--time-limit must be positive", Location("--time-limit"))
    tp = load_problem(args.domain, args.problem, scene=args.scene, bridge=args.bridge)
    run = solve(tp, predictor=args.predictor, seed=args.seed, time_limit=args.time_limit,
                node_limit=args.node_limit, model=args.model,
                remember_failures=args.remember_failures,
                feasibility_weight=_feasibility_weight(args), **_budget_kw(args))
    print(run.stats_table(), file=sys.stderr)
    if args.stats:
        write_json(args.stats, run.stats_dict())
    status = run.result.status
    if run.solved:
        sys.stdout.write(run.plan_text())
        if args.out:
            write_plan(args.out, run.result.plan)
        if args.trajectory:
            write_json(args.trajectory, run.trajectory_json())
        if args.render:
            for path in render_steps(run, args.render):
                print(f"wrote {path}", file=sys.stderr)
        return EXIT_OK
    if status in (SearchStatus.TIME_LIMIT, SearchStatus.NODE_LIMIT):
        print(f"{status.value} reached: no geometrically feasible plan found yet",
              file=sys.stderr)
        return EXIT_TIME_LIMIT
    print("no plan: every task plan is geometrically infeasible", file=sys.stderr)
    return EXIT_NO_PLAN


def verify_command(args: argparse.Namespace) -> int:
    from afp_pddl.pddl.plan_io import read_plan
    from afp_pddl.tamp.solve import load_problem, plan_operators, verify_plan, write_json

    tp = load_problem(args.domain, args.problem, scene=args.scene, bridge=args.bridge)
    steps = read_plan(args.plan)
    ops = plan_operators(tp, steps)
    check = verify_plan(tp, ops, seed=args.seed, **_budget_kw(args))
    if check.symbolic_error is not None:
        print(f"{args.plan}: symbolically invalid: {check.symbolic_error}")
        return EXIT_NO_PLAN
    v = check.verdict
    if v.ok:
        print(f"{args.plan}: feasible: {len(ops)} steps verified by the motion planner "
              f"({v.motion_calls} action checks, {v.time:.2f} s)")
        if args.trajectory:
            from geometry.trajectory import to_json
            write_json(args.trajectory, to_json(check.verified))
        return EXIT_OK
    k = v.failed_index
    print(f"{args.plan}: infeasible at step {k + 1} {ops[k].label}: {v.reason}"
          + (f" ({v.detail})" if v.detail else ""))
    return EXIT_NO_PLAN
