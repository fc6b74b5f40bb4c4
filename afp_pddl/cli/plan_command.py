"""``afp-pddl plan``: one command for classical and for task-and-motion planning.

Its parser is built here: the options that both kinds of planning take, then the classical
options and the task-and-motion options in their own argument groups. A problem with a scene
(``PROBLEM.scene.yaml`` beside it, or ``--scene``) goes to the TAMP search
(`tamp_commands.tamp_plan_command`) unless ``--symbolic`` is given; any other problem goes to
the classical planner (`pddl_commands.classical_plan_command`). Both print the plan in IPC
format on stdout and statistics on stderr, and exit with an `ExitCode`: OK, NO_PLAN,
BAD_INPUT or TIME_LIMIT.
"""

from __future__ import annotations

import argparse
import sys

from afp_pddl.cli.outputs import check_outputs
from afp_pddl.cli.pddl_commands import classical_plan_command
from afp_pddl.cli.problem_args import add_predictor_arguments, add_problem_files
from afp_pddl.cli.tamp_commands import add_geometry_arguments, tamp_plan_command
from afp_pddl.errors import InputError, Location
from afp_pddl.planning.planner import DEFAULT_SEARCH, OPTIMAL_SEARCH, SEARCHES
from afp_pddl.tamp.binding import default_scene_path
from afp_pddl.tamp.predictors import SHARE_RADIUS
from afp_pddl.tamp.search import DEFAULT_THRESHOLDS
from afp_pddl.tamp.search_config import SAMPLING_ROUNDS

DESCRIPTION = ("Find a plan for a PDDL problem: prints it in IPC format on stdout, statistics "
               "on stderr. Output paths (--out, --stats, --trajectory, --render) are checked "
               "before planning; their missing directories are created. Exit codes: 0 plan "
               "found, 1 no plan exists, 2 bad input, 3 time/node limit reached, 4 plan found "
               "and printed but an output could not be written.")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``plan`` to the ``afp-pddl`` command line."""
    p = subparsers.add_parser("plan", help="find a plan for a PDDL problem",
                              description=DESCRIPTION)
    add_common_arguments(p)
    add_classical_arguments(p.add_argument_group("classical planning (problems without a scene)"))
    add_tamp_arguments(p.add_argument_group("task and motion planning (problems with a scene)"))
    p.set_defaults(func=plan_command)


def plan_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl plan``: TAMP when the problem has a scene, else classical."""
    check_outputs(args)
    has_scene = args.scene is not None or default_scene_path(args.problem).exists()
    if args.symbolic or not has_scene:
        if args.task_planner != "builtin":
            raise InputError(f"--task-planner {args.task_planner} plans with the feasibility "
                             "bridge: the problem needs a scene", Location(args.problem))
        if not args.symbolic and args.bridge is not None:
            print(f"note: no scene for {args.problem} (expected "
                  f"{default_scene_path(args.problem)} or --scene): planning classically, "
                  f"without geometry; --bridge {args.bridge} is not used", file=sys.stderr)
        return classical_plan_command(args)
    return tamp_plan_command(args)


def add_common_arguments(parser: argparse.ArgumentParser) -> None:
    """DOMAIN PROBLEM --out --time-limit --node-limit: what both kinds of planning take."""
    add_problem_files(parser)
    parser.add_argument("--out", metavar="PLAN", help="also write the plan to this file")
    parser.add_argument("--time-limit", type=float, metavar="S", default=None,
                        help="give up after S seconds (exit code 3)")
    parser.add_argument("--node-limit", type=int, metavar="N", default=None,
                        help="give up after N expansions (exit code 3)")


def add_classical_arguments(group: argparse._ArgumentGroup) -> None:
    """--search --optimal: the search configuration of the classical planner."""
    lines = ", ".join(f"{k} ({v.description})" for k, v in SEARCHES.items())
    group.add_argument("--search", choices=list(SEARCHES), default=None,
                       help=f"search configuration (default {DEFAULT_SEARCH}; with --optimal "
                            f"{OPTIMAL_SEARCH}): {lines}")
    group.add_argument("--optimal", action="store_true",
                       help="return a cost-optimal plan (A* with an admissible heuristic)")


def add_tamp_arguments(group: argparse._ArgumentGroup) -> None:
    """The scene, binding, predictor and output options of the TAMP search, and --symbolic."""
    add_geometry_arguments(group)
    add_predictor_arguments(group, default="none")
    group.add_argument("--stats", metavar="S.json", default=None,
                       help="write the statistics as JSON")
    group.add_argument("--no-failure-memory", dest="failure_memory", action="store_false",
                       help="forget each rejected plan once its subtree is pruned (the paper's "
                            "search); by default its failing step is suspect wherever the same "
                            "action meets the same geometry")
    group.add_argument("--no-precheck", dest="precheck", action="store_false",
                       help="verify each task plan step by step with its motions (the paper's "
                            "verifier); by default the local parts of every step (IK, approach, "
                            "lift, descent, retreat) are checked for the whole plan first, and "
                            "a plan that fails there is rejected without motion planning")
    group.add_argument("--share-radius", type=float, default=None, metavar="M",
                       help="AFP-Net reuses a box's latent across search states that differ "
                            "only in boxes farther than M metres from its pose (default "
                            f"{SHARE_RADIUS:g}; 0: encode every state anew)")
    group.add_argument("--no-screen", dest="screen", action="store_false",
                       help="keep every step for the search; by default the steps of the "
                            "initial state's relaxed plans that no state makes feasible (a side "
                            "wider than the gripper, a hand pose out of the arm's reach) are "
                            "dropped first, and a goal that needs one ends with \"no plan\" at "
                            "once (with --task-planner: only that early end; the external "
                            "planner plans the whole task)")
    group.add_argument("--rounds", type=int, default=SAMPLING_ROUNDS, metavar="N",
                       help="sampling rounds: when every task plan was rejected, some at a step "
                            "that no failure proved infeasible, search again with new draws of "
                            "the verifier's grasps, IK seeds and motions, at most N searches in "
                            f"all before \"no plan\" (default {SAMPLING_ROUNDS}; 1: one search)")
    default = ",".join(f"{t:g}" for t in DEFAULT_THRESHOLDS)
    group.add_argument("--thresholds", default=None, metavar="T1,T2,...,0",
                       help="first plan only with actions predicted feasible with p >= T1, "
                            "then lower the threshold in turn when that space is exhausted, "
                            f"down to 0 (default {default} with a predictor; 0 is the "
                            "paper's search, where p only orders the queue)")
    group.add_argument("--feasibility-weight", type=float, default=None, metavar="W",
                       help="add W * -log p of each action to the search cost (default 0)")
    group.add_argument("--strict", action="store_true",
                       help="treat the scene warnings (a box no grasp type can hold, a box "
                            "that cannot stand at a pose, a pose out of reach) as errors "
                            "(exit 2)")
    group.add_argument("--symbolic", action="store_true",
                       help="ignore any scene: plan symbolically")
    from afp_pddl.external.command import add_arguments as add_external_arguments
    add_external_arguments(group)
