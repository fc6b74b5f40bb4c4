"""Sub-commands ``afp-pddl plan`` and ``afp-pddl validate`` (thin wrappers around
`afp_pddl.planning.planner` and `afp_pddl.planning.validate`).

``plan`` prints the plan in IPC format on stdout and statistics on stderr; exit codes: 0 plan
found, 1 no plan exists (search space exhausted), 2 bad input, 3 time or node limit.
``validate`` exits 0 if the plan is valid, 1 if not (saying why), 2 for bad input.
`add_plan_arguments` is public so that the TAMP command can extend the same parser.
"""

from __future__ import annotations

import argparse
import sys

from afp_pddl.errors import InputError, Location
from afp_pddl.pddl import load
from afp_pddl.pddl.plan_io import read_plan, write_plan
from afp_pddl.planning.planner import DEFAULT_SEARCH, OPTIMAL_SEARCH, SEARCHES, choose_search, plan
from afp_pddl.planning.search import SearchStatus
from afp_pddl.planning.validate import validate_plan

EXIT_OK, EXIT_NO_PLAN, EXIT_BAD_INPUT, EXIT_TIME_LIMIT = 0, 1, 2, 3


def add_plan_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``plan``: DOMAIN PROBLEM --search --optimal --out --time-limit."""
    parser.add_argument("domain", metavar="DOMAIN", help="PDDL domain file")
    parser.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")
    lines = ", ".join(f"{k} ({v.description})" for k, v in SEARCHES.items())
    parser.add_argument("--search", choices=list(SEARCHES), default=None,
                        help=f"search configuration (default {DEFAULT_SEARCH}; with --optimal "
                             f"{OPTIMAL_SEARCH}): {lines}")
    parser.add_argument("--optimal", action="store_true",
                        help="return a cost-optimal plan (A* with an admissible heuristic)")
    parser.add_argument("--out", metavar="PLAN", help="also write the plan to this file")
    parser.add_argument("--time-limit", type=float, metavar="S", default=None,
                        help="give up after S seconds (exit code 3)")
    parser.add_argument("--node-limit", type=int, metavar="N", default=None,
                        help="give up after N expansions (exit code 3)")


def register(subparsers) -> None:
    """Add ``plan`` and ``validate`` to the ``afp-pddl`` command line."""
    p = subparsers.add_parser(
        "plan", help="find a plan for a PDDL problem",
        description="Find a plan for a PDDL problem: prints it in IPC format on stdout, "
                    "statistics on stderr. Exit codes: 0 plan found, 1 no plan exists, "
                    "2 bad input, 3 time/node limit reached.")
    add_plan_arguments(p)
    p.set_defaults(func=plan_command)
    v = subparsers.add_parser(
        "validate", help="check a plan against a PDDL domain and problem",
        description="Replay a plan (IPC format) under the PDDL semantics. Exit codes: 0 valid, "
                    "1 invalid (the first failing step and its unsatisfied precondition, or the "
                    "goal atoms left unsatisfied, are printed), 2 bad input.")
    v.add_argument("domain", metavar="DOMAIN", help="PDDL domain file")
    v.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")
    v.add_argument("plan", metavar="PLAN", help="plan file: one (action arg ...) per line")
    v.set_defaults(func=validate_command)


def plan_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl plan``."""
    try:
        search = choose_search(args.search, args.optimal)
    except ValueError as exc:
        raise InputError(str(exc), Location("--search")) from None
    if args.time_limit is not None and args.time_limit <= 0:
        raise InputError("--time-limit must be positive", Location("--time-limit"))
    result = plan(args.domain, args.problem, search=search, optimal=args.optimal,
                  time_limit=args.time_limit, node_limit=args.node_limit)
    print(result.stats_text(), file=sys.stderr)
    if result.status is SearchStatus.SOLVED:
        text = result.plan_text()
        sys.stdout.write(text)
        if args.out:
            write_plan(args.out, result.plan or [], result.cost,
                       unit_cost=not result.task.has_costs)
        return EXIT_OK
    if result.status in (SearchStatus.TIME_LIMIT, SearchStatus.NODE_LIMIT):
        print(f"{result.status.value} reached, no plan found", file=sys.stderr)
        return EXIT_TIME_LIMIT
    print("no plan: the problem is unsolvable", file=sys.stderr)
    return EXIT_NO_PLAN


def validate_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl validate``."""
    domain, problem = load(args.domain, args.problem)
    steps = read_plan(args.plan)
    result = validate_plan(domain, problem, steps)
    if result.valid:
        print(result.message())
        return EXIT_OK
    print(result.message())
    return EXIT_NO_PLAN
