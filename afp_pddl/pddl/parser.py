"""Recursive-descent parser for PDDL domains and problems -> `afp_pddl.pddl.ast` nodes.

It covers STRIPS, typing (hierarchies, `either`), negative and disjunctive preconditions,
equality, quantified preconditions, conditional effects (ADL) and action costs
(`(increase (total-cost) N)` with a number or a static function term, `(:functions ...)`,
`(= (f a b) 6)` in `:init`, `(:metric minimize (total-cost))`). Everything else PDDL has
(durative actions, numeric fluents, derived predicates, timed initial literals, preferences,
constraints, other numeric effects) raises `PDDLUnsupportedError` naming the construct and where it
is. Every other problem raises `PDDLError` at the offending token, saying what was expected; no
other exception escapes for any input.

The parser is purely syntactic: names are not resolved here (see `checks`), and requirements are
not enforced (real IPC files use quantifiers without declaring them).

This module is the entry point; the work is split by job: `parser_base` (token helpers, names,
numbers, typed lists, ``define`` headers, requirements), `expression_parser` (conditions and
effects), `domain_parser` and `problem_parser` (the two file kinds).
"""

from __future__ import annotations

from pathlib import Path

from afp_pddl.pddl.ast import Domain, Problem
from afp_pddl.pddl.domain_parser import DomainParser
from afp_pddl.pddl.lexer import read_text, tokenize
from afp_pddl.pddl.parser_base import (
    MAX_DEPTH,
    RESERVED,
    SUPPORTED_REQUIREMENTS,
    UNSUPPORTED_REQUIREMENTS,
    parse_number,
)
from afp_pddl.pddl.problem_parser import ProblemParser


def parse_domain(text: str | bytes, file: str | None = None) -> Domain:
    """Parse the text of a domain file; `file` only labels error locations."""
    return DomainParser(tokenize(text, file)).domain()


def parse_problem(text: str | bytes, file: str | None = None) -> Problem:
    """Parse the text of a problem file; `file` only labels error locations."""
    return ProblemParser(tokenize(text, file)).problem()


def parse_domain_file(path: str | Path) -> Domain:
    """Read and parse a domain file (unreadable, binary or non-UTF-8 files raise PDDLError)."""
    return parse_domain(read_text(path), str(path))


def parse_problem_file(path: str | Path) -> Problem:
    """Read and parse a problem file (unreadable, binary or non-UTF-8 files raise PDDLError)."""
    return parse_problem(read_text(path), str(path))


__all__ = ["MAX_DEPTH", "RESERVED", "SUPPORTED_REQUIREMENTS", "UNSUPPORTED_REQUIREMENTS",
           "parse_domain", "parse_domain_file", "parse_number", "parse_problem",
           "parse_problem_file"]
