"""Entry point of `afp-pddl`: builds the argument parser from the command modules and maps
errors to exit codes (DESIGN.md): 0 plan found / check passed, 1 no plan or infeasible,
2 bad input, 3 time limit.

Each command module exposes `register(subparsers)`, which adds its sub-commands with
`set_defaults(func=handler)`; a handler takes the parsed arguments and returns the exit code.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from afp_pddl.errors import InputError, TimeLimitReached

EXIT_OK, EXIT_NO_PLAN, EXIT_BAD_INPUT, EXIT_TIME_LIMIT = 0, 1, 2, 3

COMMAND_MODULES = (
    "afp_pddl.cli.pddl_commands",
    "afp_pddl.cli.tamp_commands",
    "afp_pddl.cli.scene_commands",
    "afp_pddl.cli.dataset_commands",
    "afp_pddl.cli.learn_commands",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="afp-pddl",
        description="Task-and-motion planning for pick-and-place robots with PDDL domains.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    parser.add_argument("--verbose", "-v", action="store_true", help="log progress to stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # module not written yet
                continue
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except InputError as exc:
        if args.debug:
            raise
        print(f"error: {exc.format()}" if exc.location.file is None else exc.format(),
              file=sys.stderr)
        return EXIT_BAD_INPUT
    except TimeLimitReached as exc:
        if args.debug:
            raise
        print(f"time limit reached: {exc}", file=sys.stderr)
        return EXIT_TIME_LIMIT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
