"""learn.metrics: AUC against the brute-force pairwise definition (ties count 1/2), the ROC
curve, threshold metrics on hand-checked examples, the breakdown and the outputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from learn.metrics import (
    BinaryMetrics,
    binary_metrics,
    breakdown,
    format_table,
    plot_roc,
    roc_auc,
    roc_curve,
)

GRASPS = ("top_x", "top_y", "front", "rear", "left", "right")


def brute_auc(scores, labels) -> float:
    """P(score of a positive > score of a negative) + 1/2 P(equal), over all pairs."""
    pos = [s for s, y in zip(scores, labels, strict=False) if y == 1]
    neg = [s for s, y in zip(scores, labels, strict=False) if y == 0]
    total = sum(1.0 if p > n else 0.5 if p == n else 0.0 for p in pos for n in neg)
    return total / (len(pos) * len(neg))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 1)), min_size=2, max_size=60))
def test_auc_equals_pairwise_definition_with_ties(pairs):
    # Scores drawn from a few values so that ties are common.
    scores = [s / 6 for s, _ in pairs]
    labels = [y for _, y in pairs]
    if len(set(labels)) < 2:
        assert math.isnan(roc_auc(scores, labels))
        return
    assert roc_auc(scores, labels) == pytest.approx(brute_auc(scores, labels), abs=1e-12)
    fpr, tpr, thr = roc_curve(scores, labels)
    assert np.trapezoid(tpr, fpr) == pytest.approx(brute_auc(scores, labels), abs=1e-12)
    assert fpr[0] == 0 and tpr[0] == 0 and fpr[-1] == 1 and tpr[-1] == 1
    assert np.all(np.diff(fpr) >= 0) and np.all(np.diff(tpr) >= 0)
    assert np.all(np.diff(thr) < 0)


def test_auc_known_values():
    assert roc_auc([0.1, 0.2, 0.8, 0.9], [0, 0, 1, 1]) == 1.0
    assert roc_auc([0.1, 0.2, 0.8, 0.9], [1, 1, 0, 0]) == 0.0
    assert roc_auc([0.5] * 6, [0, 1, 0, 1, 1, 0]) == 0.5
    # one inverted pair out of 4
    assert roc_auc([0.1, 0.6, 0.5, 0.9], [0, 0, 1, 1]) == pytest.approx(0.75)


def test_auc_large_random_matches_brute_force():
    rng = np.random.default_rng(3)
    y = rng.integers(0, 2, 400)
    s = np.round(rng.random(400) + 0.3 * y, 2)  # rounded: many ties
    assert roc_auc(s, y) == pytest.approx(brute_auc(s.tolist(), y.tolist()), abs=1e-12)


def test_threshold_metrics_hand_checked():
    probs = [0.9, 0.8, 0.3, 0.6, 0.2, 0.1, 0.5]
    labels = [1, 1, 1, 0, 0, 0, 0]
    m = binary_metrics(probs, labels)
    # predicted feasible (>= 0.5): 0.9 0.8 0.6 0.5 -> TP 2, FP 2; FN 1 (0.3); TN 2
    assert m.confusion == ((2, 2), (1, 2))
    assert m.tpr == pytest.approx(2 / 3)
    assert m.tnr == pytest.approx(2 / 4)
    assert m.precision == pytest.approx(2 / 4)
    assert m.f1 == pytest.approx(2 * 2 / (2 * 2 + 2 + 1))
    assert m.accuracy == pytest.approx(4 / 7)
    assert (m.n, m.n_pos) == (7, 3)


def test_undefined_metrics_are_nan_not_zero():
    m = binary_metrics([0.7, 0.2], [0, 0])
    assert math.isnan(m.auc) and math.isnan(m.tpr) and m.tnr == 0.5
    d = m.to_dict()
    assert d["auc"] is None and d["confusion"] == [[1, 1], [0, 0]]


def test_bad_inputs_rejected():
    with pytest.raises(ValueError):
        roc_auc([0.1, 0.2], [0, 1, 1])
    with pytest.raises(ValueError):
        roc_auc([0.1, 0.2], [0, 2])
    with pytest.raises(ValueError):
        roc_curve([0.1, 0.2], [1, 1])


def test_breakdown_selects_kind_and_grasp():
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 12, 500)
    labels = rng.integers(0, 2, 500)
    probs = rng.random(500)
    rows = breakdown(probs, labels, actions, GRASPS)
    assert list(rows) == ["all", "pick", "place", *GRASPS]
    assert rows["pick"].n == int((actions < 6).sum())
    assert rows["pick"].n + rows["place"].n == 500
    assert sum(rows[g].n for g in GRASPS) == 500
    sel = actions % 6 == 4
    assert rows["left"] == binary_metrics(probs[sel], labels[sel])
    assert isinstance(rows["all"], BinaryMetrics)


def test_format_table_and_png(tmp_path):
    rng = np.random.default_rng(1)
    labels = rng.integers(0, 2, 200)
    probs = np.clip(labels * 0.6 + rng.random(200) * 0.5, 0, 1)
    actions = rng.integers(0, 12, 200)
    rows = breakdown(probs, labels, actions, GRASPS)
    table = format_table(rows)
    lines = table.splitlines()
    assert lines[0].split()[:5] == ["subset", "n", "feas%", "F1", "AUC"]
    assert len(lines) == 2 + len(rows)
    assert f"{rows['all'].auc:5.3f}" in lines[2]
    out = plot_roc({"all": roc_curve(probs, labels)[:2]}, tmp_path / "sub" / "roc.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
