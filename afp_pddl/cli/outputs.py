"""Output paths of the commands: checked before the work starts, written after it without
losing the answer.

The policy, the same for every command and option (`--out`, `--trajectory`, `--stats`,
`--render`, ...): an output may name a directory that does not exist yet; the missing
directories are created when the output is written. What is checked before any planning,
verifying, labelling or training (`check_output`, `check_outputs`; exit 2 naming the option
and the path): the nearest existing ancestor of the path is a directory in which this user can
create files; a file output is not an existing directory, and a directory output not an
existing file; an existing output can be written; no output is one of the command's input
files, and no two outputs are the same path.

After the work, `OutputWriter` writes each output in turn. One that still fails (a full disk, a
directory removed meanwhile) is reported on stderr with its option, path and reason, the
others are still written, and a command that had succeeded exits `ExitCode.OUTPUT_ERROR`
instead of OK. The answer itself (a plan) is printed on stdout before any output is written, so
it is never lost to an output error.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.errors import InputError, Location

FILE_OPTIONS = ("out", "trajectory", "stats", "animate")
"""Attributes of parsed arguments that name an output file, when a command has them."""
DIRECTORY_OPTIONS = ("render",)
"""Attributes that name an output directory."""
INPUT_OPTIONS = ("domain", "problem", "plan", "scene", "bridge")
"""Attributes that name an input file, which no output may overwrite."""
MAX_SHOWN = 200
"""Characters of a path shown in a message (the rest is elided)."""


def _shown(path: str | Path) -> str:
    text = str(path)
    return text if len(text) <= MAX_SHOWN else text[:MAX_SHOWN // 2] + "..." + text[-50:]


def _problem(path: Path, directory: bool) -> str | None:
    """Why `path` cannot be written as an output (None when it can)."""
    if path.exists():
        if directory and not path.is_dir():
            return "exists and is not a directory"
        if not directory and path.is_dir():
            return "is a directory; expected a file name"
        if not os.access(path, os.W_OK | (os.X_OK if directory else 0)):
            return "exists and is not writable"
        return None
    ancestor = next((a for a in path.absolute().parents if a.exists()), None)
    if ancestor is None or not ancestor.is_dir():
        return f"{_shown(ancestor or path)} is not a directory"
    if not os.access(ancestor, os.W_OK | os.X_OK):
        return f"cannot create files in {_shown(ancestor)} (permission denied)"
    return None


def check_output(option: str, path: str | Path | None, *, directory: bool = False,
                 inputs: Iterable[str | Path] = ()) -> None:
    """InputError (naming `option` and `path`) when `path` cannot be written as the output of
    `option` (see the module docstring); nothing for None (the option was not given)."""
    if path is None:
        return
    if str(path) == "":
        raise InputError("expected a path, got an empty string", Location(option))
    p = Path(path)
    try:
        why = _problem(p, directory)
        if why is None and p.exists():
            why = next((f"is the input file {_shown(i)}; it would be overwritten"
                        for i in inputs if Path(i).exists() and p.samefile(i)), None)
    except OSError as exc:  # a name too long, a loop of links, ...
        why = exc.strerror or str(exc)
    if why is not None:
        raise InputError(f"cannot write {_shown(path)}: {why}", Location(option))


def check_outputs(args: argparse.Namespace) -> None:
    """`check_output` for every output option of a command's parsed arguments (those of
    `FILE_OPTIONS` and `DIRECTORY_OPTIONS` it has and was given), against its inputs."""
    inputs = [v for name in INPUT_OPTIONS if (v := getattr(args, name, None)) is not None]
    seen: dict[Path, str] = {}
    for names, directory in ((FILE_OPTIONS, False), (DIRECTORY_OPTIONS, True)):
        for name in names:
            path = getattr(args, name, None)
            option = "--" + name.replace("_", "-")
            check_output(option, path, directory=directory, inputs=inputs)
            if path is None:
                continue
            key = Path(path).absolute()
            if key in seen:
                raise InputError(f"{_shown(path)} is also the path of {seen[key]}",
                                 Location(option))
            seen[key] = option


@dataclass
class OutputWriter:
    """Writes a command's outputs after its work; failures are reported, not raised."""

    failed: list[str] = field(default_factory=list)

    def write(self, option: str, path: str | Path | None, write: Callable[[], object], *,
              directory: bool = False) -> bool:
        """Create the missing directories of `path`, then call `write()`; on an error print
        `option: cannot write PATH: reason` on stderr and return False. Nothing when `path`
        is None."""
        if path is None:
            return True
        try:
            target = Path(path)
            (target if directory else target.parent).mkdir(parents=True, exist_ok=True)
            write()
        except (OSError, InputError) as exc:
            reason = exc.message if isinstance(exc, InputError) else (exc.strerror or str(exc))
            print(f"{option}: cannot write {_shown(path)}: {reason}", file=sys.stderr)
            self.failed.append(option)
            return False
        return True

    def exit_code(self, code: int) -> int:
        """`code`, or OUTPUT_ERROR when the command succeeded but an output failed."""
        return ExitCode.OUTPUT_ERROR if self.failed and code == ExitCode.OK else code
