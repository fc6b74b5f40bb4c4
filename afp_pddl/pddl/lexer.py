"""The PDDL lexer: text -> lower-cased tokens with line and column.

Tokens are `(`, `)` and words (names, `?variables`, `:keywords`, numbers, `-`), all lower-cased
since PDDL is case-insensitive; `;` starts a comment that runs to the end of the line. The lexer
also refuses inputs that are not PDDL text at all (binary data, invalid UTF-8, nothing but
whitespace and comments). The scan runs in C (`str.split` and a vectorised numpy pass over the
characters for ASCII text, one regular expression otherwise) and the line/column of all tokens are
computed at once from their offsets, so there is no Python loop per character or per token.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from afp_pddl.errors import Location, PDDLError

# A comment, a parenthesis or a word (captured); what lies between is whitespace.
_SPLIT = re.compile(r"(;[^\n]*|[()]|[^\s();]+)")
_NEWLINE = re.compile(r"\n")
_COMMENT = re.compile(r";[^\n]*")
_ASCII_SPACE = np.array([chr(c).isspace() for c in range(128)], dtype=bool)
"""The ASCII characters that `str.split()` and the regex `\\s` both treat as whitespace."""

_new = object.__new__
_FAST_LOCATION = "__slots__" not in vars(Location)


def make_location(file: str | None, line: int, col: int) -> Location:
    """A Location, built without the frozen dataclass's slow __init__ when that is safe.

    Parsing makes one Location per name token, and `Location(...)` costs about 1 us (frozen
    dataclasses set fields through object.__setattr__); filling the instance dict directly is
    four times faster and gives an identical, equal object.
    """
    if not _FAST_LOCATION:  # pragma: no cover - only if Location ever gets __slots__
        return Location(file, line, col)
    loc = _new(Location)
    d = loc.__dict__
    d["file"] = file
    d["line"] = line
    d["col"] = col
    return loc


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

    def line_col(self, i: int) -> tuple[int, int]:
        """1-based line and column of token i (of the end of input when i is past the end)."""
        if i < len(self.text):
            return self.line[i], self.col[i]
        return self.end

    def loc(self, i: int) -> Location:
        """The location of token `i`, or of the end of input when `i` is past the last token."""
        if i < len(self.text):
            return make_location(self.file, self.line[i], self.col[i])
        return make_location(self.file, *self.end)

    def locator(self) -> Callable[[int], Location]:
        """`loc` as a plain function, with `make_location` inlined (a parser calls it once per
        node, so the two calls saved per location count)."""
        if not _FAST_LOCATION:  # pragma: no cover - only if Location ever gets __slots__
            return self.loc
        file, lines, cols, n, end = self.file, self.line, self.col, len(self.text), self.end
        new = _new

        def loc(i: int) -> Location:
            if i < n:
                location = new(Location)
                d = location.__dict__
                d["file"] = file
                d["line"] = lines[i]
                d["col"] = cols[i]
                return location
            return make_location(file, *end)
        return loc


def decode(data: bytes, file: str | None = None) -> str:
    """Bytes of a PDDL file -> text; binary data or invalid UTF-8 raise a located PDDLError."""
    nul = data.find(b"\x00")
    if nul >= 0:
        raise PDDLError("binary file, not PDDL text (it contains NUL bytes)",
                        _byte_location(data, nul, file))
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PDDLError(
            f"not UTF-8 text: invalid byte 0x{data[exc.start]:02x} (PDDL files must be UTF-8)",
            _byte_location(data, exc.start, file),
        ) from None


def _byte_location(data: bytes, offset: int, file: str | None) -> Location:
    """Line and column (in characters, like every other column) of byte `offset` of `data`."""
    before = data[:offset]
    line = before.count(b"\n") + 1
    line_text = before[before.rfind(b"\n") + 1:].decode("utf-8", errors="replace")
    return Location(file, line, len(line_text) + 1)


def read_text(path: str | Path) -> str:
    """Read a PDDL file as text; a missing or unreadable file is a PDDLError too."""
    name = str(path)
    try:
        with open(path, "rb") as f:  # (half the cost of Path.read_bytes for a small file)
            data = f.read()
    except OSError as exc:
        raise PDDLError(f"cannot read file: {exc.strerror or exc}", Location(name)) from None
    return decode(data, name)


def tokenize(text: str | bytes, file: str | None = None) -> Tokens:
    """Split PDDL text into tokens; raises PDDLError for empty or binary input."""
    if isinstance(text, bytes):
        text = decode(text, file)
    if "\x00" in text:
        return tokenize(text.encode("utf-8", errors="replace"), file)  # decode() says where
    text = text.removeprefix("\ufeff")
    if not text.isascii() and ";" in text:
        # Non-ASCII letters are most often in comments (authors' names): blank the comments
        # (same length, so offsets hold) and the text may be ASCII after all.
        text = _COMMENT.sub(_blank, text)
    if text.isascii():
        toks, starts, newlines = scan_ascii(text.lower())  # lower() keeps ASCII offsets
    else:
        toks, starts = scan_regex(text)
        toks = [tok.lower() for tok in toks]
        newlines = np.array([m.start() for m in _NEWLINE.finditer(text)], dtype=np.int64)
    if not toks:
        what = "empty file" if not text.strip() else "no PDDL in file (only comments)"
        raise PDDLError(f"{what}: expected '(define ...'", Location(file, 1, 1))
    # Line and column of every token at once: the newlines before each start offset.
    line0 = np.searchsorted(newlines, starts)  # 0-based line = number of newlines before
    line_start = np.concatenate(([0], newlines + 1))[line0]
    lines = (line0 + 1).tolist()
    cols = (starts - line_start + 1).tolist()
    end_line = len(newlines)
    end_col = len(text) - (int(newlines[-1]) + 1 if end_line else 0) + 1
    return Tokens(file, toks, lines, cols, (end_line + 1, end_col))


def _blank(m: re.Match) -> str:
    return " " * len(m.group())


def scan_regex(text: str) -> tuple[list[str], np.ndarray]:
    """Tokens (comments dropped) and their start offsets, for any text.

    `split()` with a capturing group alternates gap, token, gap, ..., gap, so the offsets follow
    from the cumulative lengths without a Python loop per token.
    """
    parts = _SPLIT.split(text)
    toks = parts[1::2]
    ends = np.cumsum(np.fromiter(map(len, parts), dtype=np.int64, count=len(parts)))
    starts = ends[0:-1:2]
    if ";" in text:
        keep = np.array([tok[0] != ";" for tok in toks], dtype=bool)
        toks = [tok for tok in toks if tok[0] != ";"]
        starts = starts[keep]
    return toks, starts


def scan_ascii(text: str) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The same as `scan_regex` for ASCII text, about five times faster; also returns the
    offsets of the newlines.

    Comments are blanked (same length, so offsets hold), the tokens come from `str.split` after
    padding the parentheses, and their offsets from a vectorised scan of the characters: a token
    starts at every parenthesis and wherever a word character follows a non-word character.
    """
    if ";" in text:
        text = _COMMENT.sub(_blank, text)
    toks = text.replace("(", " ( ").replace(")", " ) ").split()
    codes = np.frombuffer(text.encode("ascii"), dtype=np.uint8)
    paren = (codes == 40) | (codes == 41)
    word = ~(_ASCII_SPACE[codes] | paren)
    starts = np.flatnonzero(paren | (word & ~np.concatenate(([False], word[:-1]))))
    return toks, starts, np.flatnonzero(codes == 10)
