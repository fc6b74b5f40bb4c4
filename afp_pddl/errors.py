"""Errors a user can cause, re-exported for the symbolic side (see geometry.errors)."""

from geometry.errors import InputError, Location, UnsupportedError


class PDDLError(InputError):
    """Bad PDDL: syntax, semantics or an unsupported construct."""


class PDDLUnsupportedError(PDDLError, UnsupportedError):
    """Valid PDDL using a construct afp-pddl does not implement (durative actions, fluents...)."""


__all__ = ["InputError", "Location", "PDDLError", "PDDLUnsupportedError", "UnsupportedError"]
