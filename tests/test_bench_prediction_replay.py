"""bench/prediction_replay.py: one planner run's AFP-Net calls, recorded and timed again."""

from __future__ import annotations

from bench import prediction_replay


def test_a_recorded_run_replays_its_calls(capsys):
    assert prediction_replay.main(["--problems", "swap-2,infeasible-wide-2", "--repeats", "1"]) \
        == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| swap-2")]
    assert len(rows) == 1 and "infeasible-wide-2" not in out  # no plan: nothing to replay
    calls, queries, best = (float(x) for x in rows[0].split("|")[2:5])
    assert calls >= 1 and queries >= calls and best > 0
