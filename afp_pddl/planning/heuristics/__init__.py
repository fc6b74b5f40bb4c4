"""State heuristics over the compact task (`afp_pddl.planning.task.Task`).

Each heuristic is a callable object built once per task: ``h = HFF(task); h(state) -> float``
(``math.inf`` for a recognised dead end). Heuristics that compute preferred (helpful) operators
also offer ``h.evaluate(state) -> (value, frozenset_of_operator_indices)``.

* `BlindHeuristic`: 0 on goal states, else the cheapest operator cost (admissible).
* `HMax`: max-cost relaxed reachability (admissible, consistent).
* `HAdd`: additive relaxed cost (inadmissible, informative).
* `HFF`: cost of a relaxed plan extracted from h_add best supporters (inadmissible), with
  FF's helpful actions as preferred operators.
* `LMCut`: the landmark-cut heuristic (admissible, much more informed than h_max).

Relaxation: negative preconditions and deletes are ignored; each conditional effect becomes its
own relaxed operator whose precondition is the operator's precondition plus the effect condition.
"""

from afp_pddl.planning.heuristics.blind import BlindHeuristic
from afp_pddl.planning.heuristics.lmcut import LMCut
from afp_pddl.planning.heuristics.relaxation import HFF, HAdd, HMax, RelaxedTask

__all__ = ["HFF", "BlindHeuristic", "HAdd", "HMax", "LMCut", "RelaxedTask"]
