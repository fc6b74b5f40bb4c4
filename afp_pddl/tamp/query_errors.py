"""Errors of the feasibility API and its JSON-lines service, each with a machine-readable code.

A `QueryError` is an `InputError` (the CLI prints it and exits with BAD_INPUT) that also says,
in one word a client can branch on, what kind of request was wrong: the codes are the values of
`ErrorCode`, the same in Python (`exc.code`) and in the service's `{"error": {"code": ...}}`.
"""

from __future__ import annotations

from enum import StrEnum

from afp_pddl.errors import InputError, Location


class ErrorCode(StrEnum):
    """What was wrong with a request."""

    BAD_JSON = "bad_json"
    """The request line is not a JSON object."""
    BAD_REQUEST = "bad_request"
    """A field is missing, of the wrong type, or not well-formed PDDL text; an unknown op."""
    UNKNOWN_ATOM = "unknown_atom"
    """An atom names an unknown predicate or object, or can never hold in this problem."""
    UNKNOWN_ACTION = "unknown_action"
    """An action names an unknown schema or object, or has the wrong number of arguments."""
    NOT_APPLICABLE = "not_applicable"
    """An action's precondition is false in the state it is asked about."""
    INCONSISTENT_STATE = "inconsistent_state"
    """The atoms describe no physical situation (a box at two poses, two boxes at one pose...)."""
    INTERNAL = "internal_error"
    """A fault of afp-pddl itself; the message says what, the service goes on."""


class QueryError(InputError):
    """A request the feasibility API cannot answer; `code` says what kind (see `ErrorCode`)."""

    def __init__(self, code: ErrorCode, message: str, location: Location | None = None, *,
                 step: int | None = None):
        """`step`: the index (from 0) of the plan step the error is about, if any."""
        self.code = code
        self.step = step
        super().__init__(message, location)
