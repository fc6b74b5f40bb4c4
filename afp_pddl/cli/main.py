"""Entry point of `afp-pddl`: builds the argument parser from the command modules and maps
errors to the exit codes of `ExitCode`: bad input to BAD_INPUT, a time limit to TIME_LIMIT,
Ctrl-C to INTERRUPTED.

Each command module exposes `register(subparsers)`, which adds its sub-commands with
`set_defaults(func=handler)`; a handler takes the parsed arguments and returns the exit code.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
import time

from afp_pddl.cli.clock import TimeLimitReached, exit_now, hard_limit, process_start
from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.errors import InputError

COMMAND_MODULES = (  # in the order `afp-pddl --help` lists their commands
    "afp_pddl.cli.plan_command",
    "afp_pddl.cli.pddl_commands",
    "afp_pddl.cli.tamp_commands",
    "afp_pddl.cli.recheck_command",
    "afp_pddl.cli.serve_command",
    "afp_pddl.cli.plan_score_commands",
    "afp_pddl.cli.scene_commands",
    "afp_pddl.cli.dataset_commands",
    "afp_pddl.cli.train_command",
    "afp_pddl.cli.head_command",
    "afp_pddl.cli.learn_commands",
)


def build_parser() -> argparse.ArgumentParser:
    """The ``afp-pddl`` parser with the sub-commands of every module of `COMMAND_MODULES`."""
    parser = argparse.ArgumentParser(
        prog="afp-pddl",
        description="Task-and-motion planning for pick-and-place robots with PDDL domains.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    parser.add_argument("--verbose", "-v", action="store_true", help="log progress to stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; return its exit code (an `ExitCode`).

    From the shell, a command's time limit counts from its process's start and holds for the
    whole process: an alarm armed before anything else is imported (`--time-limit` read
    ahead of the parser) stops a command that is still starting up, loading or parsing."""
    limit = shell_time_limit(sys.argv[1:]) if argv is None else None
    if limit is None:
        return _run(argv, armed=False)
    try:
        with hard_limit(process_start(), limit):
            return _run(argv, armed=True)
    except TimeLimitReached as exc:
        print(f"time limit reached ({exc}): stopped", file=sys.stderr)
        exit_now(ExitCode.TIME_LIMIT)


def shell_time_limit(words: list[str]) -> float | None:
    """The positive finite value of a `--time-limit L` or `--time-limit=L` among `words`, or
    None (absent or not a positive number: the parser then reports a bad one)."""
    for i, w in enumerate(words):
        if w == "--":
            break
        text = (words[i + 1] if w == "--time-limit" and i + 1 < len(words)
                else w.partition("=")[2] if w.startswith("--time-limit=") else None)
        if text is not None:
            try:
                value = float(text)
            except ValueError:
                return None
            return value if 0 < value < float("inf") else None
    return None


def _run(argv: list[str] | None, armed: bool) -> int:
    """`main` after the early alarm; `armed`: that alarm is already running."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return ExitCode.BAD_INPUT
    # from the shell a command's time counts from its process's start; called from Python, from
    # this call
    args.started = process_start() if argv is None else time.perf_counter()
    args.from_shell = argv is None  # then a command at its time limit ends the process
    limit = None if armed else getattr(args, "time_limit", None)
    try:
        with hard_limit(args.started, limit):
            return int(args.func(args))
    except TimeLimitReached as exc:
        print(f"time limit reached ({exc}): stopped", file=sys.stderr)
        if argv is None:  # from the shell: exit before the partial work is freed
            exit_now(ExitCode.TIME_LIMIT)
        return ExitCode.TIME_LIMIT
    except InputError as exc:
        if args.debug:
            raise
        print(f"error: {exc.format()}" if exc.location.file is None else exc.format(),
              file=sys.stderr)
        return ExitCode.BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return ExitCode.INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
