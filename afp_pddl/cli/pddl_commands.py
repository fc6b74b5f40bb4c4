"""Classical planning and plan validation on the command line (thin wrappers around
`afp_pddl.planning.planner` and `afp_pddl.planning.validate`).

`classical_plan_command` runs ``afp-pddl plan`` on a problem without a scene: it prints the plan
in IPC format on stdout and statistics on stderr, and exits OK, NO_PLAN (search space
exhausted), BAD_INPUT or TIME_LIMIT (time or node limit). ``afp-pddl validate`` exits OK if the
plan is valid, NO_PLAN if not (saying why), BAD_INPUT for bad input.
"""

from __future__ import annotations

import argparse
import gc
import sys
import time

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.outputs import OutputWriter
from afp_pddl.errors import InputError, Location
from afp_pddl.pddl import load
from afp_pddl.pddl.plan_io import read_plan, write_plan
from afp_pddl.planning.deadline import TimeLimitReached
from afp_pddl.planning.planner import choose_search, plan
from afp_pddl.planning.search import SearchStatus
from afp_pddl.planning.validate import validate_plan


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``validate`` to the ``afp-pddl`` command line (``plan`` is built in `plan_command`)."""
    v = subparsers.add_parser(
        "validate", help="check a plan against a PDDL domain and problem",
        description="Replay a plan (IPC format) under the PDDL semantics. Exit codes: 0 valid, "
                    "1 invalid (the first failing step and its unsatisfied precondition, a step "
                    "that names no action of the domain, or the goal atoms left unsatisfied, "
                    "are printed; verify gives 1 for the same plans), 2 bad input (unreadable "
                    "or malformed files).")
    v.add_argument("domain", metavar="DOMAIN", help="PDDL domain file")
    v.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")
    v.add_argument("plan", metavar="PLAN", help="plan file: one (action arg ...) per line")
    v.set_defaults(func=validate_command)


def classical_plan_command(args: argparse.Namespace) -> int:
    """``afp-pddl plan`` on a problem without a scene (or with ``--symbolic``)."""
    try:
        search = choose_search(args.search, args.optimal)
    except ValueError as exc:
        raise InputError(str(exc), Location("--search")) from None
    if args.time_limit is not None and args.time_limit <= 0:
        raise InputError("--time-limit must be positive", Location("--time-limit"))
    # The planner makes no reference cycles; once the collector is back on, its first
    # collections walk every object of the task (seconds for a million operators), so it
    # stays off until the command is done, and for good when it exits at its time limit.
    collector_was_on = gc.isenabled()
    gc.disable()
    try:
        return _classical_plan(args, search)
    except TimeLimitReached:
        if getattr(args, "from_shell", False):
            collector_was_on = False  # the process exits at once
        raise
    finally:
        if collector_was_on:
            gc.enable()


def _classical_plan(args: argparse.Namespace, search: str) -> int:
    limit = args.time_limit
    start_up = time.perf_counter() - args.started  # process start to parsing
    if limit is not None:  # what is left of the command's limit after its start-up
        limit = max(limit - start_up, 1e-3)
    result = plan(args.domain, args.problem, search=search, optimal=args.optimal,
                  time_limit=limit, node_limit=args.node_limit, raise_time_limit=True)
    print(f"start-up {start_up:.3f} s (process start to parsing)", file=sys.stderr)
    print(result.stats_text(), file=sys.stderr)
    if result.status is SearchStatus.SOLVED:
        sys.stdout.write(result.plan_text())
        sys.stdout.flush()
        outputs = OutputWriter()
        outputs.write("--out", args.out, lambda: write_plan(
            args.out, result.plan or [], result.cost, unit_cost=not result.task.has_costs))
        return outputs.exit_code(ExitCode.OK)
    if result.status is SearchStatus.TIME_LIMIT:
        # raised with the task still referenced, so that the command line can exit at once
        raise TimeLimitReached(f"{args.time_limit:g} s, no plan found")
    if result.status is SearchStatus.NODE_LIMIT:
        print(f"{result.status.value} reached, no plan found", file=sys.stderr)
        return ExitCode.TIME_LIMIT
    print("no plan: the problem is unsolvable", file=sys.stderr)
    return ExitCode.NO_PLAN


def validate_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl validate``."""
    domain, problem = load(args.domain, args.problem)
    steps = read_plan(args.plan)
    result = validate_plan(domain, problem, steps)
    if result.valid:
        print(result.message())
        return ExitCode.OK
    print(result.message())
    return ExitCode.NO_PLAN
