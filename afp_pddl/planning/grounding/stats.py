"""What grounding did, for the benchmark and ``--verbose``."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class GroundingStats:
    """What grounding did (for the benchmark and ``--verbose``)."""

    schemas: int = 0
    candidates: int = 0
    operators: int = 0
    facts: int = 0
    rounds: int = 0
    time: float = 0.0
