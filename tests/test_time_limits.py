"""Time limits hold in every pass of the classical planner, not only in its search loop: a
problem whose grounding alone takes far longer than the limit stops at the limit."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from afp_pddl.pddl import load
from afp_pddl.planning.deadline import Deadline, TimeLimitReached
from afp_pddl.planning.grounding import ground, prune_irrelevant
from afp_pddl.planning.heuristics import HFF
from afp_pddl.planning.planner import plan, plan_problem
from afp_pddl.planning.search import SearchStatus

ROOT = Path(__file__).resolve().parents[1]
BENCH_PP = ROOT / "benchmarks" / "tamp" / "pick-place"
LOGISTICS = ROOT / "benchmarks" / "pddl" / "logistics00" / "domain.pddl"


def logistics_problem(cities: int, packages: int, planes: int) -> str:
    """A logistics00 problem (IPC 2000's shape: an airport, a post office and a truck per
    city) whose grounding grows with cities * (packages + planes)."""
    objs, init, goal = [], [], []
    for c in range(cities):
        apt, pos, cit, tru = f"apt{c}", f"pos{c}", f"cit{c}", f"tru{c}"
        objs += [apt, pos, cit, tru]
        init += [f"(airport {apt})", f"(location {apt})", f"(location {pos})",
                 f"(city {cit})", f"(truck {tru})", f"(at {tru} {pos})",
                 f"(in-city {apt} {cit})", f"(in-city {pos} {cit})", f"(in-city {tru} {cit})"]
    for a in range(planes):
        objs.append(f"apn{a}")
        init += [f"(airplane apn{a})", f"(at apn{a} apt{a % cities})"]
    for p in range(packages):
        objs.append(f"obj{p}")
        init += [f"(package obj{p})", f"(at obj{p} pos{p % cities})"]
        goal.append(f"(at obj{p} apt{(p * 7 + 3) % cities})")
    return (f"(define (problem big) (:domain logistics) (:objects {' '.join(objs)})\n"
            f"(:init {' '.join(init)})\n(:goal (and {' '.join(goal)})))\n")


@pytest.fixture(scope="module")
def big_problem(tmp_path_factory) -> Path:
    """Grounds in seconds (about 50k operators; 3.5 s loaded), far past the limits below."""
    path = tmp_path_factory.mktemp("big") / "logistics-big.pddl"
    path.write_text(logistics_problem(cities=30, packages=100, planes=6))
    return path


def test_deadline_checks_and_leftover_time():
    assert Deadline().left() is None and not Deadline().passed()
    Deadline().check()
    gone = Deadline.after(-1.0)
    assert gone.passed() and gone.left() == 0.0
    with pytest.raises(TimeLimitReached):
        gone.check()
    assert 9.0 < Deadline.after(10.0).left() <= 10.0


def test_every_pass_raises_at_a_passed_deadline(big_problem):
    domain, problem = load(LOGISTICS, big_problem)
    with pytest.raises(TimeLimitReached):
        ground(domain, problem, deadline=Deadline.after(0.0))
    small_d, small_p = load(LOGISTICS, LOGISTICS.parent / "problogistics-4-0.pddl")
    task = ground(small_d, small_p)
    with pytest.raises(TimeLimitReached):
        prune_irrelevant(task, Deadline.after(-1.0))
    with pytest.raises(TimeLimitReached):
        HFF(task, Deadline.after(-1.0))


@pytest.mark.parametrize("limit", [0.5, 1.5])
def test_plan_stops_at_its_limit_during_grounding(big_problem, limit):
    t0 = time.perf_counter()
    result = plan(LOGISTICS, big_problem, time_limit=limit)
    wall = time.perf_counter() - t0
    assert result.status is SearchStatus.TIME_LIMIT
    # the checks come every few milliseconds; the rest is freeing the partial grounding
    assert wall < limit * 1.1 + 0.3, wall


def test_a_raised_limit_keeps_the_partial_work(big_problem):
    domain, problem = load(LOGISTICS, big_problem)
    with pytest.raises(TimeLimitReached):
        plan_problem(domain, problem, time_limit=0.2, raise_time_limit=True)


def test_a_generous_limit_changes_nothing():
    domain = ROOT / "benchmarks" / "pddl" / "blocks" / "domain.pddl"
    problem = domain.parent / "probBLOCKS-4-2.pddl"
    a = plan(domain, problem, optimal=True)
    b = plan(domain, problem, optimal=True, time_limit=60)
    assert a.solved and b.solved and a.plan_text() == b.plan_text() and a.cost == 6


def test_verify_stops_at_its_limit_on_a_long_plan(tmp_path):
    """A valid plan of 400k steps (a box moved back and forth, then the real plan): reading,
    mapping and replaying it takes far longer than the limit, which holds from process
    start."""
    import subprocess
    import sys

    d = ROOT / "domains" / "pick-place"
    loop = ["(pick red front a-low-1)", "(place red front a-low-2)",
            "(pick red front a-low-2)", "(place red front a-low-1)"]
    plan_file = tmp_path / "long.plan"
    plan_file.write_text("\n".join(loop * 100_000 + [
        "(pick red front a-low-1)", "(place red front b-up-1)",
        "(pick green front a-up-1)", "(place green front b-low-1)"]) + "\n")
    limit = 5.0  # past the start-up (imports, PyBullet, the grounding) even on a busy machine
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "afp_pddl.cli.main", "verify",
                           str(d / "domain.pddl"), str(d / "reorder-2.pddl"), str(plan_file),
                           "--time-limit", str(limit)], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    wall = time.perf_counter() - t0
    assert proc.returncode == 3, proc.stderr
    assert "time limit reached" in proc.stderr and proc.stdout == ""
    assert wall < limit * 1.1 + 0.2, wall  # 0.2 s: starting the process, before its clock


def test_the_oracle_and_the_verifier_stop_at_the_motion_deadline():
    """Past the deadline the oracle checks nothing more (its answers so far stand, the rest
    are 1 and not remembered) and the verifier starts no step: the search then stops at its
    own limit instead of finishing a batch of checks."""
    from afp_pddl.tamp.predictors import OraclePredictor
    from afp_pddl.tamp.solve import load_problem
    from afp_pddl.tamp.verifier import GeometricVerifier
    from geometry.motion import MotionSettings

    d = ROOT / "domains" / "pick-place"
    tp = load_problem(d / "domain.pddl", d / "reorder-2.pddl")
    ops = tp.task.applicable(tp.task.init)
    assert len(ops) >= 4
    late = MotionSettings(deadline=time.perf_counter() - 1.0)
    assert late.passed() and late.capped().budget == pytest.approx(1e-3)
    oracle = OraclePredictor(tp.bridge, late)
    try:
        assert list(oracle.predict(tp.task.init, ops)) == [1.0] * len(ops)
        assert oracle.stats.geometric_checks == 0 and not oracle._cache
    finally:
        oracle.close()
    with GeometricVerifier(tp.bridge, late, cache=False) as verifier:
        verdict = verifier.verify([ops[0]])
    assert not verdict.ok and verdict.result is not None and verdict.result.timed_out
    assert verdict.motion_calls == 0 and verdict.failed_index == 0


def test_a_limit_shorter_than_start_up_stops_the_process_while_it_starts(tmp_path):
    """From the shell, the limit holds from the process's start: a limit that ends while the
    command is still importing and parsing stops it there, with exit 3 and one line."""
    import subprocess
    import sys

    out = tmp_path / "p.plan"
    proc = subprocess.run([sys.executable, "-m", "afp_pddl.cli.main", "plan",
                           str(BENCH_PP / "domain.pddl"), str(BENCH_PP / "unpack-10-packed.pddl"),
                           "--time-limit=0.02", "--out", str(out)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.strip() == "time limit reached (0.02 s): stopped"
    assert proc.stdout == "" and not out.exists()


@pytest.mark.parametrize("words, limit", [
    (["plan", "d", "p", "--time-limit", "2.5"], 2.5),
    (["plan", "d", "p", "--time-limit=1"], 1.0),
    (["plan", "d", "p"], None),
    (["plan", "d", "p", "--time-limit", "-1"], None),    # the parser reports it
    (["plan", "d", "p", "--time-limit", "nan"], None),
    (["plan", "d", "p", "--time-limit", "inf"], None),
    (["plan", "d", "p", "--time-limit"], None),
    (["plan", "--", "--time-limit", "3"], None),          # after --: file names
])
def test_the_early_alarm_reads_the_limit_as_the_parser_will(words, limit):
    from afp_pddl.cli.main import shell_time_limit

    assert shell_time_limit(words) == limit
