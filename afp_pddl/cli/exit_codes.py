"""The exit codes of `afp-pddl`, one table for every command (DESIGN.md)."""

from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    """What a command's exit status means; scripts and CI branch on these numbers."""

    OK = 0
    """A plan was found, a plan or scene check passed, or a command did its work."""
    NO_PLAN = 1
    """No plan exists, or the plan checked is invalid (a step that is no action of the problem
    included: `validate` and `verify` agree) or geometrically infeasible."""
    BAD_INPUT = 2
    """A file or an option is wrong (the message says where)."""
    TIME_LIMIT = 3
    """The time or node limit was reached before an answer."""
    OUTPUT_ERROR = 4
    """The answer was found and printed on stdout, but an output file (`--out`, `--stats`,
    `--trajectory`, `--render`, ...) could not be written; stderr says which and why."""
    INTERRUPTED = 130
    """Stopped with Ctrl-C (128 + SIGINT, as shells report it)."""
