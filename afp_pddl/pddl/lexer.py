"""The PDDL lexer: text -> tokens with line and column, in one regular-expression pass.

Tokens are `(`, `)` and words (names, `?variables`, `:keywords`, numbers, `-`), all lower-cased
since PDDL is case-insensitive; `;` starts a comment that runs to the end of the line. The lexer
also refuses inputs that are not PDDL text at all (binary data, invalid UTF-8, nothing but
whitespace and comments) and parentheses nested deeper than the parser will recurse.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from afp_pddl.errors import Location, PDDLError

MAX_DEPTH = 200
"""Deepest parenthesis nesting accepted (keeps the recursive-descent parser off Python's limit)."""

# A newline, a comment, a parenthesis or a word; whitespace other than newlines matches nothing
# and finditer skips it.
_TOKEN = re.compile(r"\n|;[^\n]*|[()]|[^\s();]+")


@dataclass(slots=True)
class Tokens:
    """The tokens of one text as parallel lists (cheaper than one object per token).

    `text[i]` is the lower-cased token, `line[i]`/`col[i]` its 1-based position; `end` is the
    position just after the last character of the input (where "unexpected end" errors point).
    """

    file: str | None
    text: list[str]
    line: list[int]
    col: list[int]
    end: tuple[int, int]

    def loc(self, i: int) -> Location:
        """The location of token `i`, or of the end of input when `i` is past the last token."""
        if i < len(self.text):
            return Location(self.file, self.line[i], self.col[i])
        return Location(self.file, self.end[0], self.end[1])


def decode(data: bytes, file: str | None = None) -> str:
    """Bytes of a PDDL file -> text; binary data or invalid UTF-8 raise a located PDDLError."""
    if b"\x00" in data:
        raise PDDLError("binary file, not PDDL text (it contains NUL bytes)", Location(file))
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line = before.count(b"\n") + 1
        col = len(before) - (before.rfind(b"\n") + 1) + 1
        raise PDDLError(
            f"not UTF-8 text: invalid byte 0x{data[exc.start]:02x} (PDDL files must be UTF-8)",
            Location(file, line, col),
        ) from None


def read_text(path: str | Path) -> str:
    """Read a PDDL file as text; a missing or unreadable file is a PDDLError too."""
    name = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise PDDLError(f"cannot read file: {exc.strerror or exc}", Location(name)) from None
    return decode(data, name)


def tokenize(text: str | bytes, file: str | None = None) -> Tokens:
    """Split PDDL text into tokens; raises PDDLError for empty, binary or too deeply nested input."""
    if isinstance(text, bytes):
        text = decode(text, file)
    if "\x00" in text:
        raise PDDLError("binary input, not PDDL text (it contains NUL characters)", Location(file))
    text = text.removeprefix("\ufeff")
    toks: list[str] = []
    lines: list[int] = []
    cols: list[int] = []
    line = 1
    line_start = 0
    depth = 0
    for m in _TOKEN.finditer(text):
        tok = m.group()
        c = tok[0]
        if c == "\n":
            line += 1
            line_start = m.end()
            continue
        if c == ";":
            continue
        if c == "(":
            depth += 1
            if depth > MAX_DEPTH:
                raise PDDLError(
                    f"parentheses nested more than {MAX_DEPTH} deep",
                    Location(file, line, m.start() - line_start + 1),
                )
        elif c == ")":
            depth -= 1
        else:
            tok = tok.lower()
        toks.append(tok)
        lines.append(line)
        cols.append(m.start() - line_start + 1)
    if not toks:
        what = "empty file" if not text.strip() else "no PDDL in file (only comments)"
        raise PDDLError(f"{what}: expected '(define ...'", Location(file, 1, 1))
    end = (line, len(text) - line_start + 1)
    return Tokens(file, toks, lines, cols, end)
