"""Calibration: the expected calibration error (properties on synthetic scores, hand-checked
bins), the temperature fit (it recovers a known temperature, keeps the order), the predictor
applying a checkpoint's temperature (and predicting exactly as before without one), and the
`calibrate` and `evaluate` commands end to end on real dataset files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from test_predictor import CFG, make_scene, queries
from test_train import rule_datasets  # noqa: F401  (a module-scoped fixture)

from geometry.errors import InputError
from learn import checkpoint
from learn.calibrate import (
    fit_temperature,
    isotonic_apply,
    isotonic_fit,
    nll,
    temperature_of,
    write_calibrated,
)
from learn.metrics import calibration, expected_calibration_error, plot_reliability
from learn.model import AFPNet
from learn.predictor import AfpPredictor

probs_and_labels = st.integers(1, 200).flatmap(lambda n: st.tuples(
    st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n),
    st.lists(st.integers(0, 1), min_size=n, max_size=n)))


def test_ece_of_calibrated_scores_is_near_zero_and_of_confident_wrong_scores_large():
    rng = np.random.default_rng(0)
    p = rng.uniform(size=60_000)
    y = rng.uniform(size=p.size) < p  # P(feasible | p) = p: calibrated by construction
    assert expected_calibration_error(p, y) < 0.01
    assert expected_calibration_error(np.where(y, 0.05, 0.95), y) == pytest.approx(0.95)
    # overconfident: the same ranking pushed to the ends is clearly miscalibrated
    z = np.log(p / (1 - p))
    assert expected_calibration_error(1 / (1 + np.exp(-3 * z)), y) > 0.1


def test_ece_and_mce_by_hand():
    # bins of width 1/15: 0.1 and 0.12 share bin 1, 0.9 is in bin 13, 1.0 in the last bin
    c = calibration([0.1, 0.12, 0.9, 1.0], [0, 1, 1, 1])
    assert c.count.sum() == 4 and c.count[1] == 2 and c.count[13] == 1 and c.count[14] == 1
    assert c.mean_p[1] == pytest.approx(0.11) and c.frac_pos[1] == 0.5
    assert c.ece == pytest.approx((2 * 0.39 + 0.1 + 0.0) / 4)
    assert c.mce == pytest.approx(0.39)
    assert math.isnan(c.mean_p[0]) and math.isnan(calibration([], []).ece)
    with pytest.raises(ValueError):
        calibration([1.5], [1])
    with pytest.raises(ValueError):
        calibration([0.5, 0.5], [1])


@settings(max_examples=40, deadline=None)
@given(probs_and_labels, st.randoms(use_true_random=False))
def test_ece_lies_in_0_1_below_mce_and_ignores_order(data, rnd):
    p, y = data
    c = calibration(p, y)
    assert 0.0 <= c.ece <= c.mce + 1e-12 <= 1.0 + 1e-12
    order = list(range(len(p)))
    rnd.shuffle(order)
    shuffled = calibration([p[i] for i in order], [y[i] for i in order])
    assert shuffled.ece == pytest.approx(c.ece, abs=1e-12)
    assert shuffled.mce == pytest.approx(c.mce, abs=1e-12)
    assert (shuffled.count == c.count).all()


def test_reliability_diagram_is_a_png(tmp_path):
    rng = np.random.default_rng(1)
    p = rng.uniform(size=500)
    y = rng.uniform(size=500) < p
    out = plot_reliability({"a": calibration(p, y), "b": calibration(p ** 2, y)},
                           tmp_path / "sub" / "rel.png")
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_temperature_fit_recovers_a_known_temperature_and_lowers_the_nll():
    rng = np.random.default_rng(2)
    true = rng.normal(0.0, 2.0, size=40_000)
    y = (rng.uniform(size=true.size) < 1 / (1 + np.exp(-true))).astype(int)
    for t in (0.5, 1.0, 3.0):
        logits = true * t  # a model t times too confident: the fit should find t
        fit = fit_temperature(logits, y)
        assert fit == pytest.approx(t, rel=0.05)
        assert nll(logits, y, fit) <= nll(logits, y, 1.0) + 1e-12
        assert nll(logits, y, fit) <= min(nll(logits, y, fit * 1.1), nll(logits, y, fit / 1.1))
    with pytest.raises(ValueError, match="both"):
        fit_temperature([1.0, 2.0], [1, 1])


def test_isotonic_fit_is_monotone_and_calibrates_its_own_data():
    rng = np.random.default_rng(3)
    s = rng.uniform(size=3000)
    y = rng.uniform(size=s.size) < s ** 3
    fit = isotonic_fit(s, y)
    assert (np.diff(fit[1]) >= -1e-12).all()
    q = isotonic_apply(fit, s)
    assert q.mean() == pytest.approx(y.mean())
    assert expected_calibration_error(q, y) < expected_calibration_error(s, y)


def test_temperature_of_reads_and_checks_the_metadata():
    assert temperature_of({}) == 1.0
    assert temperature_of({"calibration": {"temperature": 1.7}}) == 1.7
    for bad in (0, -1.0, float("nan"), "2", True):
        with pytest.raises(InputError, match="m.pt.*temperature"):
            temperature_of({"calibration": {"temperature": bad}}, "m.pt")
    with pytest.raises(InputError, match="malformed"):
        temperature_of({"calibration": [2.0]}, "m.pt")


@pytest.fixture
def model_file(tmp_path):
    torch.manual_seed(0)
    m = AFPNet(CFG)
    m.train()
    with torch.no_grad():
        m.encode(torch.rand(16, 10, 32, 32))
    m.eval()
    return checkpoint.save(m, tmp_path / "m.pt", extra={"note": "kept"})


def test_predictor_divides_logits_by_the_checkpoints_temperature(model_file, tmp_path):
    torch.set_num_threads(1)
    scene, picks, place_scene, places = queries(make_scene())
    net, _ = checkpoint.load(model_file)
    plain = AfpPredictor(net)
    from_file = AfpPredictor(model_file, engine="torch")
    assert from_file.temperature == 1.0
    p0 = plain.predict(scene, picks)
    # a checkpoint without a temperature predicts exactly as a bare model does
    assert np.array_equal(from_file.predict(scene, picks), p0)
    assert np.array_equal(from_file.predict_all(scene, "a", scene.placements["a"]),
                          plain.predict_all(scene, "a", scene.placements["a"]))
    # and the default numpy engine as torch does, to float32 rounding
    assert np.allclose(AfpPredictor(model_file).predict(scene, picks), p0, atol=1e-6)

    hot = write_calibrated(model_file, tmp_path / "hot.pt", {"method": "temperature",
                                                             "temperature": 2.5})
    raw, new = checkpoint.read(model_file), checkpoint.read(hot)
    assert all(torch.equal(raw["state_dict"][k], new["state_dict"][k])
               for k in raw["state_dict"])
    assert new["meta"]["note"] == "kept" and new["meta"]["calibration"]["temperature"] == 2.5
    cal = AfpPredictor(hot)
    assert cal.temperature == 2.5
    logit0 = np.log(p0 / (1 - p0))
    assert np.allclose(cal.predict(scene, picks), 1 / (1 + np.exp(-logit0 / 2.5)), atol=1e-9)
    all0 = plain.predict_all(place_scene, "a", places[0][1])
    all_t = cal.predict_all(place_scene, "a", places[0][1])
    assert np.allclose(np.log(all_t / (1 - all_t)), np.log(all0 / (1 - all0)) / 2.5, atol=1e-7)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["platt", "temperature"])
def test_cli_calibrate_then_evaluate(rule_datasets, model_file, tmp_path, capsys,  # noqa: F811
                                     method):
    from afp_pddl.cli.main import main
    from learn.calibrate import calibration_of

    model = model_file
    cal = tmp_path / "cal.pt"
    rc = main(["calibrate", "--model", str(model), "--data", str(rule_datasets / "val"),
               "--out", str(cal), "--threads", "1", "--method", method])
    out, err = capsys.readouterr()
    assert rc == 0, err
    _, meta = checkpoint.load(cal)
    entry = meta["calibration"]
    fitted = calibration_of(meta, cal)
    assert entry["method"] == fitted.method == method
    if method == "temperature":
        assert f"temperature {entry['temperature']:.4f}" in out
    else:
        assert f"platt a {entry['a']:.4f}  b {entry['b']:.4f}" in out
        assert all(type(entry[k]) is float for k in ("a", "b", "val_nll"))
    assert entry["fitted_on"] == str(rule_datasets / "val") and entry["mirror"] is False
    assert entry["data_manifest"]["counts"]["scenes"] == 4
    assert entry["val_nll"] == entry["nll_after"] <= entry["nll_before"] + 1e-12

    reports = {}
    for name, extra in (("cal", []), ("off", ["--no-calibration"])):
        rc = main(["evaluate", "--model", str(cal), "--data", str(rule_datasets / "val"),
                   "--out", str(tmp_path / name), *extra])
        out, err = capsys.readouterr()
        assert rc == 0, err
        assert "ECE" in out and (tmp_path / name / "reliability.png").read_bytes()[:4] == \
            b"\x89PNG"
        assert f"calibration {fitted.describe() if name == 'cal' else 'none'}" in out
        reports[name] = json.loads((tmp_path / name / "metrics.json").read_text())
    assert reports["cal"]["calibration"] == fitted.to_dict()
    assert reports["off"]["calibration"] == {"method": "none"}
    assert reports["off"]["ece"] == pytest.approx(entry["ece_before"])
    assert reports["cal"]["ece"] == pytest.approx(entry["ece_after"])
    # both keep the order (AUC); one temperature also keeps p = 0.5 (the confusion matrix)
    assert reports["cal"]["rows"]["all"]["auc"] == reports["off"]["rows"]["all"]["auc"]
    if method == "temperature":
        assert reports["cal"]["temperature"] == entry["temperature"]
        assert reports["cal"]["rows"]["all"]["confusion"] == \
            reports["off"]["rows"]["all"]["confusion"]

    rc = main(["calibrate", "--model", str(tmp_path / "nope.pt"), "--data",
               str(rule_datasets / "val"), "--out", str(tmp_path / "x.pt")])
    captured = capsys.readouterr()
    assert rc == 2 and "nope.pt" in captured.err and captured.out == ""
