"""A point in time after which long work stops: the planner's passes (grounding, relevance
pruning, heuristic set-up) check it between steps and raise `TimeLimitReached` once it has
passed, so that a time limit holds in every pass, not only in the search loop.

A check costs one `time.perf_counter()` call; loops call `Deadline.check` every few hundred or
thousand iterations, or between batches, so that the checks cost nothing measurable and the
work between two checks stays short (a few milliseconds).
"""

from __future__ import annotations

import time
from dataclasses import dataclass


class TimeLimitReached(Exception):
    """The time limit of the current work is spent (raised by `Deadline.check`, and by the
    command line's alarm)."""


@dataclass(frozen=True)
class Deadline:
    """An absolute `time.perf_counter()` time (``at``), or none (``at`` None: no limit)."""

    at: float | None = None

    @classmethod
    def after(cls, seconds: float | None, start: float | None = None) -> Deadline:
        """The deadline ``seconds`` after ``start`` (default: now); none for None."""
        if seconds is None:
            return cls(None)
        return cls((time.perf_counter() if start is None else start) + seconds)

    def passed(self) -> bool:
        """Whether the deadline has passed."""
        return self.at is not None and time.perf_counter() >= self.at

    def check(self) -> None:
        """Raise `TimeLimitReached` if the deadline has passed."""
        if self.at is not None and time.perf_counter() >= self.at:
            raise TimeLimitReached("the time limit")

    def left(self) -> float | None:
        """Seconds left (0 once passed); None without a deadline."""
        return None if self.at is None else max(self.at - time.perf_counter(), 0.0)


NO_DEADLINE = Deadline(None)
"""The deadline that never passes."""
