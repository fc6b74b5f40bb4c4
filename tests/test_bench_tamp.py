"""bench/tamp.py without planning: the benchmark set it reads, the problem selection, how a
run's ending is summarised, the table, and a run that fails to load."""

from __future__ import annotations

import pytest

from bench import tamp


def test_load_set_reads_the_manifest():
    entries = tamp.load_set()
    names = [e.name for e in entries]
    assert set(tamp.BUNDLED) <= set(names)
    assert any(not e.feasible for e in entries)
    for e in entries:
        assert (tamp.ROOT / e.domain).is_file() and (tamp.ROOT / e.problem).is_file()


def test_select():
    entries = tamp.load_set()
    assert tamp.select(entries, "all") == entries
    assert [e.name for e in tamp.select(entries, "bundled")] == list(tamp.BUNDLED)
    assert [e.name for e in tamp.select(entries, "rack-3,swap-2")] == ["rack-3", "swap-2"]
    with pytest.raises(SystemExit, match="nope"):
        tamp.select(entries, "swap-2,nope")


def test_search_variants_by_name():
    assert tamp.search_kwargs("default") == {}
    assert tamp.search_kwargs("lps=10") == {"level_per_step": 10.0}
    assert tamp.search_kwargs("tau=0.8/0.5/0") == {"thresholds": (0.8, 0.5, 0.0)}
    with pytest.raises(SystemExit, match="tau=A/B/../0"):
        tamp.search_kwargs("nope")


def test_outcome_puts_the_expected_ending_first():
    runs = [{"status": "solved"}, {"status": "time limit"}, {"status": "solved"}]
    assert tamp.outcome(runs, feasible=True) == "solved 2/3, time limit 1"
    runs = [{"status": "unsolvable"}, {"status": "time limit"}]
    assert tamp.outcome(runs, feasible=False) == "no plan 1/2, time limit 1"
    assert tamp.outcome([{"status": "time limit"}], feasible=False) == "no plan 0/1, time limit 1"


def test_table_means_and_paper_columns():
    entry = tamp.Entry("reorder-5", "d.pddl", "p.pddl", feasible=True)
    stats = dict.fromkeys(tamp.COLS, 1.0)
    runs = [dict(stats, problem="reorder-5", predictor="none", search="default",
                 status="solved", infeasible_task_plans=k, plan_length=None) for k in (2, 4)]
    (row,) = tamp.table_rows([entry], ["none"], ["default"], runs)
    assert len(row) == len(tamp.HEAD)
    cells = dict(zip(tamp.HEAD, row, strict=False))
    assert cells["runs"] == "solved 2/2"
    assert cells["inf.TP"] == "3.0" and cells["length"] == "-"
    assert cells["paper: inf.TP"] == "5.0"
    assert cells["pred. %"] == "100"  # every time column is 1.0 here
    text = tamp.markdown(tamp.HEAD, [row])
    lines = text.splitlines()
    assert len(lines) == 3 and all(ln.startswith("|") and ln.endswith("|") for ln in lines)


def test_a_run_that_fails_to_load_is_recorded():
    entry = tamp.Entry("missing", "no/domain.pddl", "no/missing.pddl", feasible=True)
    r = tamp.run_one(tamp.Job(entry, "none", 0, 1.0, None, "default"))
    assert r["status"] == "error" and r["problem"] == "missing" and r["error"]
