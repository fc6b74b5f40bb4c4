"""Every corpus problem is solved by the default GBFS within 60 s in total, and every plan it
returns is valid for our lifted validator, with the cost the planner reports."""

from __future__ import annotations

import time

import pytest
from pddl_corpus import PROBLEMS, gbfs_result

from afp_pddl.pddl import load
from afp_pddl.pddl.plan_io import parse_plan
from afp_pddl.planning.validate import validate_plan


@pytest.mark.slow
def test_gbfs_solves_the_whole_corpus_within_60_s():
    start = time.perf_counter()
    unsolved = [p.id for p in PROBLEMS if not gbfs_result(p).solved]
    elapsed = time.perf_counter() - start
    assert not unsolved
    assert elapsed < 60, f"{elapsed:.1f} s for the folder"


@pytest.mark.parametrize("p", PROBLEMS, ids=lambda p: p.id)
def test_plan_validates(p):
    result = gbfs_result(p)
    assert result.solved
    domain, problem = load(p.domain, p.problem)
    steps = parse_plan(result.plan_text())  # through the file format, as a user would
    verdict = validate_plan(domain, problem, steps)
    assert verdict.valid, verdict.message()
    assert verdict.cost == result.cost
    if p.optimal is not None:
        assert result.cost >= p.optimal
