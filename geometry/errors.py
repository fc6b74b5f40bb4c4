"""The one family of exceptions for errors a user can cause (bad PDDL, YAML, files, checkpoints).

It lives at the bottom of the layering (geometry) so that every package can raise it; the CLI
catches `InputError`, prints `file:line:col: message` with the offending line and a caret, and
exits with code 2.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Location:
    """Where something came from: a file and, when known, a 1-based line and column."""

    file: str | None = None
    line: int | None = None
    col: int | None = None

    def __str__(self) -> str:
        parts = [self.file or "<input>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.col is not None:
                parts.append(str(self.col))
        return ":".join(parts)


class InputError(Exception):
    """A problem with what the user gave us, located as precisely as we can."""

    def __init__(self, message: str, location: Location | None = None, *, key: str | None = None):
        self.message = message
        self.location = location or Location()
        self.key = key
        super().__init__(self.format(with_source=False))

    def format(self, with_source: bool = True) -> str:
        """`file:line:col: message`, then the offending source line and a caret when available.

        The message is cut to `MAX_MESSAGE` characters and the line to a window of
        `SOURCE_WINDOW` around the caret, so that a huge name or line never floods stderr."""
        msg = self.message if self.key is None else f"{self.key}: {self.message}"
        head = f"{self.location}: {shorten(msg, MAX_MESSAGE)}"
        if not with_source:
            return head
        src = _source_line(self.location)
        if src is None:
            return head
        src, at = _window(src, max((self.location.col or 1) - 1, 0))
        return f"{head}\n    {src}\n    {' ' * at}^"


ECHO_CHARS = 80  # how much of a name or value a message echoes
MAX_MESSAGE = 1000
SOURCE_WINDOW = 100


def shorten(text: str, limit: int = ECHO_CHARS) -> str:
    """`text` cut to at most `limit` characters, keeping its start and end around an ellipsis."""
    if len(text) <= limit:
        return text
    head = (limit - 1) * 2 // 3
    tail = limit - 1 - head
    return text[:head] + "…" + (text[-tail:] if tail else "")


def _window(line: str, at: int) -> tuple[str, int]:
    """At most `SOURCE_WINDOW` characters of `line` around index `at` (cut ends marked with an
    ellipsis, characters that are not printable shown as '?'), and the index of `at` in it."""
    start = max(0, min(at - SOURCE_WINDOW // 2, len(line) - SOURCE_WINDOW))
    part = line[start:start + SOURCE_WINDOW]
    part = "".join(c if c.isprintable() else "?" for c in part)
    at -= start
    if start > 0:
        part, at = "…" + part, at + 1
    if start + SOURCE_WINDOW < len(line):
        part += "…"
    return part, at


class UnsupportedError(InputError):
    """Valid input that uses a construct this tool deliberately does not support."""


def _source_line(loc: Location) -> str | None:
    if not loc.file or loc.line is None:
        return None
    try:
        text = Path(loc.file).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    lines = text.splitlines()
    if 1 <= loc.line <= len(lines):
        return lines[loc.line - 1].expandtabs(1)
    return None
