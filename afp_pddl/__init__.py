"""afp-pddl: PDDL task-and-motion planning guided by learned action feasibility (AFP-Net).

The public Python API (everything else is internal and may change):

- `FeasibilityBridge`: predicted (AFP-Net, oracle) and verified (motion planner) feasibility
  of PDDL actions and plans, for other planners; its results `PlanScore`, `Ranking`, `Repair`,
  `PlanVerdict`; its errors `QueryError` with an `ErrorCode`.
- `load_problem`, `solve`, `verify_plan`: the TAMP planner as calls.
- `BoxState`: the geometric state (where each box stands, what the hand holds).
- `InputError`: the family of every error a user can cause (`QueryError` is one).

Names load on first use, so `import afp_pddl` does not import torch or PyBullet.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

_WHERE = {
    "FeasibilityBridge": "afp_pddl.tamp.feasibility_api",
    "PlanVerdict": "afp_pddl.tamp.feasibility_api",
    "PlanScore": "afp_pddl.tamp.plan_scoring",
    "Ranking": "afp_pddl.tamp.plan_scoring",
    "Repair": "afp_pddl.tamp.plan_repair",
    "QueryError": "afp_pddl.tamp.query_errors",
    "ErrorCode": "afp_pddl.tamp.query_errors",
    "load_problem": "afp_pddl.tamp.solve",
    "solve": "afp_pddl.tamp.solve",
    "verify_plan": "afp_pddl.tamp.solve",
    "BoxState": "geometry.state",
    "InputError": "afp_pddl.errors",
}

__all__ = [
    "BoxState",
    "ErrorCode",
    "FeasibilityBridge",
    "InputError",
    "PlanScore",
    "PlanVerdict",
    "QueryError",
    "Ranking",
    "Repair",
    "load_problem",
    "solve",
    "verify_plan",
]

if TYPE_CHECKING:
    from afp_pddl.errors import InputError
    from afp_pddl.tamp.feasibility_api import FeasibilityBridge, PlanVerdict
    from afp_pddl.tamp.plan_repair import Repair
    from afp_pddl.tamp.plan_scoring import PlanScore, Ranking
    from afp_pddl.tamp.query_errors import ErrorCode, QueryError
    from afp_pddl.tamp.solve import load_problem, solve, verify_plan
    from geometry.state import BoxState


def __getattr__(name: str) -> object:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'afp_pddl' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])
