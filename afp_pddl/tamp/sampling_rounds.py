"""Sampling rounds (`TampConfig.rounds`, `SAMPLING_ROUNDS` in the planner): the TAMP search run
again with new draws before it says "no plan".

The verifier samples (grasps, IK seeds, motions), so a feasible step can fail once; and one
path per state means a step that fails from the arm posture of one path is not tried from
another's. A search that has seen
every state, with every plan rejected and some rejected at a step that no failure proved
infeasible, says "no plan" only once its last round has found none either: each further
round runs the search again from the start with new draws (its tie-breaks and the verifier's
seeds come from `round_seed`), keeping what is known for sure: the verifier's verified
prefixes, the steps dropped as impossible, and the failure memory, whose suspects wait as
before. Sampling-based TAMP retries the same way (PDDLStream's focused algorithm re-enables
the samplers it disabled once its optimistic search finds no plan), here in a bounded number
of rounds, so a problem without a plan still ends. A search that ends with the goal
unreachable without its dropped steps, or whose rejected plans all failed at dropped steps,
is over after one round: what it found is proof. With `later_rounds_last_level` the rounds
after the first start at the last threshold level, where every action is admitted and p only
orders equal costs (the first round searched the believed actions first already); off by
default (bench/RESULTS.md, "Session 19": no clear gain).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Protocol

import numpy as np

from afp_pddl.planning.search.engine import SearchStatus
from afp_pddl.tamp.search_config import TampConfig
from afp_pddl.tamp.search_result import TampResult

log = logging.getLogger(__name__)

ROUND_STREAM = 0x40D5
"""Keys the seeds of sampling rounds apart from the other streams derived from a run seed."""


class RoundSearch(Protocol):
    """One round's search (`afp_pddl.tamp.search._Search`), as the rounds see it."""

    dead: bool             # the goal is unreachable without the dropped steps
    dropped: set[int]      # operator indices that no state makes feasible

    def run(self) -> TampResult: ...

    def unproven_rejections(self) -> int: ...


def round_seed(seed: int, r: int) -> int:
    """The seed of sampling round `r` of a run with `seed` (round 0: `seed` itself), drawn
    from a `numpy.random.SeedSequence` keyed by (seed, stream, round)."""
    if r == 0:
        return seed
    ss = np.random.SeedSequence([seed % 2**63, ROUND_STREAM, r])
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def search_in_rounds(cfg: TampConfig, verifier: object,
                     new_search: Callable[[TampConfig, set[int], bool], RoundSearch]
                     ) -> TampResult:
    """Up to `cfg.rounds` searches (see the module docstring), each made by
    `new_search(config, dropped, later)`: its configuration (the round's seed, what is left of
    the time and node limits), the steps earlier rounds dropped, and whether it is a round
    after the first. Before each later round the `verifier` is reseeded (its `reseed`, if it
    has one). The result holds every round's rejected plans and statistics."""
    t_start = time.perf_counter()
    limits = [x for x in (cfg.deadline, None if cfg.time_limit is None
                          else t_start + cfg.time_limit) if x is not None]
    one = replace(cfg, time_limit=None, deadline=min(limits) if limits else None)
    total: TampResult | None = None
    dropped: set[int] = set()
    unproven = 0
    for r in range(cfg.rounds):
        if total is not None:
            seed = round_seed(cfg.seed, r)
            reseed = getattr(verifier, "reseed", None)
            if reseed is not None:
                reseed(seed)
            log.info("sampling round %d: every task plan was rejected, %d of them at a step "
                     "that no failure proved infeasible; the search and the verifier's draws "
                     "start again from seed %d", r + 1, unproven, seed)
            one = replace(one, seed=seed)
            if cfg.node_limit is not None:  # the limit counts every round's expansions
                one = replace(one, node_limit=cfg.node_limit - total.stats.expanded_nodes)
        search = new_search(one, dropped, total is not None)
        res = search.run()
        total = res if total is None else total.then(res)
        unproven = search.unproven_rejections()
        if res.status is not SearchStatus.UNSOLVABLE or search.dead or not unproven:
            break
        dropped = search.dropped
    assert total is not None  # cfg.rounds >= 1
    st = total.stats
    st.time_total = time.perf_counter() - t_start
    st.time_search = max(st.time_total - st.time_prediction - st.time_motion, 0.0)
    return total
