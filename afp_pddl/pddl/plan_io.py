"""Plans in the IPC plan format: one ``(action arg ...)`` per line, ``; cost = N (unit cost)``
(or ``(general cost)``) as the last line.

The reader is tolerant: ``;`` comments and blank lines are skipped, case is folded, several steps
may share a line, and the ``0: (a b) [1]`` timestamp/duration decorations some planners write are
accepted. Anything else is an `InputError` located at the offending character.
"""

from __future__ import annotations

import bisect
import contextlib
import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from afp_pddl.errors import InputError, Location


class _Step(Protocol):
    name: str
    args: tuple[str, ...]


@dataclass(frozen=True)
class PlanStep:
    """One step read from a plan file: action name, argument object names, where it was."""

    name: str
    args: tuple[str, ...]
    loc: Location = field(default=Location(), compare=False)

    @property
    def label(self) -> str:
        return "(" + " ".join((self.name,) + self.args) + ")"


def format_plan(steps: Iterable[_Step], cost: float | None = None, unit_cost: bool = True) -> str:
    """The IPC text of a plan (``steps`` are `PlanStep`s or task `Operator`s)."""
    lines = ["(" + " ".join((s.name,) + tuple(s.args)) + ")" for s in steps]
    if cost is None:
        cost = len(lines)
    value = int(cost) if float(cost).is_integer() else cost
    lines.append(f"; cost = {value} ({'unit' if unit_cost else 'general'} cost)")
    return "\n".join(lines) + "\n"


def write_plan(path: str | Path, steps: Iterable[_Step], cost: float | None = None,
               unit_cost: bool = True) -> None:
    """Write a plan file (atomically: a temporary file beside it, then a rename; what is not a
    regular file, such as /dev/stdout, is written in place). A failed write leaves no
    temporary file."""
    path = Path(path)
    text = format_plan(steps, cost, unit_cost)
    if path.exists() and not path.is_file():
        path.write_text(text, encoding="utf-8")
        return
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


_NAME = r"[^\s();\[\]]+"
_TOKEN = re.compile(r"\s+|;[^\n]*|\(|\)|\[[^\]\n]*\]|\d+(?:\.\d+)?\s*:|" + _NAME)


def parse_plan(text: str | bytes, file: str | None = None, first_line: int = 1
               ) -> list[PlanStep]:
    """Read the steps of a plan from its text (see the module docstring for what is
    accepted); locations count lines from ``first_line`` (the text's line in its file)."""
    if isinstance(text, bytes):
        if b"\x00" in text:
            raise InputError("not a plan file: binary data", Location(file, first_line, 1))
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = text[:exc.start].count(b"\n") + first_line
            raise InputError("not a plan file: invalid UTF-8", Location(file, line, 1)) from None
    steps: list[PlanStep] = []
    line_starts = [0] + [m.end() for m in re.finditer(r"\n", text)]

    def loc_of(pos: int) -> Location:
        i = bisect.bisect_right(line_starts, pos) - 1
        return Location(file, i + first_line, pos - line_starts[i] + 1)

    pos = 0
    current: list[str] | None = None
    opened = 0
    n = len(text)
    while pos < n:
        m = _TOKEN.match(text, pos)
        if m is None:
            raise InputError(f"unexpected character {text[pos]!r} in a plan", loc_of(pos))
        tok = m.group()
        start = pos
        pos = m.end()
        if tok[0].isspace() or tok[0] == ";":
            continue
        if tok == "(":
            if current is not None:
                raise InputError("'(' inside a plan step (expected an action name, objects and "
                                 "')')", loc_of(start))
            current, opened = [], start
        elif tok == ")":
            if current is None:
                raise InputError("')' without a matching '('", loc_of(start))
            if not current:
                raise InputError("empty plan step '()': expected an action name", loc_of(start))
            steps.append(PlanStep(current[0].lower(), tuple(a.lower() for a in current[1:]),
                                  loc_of(opened)))
            current = None
        elif tok[0] == "[" or tok.rstrip().endswith(":") and tok[0].isdigit():
            if current is not None:
                raise InputError(f"unexpected {tok!r} inside a plan step", loc_of(start))
        else:
            if current is None:
                raise InputError(f"expected '(' to start a plan step, found {tok!r}",
                                 loc_of(start))
            current.append(tok)
    if current is not None:
        raise InputError("plan step not closed: expected ')'", loc_of(opened))
    return steps


def read_plan(path: str | Path) -> list[PlanStep]:
    """Read a plan file (missing/unreadable files raise `InputError`)."""
    return list(iter_plan(path))


_PLAIN_LINE = re.compile(r"[ \t]*\((" + _NAME + r"(?:[ \t]+" + _NAME + r")*)[ \t]*\)[ \t\r]*"
                         r"(?:;[^\n]*)?\n?")
_EMPTY_LINE = re.compile(r"[ \t\r]*(?:;[^\n]*)?\n?")


def iter_plan(path: str | Path) -> Iterator[PlanStep]:
    """The steps of a plan file, read a line at a time: a file of one ``(action arg ...)``
    per line never sits in memory whole (a million-step plan is tens of megabytes of steps).
    From the first line of any other shape on, the rest of the file goes to `parse_plan`, so
    both accept exactly the same files and give the same steps and locations."""
    file = str(path)
    try:
        f = open(path, "rb")  # noqa: SIM115 - closed below; a generator cannot use `with` early
    except OSError as exc:
        raise InputError(f"cannot read plan file: {exc.strerror}", Location(file)) from None
    with f:
        for number, raw in enumerate(f, 1):
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError:
                line = ""
            m = _PLAIN_LINE.fullmatch(line) if b"\x00" not in raw else None
            if m is not None:
                name, *args = m.group(1).lower().split()
                yield PlanStep(name, tuple(args), Location(file, number, line.index("(") + 1))
            elif not line or _EMPTY_LINE.fullmatch(line) is None:
                try:
                    rest = raw + f.read()
                except OSError as exc:
                    raise InputError(f"cannot read plan file: {exc.strerror}",
                                     Location(file)) from None
                yield from parse_plan(rest, file, number)
                return


def read_plan_arg(path: str | Path) -> list[PlanStep]:
    """`read_plan`, where ``-`` reads the plan from standard input."""
    if str(path) == "-":
        import sys
        return parse_plan(sys.stdin.buffer.read(), "<stdin>")
    return read_plan(path)


def steps_of(ops: Sequence[_Step]) -> list[PlanStep]:
    """Plan steps (name, args) of task operators, e.g. to validate a found plan."""
    return [PlanStep(op.name, tuple(op.args)) for op in ops]
