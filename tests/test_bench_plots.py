"""The benchmark pictures: bench.plot_tamp (bars per problem) and bench.roc_models (ROC panels)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from bench import plot_tamp, roc_models


def runs() -> list[dict]:
    out = []
    for prob, feasible in (("reorder-2", True), ("swap-5", True), ("infeasible-wide-2", False)):
        for k, pred in enumerate(("none", "oracle", "afpnet")):
            for seed in range(2):
                out.append({"problem": prob, "predictor": pred, "seed": seed, "search": "default",
                            "feasible": feasible,
                            "status": "solved" if feasible else "unsolvable",
                            "infeasible_task_plans": 3 - k + seed, "time_total": 4.0 - k,
                            "time_prediction": 0.5 * k, "time_motion": 1.5})
    out[0]["status"] = "time limit"
    out.append({"problem": "swap-5", "predictor": "none", "seed": 9, "status": "error"})
    return out


def test_plot_tamp_draws_every_problem_and_predictor(tmp_path: Path) -> None:
    out = plot_tamp.plot_runs(runs(), tmp_path / "t.png")
    img = imread(out)
    assert img.shape[0] >= 300 and img.shape[1] >= 700
    assert len(np.unique(img.reshape(-1, img.shape[2]), axis=0)) > 20
    # fewer problems: a different picture
    fewer = plot_tamp.plot_runs([r for r in runs() if r["problem"] == "swap-5"],
                                tmp_path / "f.png")
    assert imread(fewer).shape != img.shape or not np.array_equal(imread(fewer), img)
    with pytest.raises(ValueError, match="no runs"):
        plot_tamp.plot_runs([{"problem": "x", "predictor": "none", "status": "error"}],
                            tmp_path / "e.png")


def test_plot_tamp_reads_the_json_of_bench_tamp(tmp_path: Path, capsys) -> None:
    path = tmp_path / "runs.json"
    path.write_text(json.dumps(runs()))
    assert plot_tamp.main([str(path), "--out", str(tmp_path / "p.png")]) == 0
    assert (tmp_path / "p.png").stat().st_size > 10_000
    path.write_text('{"not": "runs"}')
    assert plot_tamp.main([str(path), "--out", str(tmp_path / "q.png")]) == 2
    assert "expected the list of runs" in capsys.readouterr().err


def test_roc_panels_one_curve_per_model(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    labels = rng.integers(0, 2, 400)
    action = rng.integers(0, 12, 400)
    good = np.clip(labels * 0.6 + rng.random(400) * 0.5, 0, 1)
    bad = rng.random(400)
    grasps, kinds = tuple("abcdef"), ("pick", "place")
    per = {"good": roc_models.curves_of(good, labels, action, grasps, kinds),
           "random": roc_models.curves_of(bad, labels, action, grasps, kinds)}
    assert set(per["good"]) == {"all", "pick", "place"}
    assert per["good"]["all"][2] > 0.9 > per["random"]["all"][2]
    assert per["good"]["pick"][3] + per["good"]["place"][3] == 400
    img = imread(roc_models.plot(per, tmp_path / "roc.png", "test"))
    assert img.shape[1] > 2 * img.shape[0]          # three panels side by side
