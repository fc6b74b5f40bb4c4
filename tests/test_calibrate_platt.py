"""Platt calibration: the fit recovers a known scale and offset and minimises the NLL, refuses
data it cannot fit; `calibration_of` reads every form of checkpoint metadata (none, an old
temperature-only entry, Platt's) into probabilities that are exactly what the formula says,
names the file and key of a malformed entry, and imports no torch; the packaged default weights
carry the Platt calibration their manifest records."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from geometry.errors import InputError
from learn.calibrate import (
    NO_CALIBRATION,
    Calibration,
    calibration_meta,
    calibration_of,
    fit_platt,
    fit_report,
    nll,
    temperature_of,
)


def plain_sigmoid(z):
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-np.asarray(z, dtype=np.float64)))


def biased_logits(a: float, b: float, n: int = 40_000, seed: int = 0):
    """Logits z whose calibrated probability is sigmoid(a z + b), with labels drawn from it."""
    rng = np.random.default_rng(seed)
    true = rng.normal(0.0, 2.5, size=n)
    y = (rng.uniform(size=n) < plain_sigmoid(true)).astype(int)
    return (true - b) / a, y


@pytest.mark.parametrize("a,b", [(1.0, 0.0), (1.1, -0.55), (0.5, 1.0), (2.0, -2.0)])
def test_platt_fit_recovers_a_known_scale_and_offset(a, b):
    z, y = biased_logits(a, b)
    fa, fb = fit_platt(z, y)
    assert fa == pytest.approx(a, rel=0.05) and fb == pytest.approx(b, abs=0.05)
    best = nll(fa * z + fb, y)
    for da, db in ((0.02, 0), (-0.02, 0), (0, 0.02), (0, -0.02)):
        assert best <= nll((fa + da) * z + fb + db, y)
    assert best <= nll(z, y) + 1e-12


def test_platt_corrects_an_offset_that_a_temperature_cannot():
    z, y = biased_logits(1.0, -0.6, seed=1)
    platt, temp = fit_report(z, y, "platt"), fit_report(z, y, "temperature")
    assert platt.ece_after < 0.01 < temp.ece_after
    assert platt.nll_after < temp.nll_after <= temp.nll_before + 1e-12


def test_platt_fit_refuses_data_it_cannot_fit():
    with pytest.raises(ValueError, match="both"):
        fit_platt([1.0, 2.0], [1, 1])
    with pytest.raises(ValueError, match="separate"):
        fit_platt([-3.0, -1.0, 1.0, 3.0], [0, 0, 1, 1])
    with pytest.raises(ValueError, match="not positive"):
        fit_platt([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0], [1, 1, 0, 1, 0, 0])
    with pytest.raises(ValueError, match="finite"):
        fit_platt([0.0, float("nan")], [0, 1])
    with pytest.raises(ValueError, match="unknown calibration method"):
        fit_report([0.0, 1.0], [0, 1], "isotonic")


def test_no_calibration_is_exactly_the_plain_sigmoid():
    rng = np.random.default_rng(2)
    z = np.concatenate([rng.normal(0.0, 6.0, size=1000), [-800.0, 0.0, 800.0]])
    cal = calibration_of({"note": "no calibration here"})
    assert cal is NO_CALIBRATION and cal.is_identity
    p = cal.probabilities(z)
    assert p.dtype == np.float64 and np.array_equal(p, plain_sigmoid(z))
    assert p[-3] == 0.0 and p[-1] == 1.0
    # any shape, float32 in: the same as the float64 logits
    assert np.array_equal(cal.probabilities(z[:6].astype(np.float32).reshape(2, 3)),
                          plain_sigmoid(z[:6].astype(np.float32)).reshape(2, 3))


def test_an_old_temperature_only_entry_predicts_as_before():
    z = np.linspace(-12.0, 12.0, 97)
    for meta in ({"calibration": {"temperature": 2.5}},
                 {"calibration": {"method": "temperature", "temperature": 2.5,
                                  "nll_before": 0.3}}):
        cal = calibration_of(meta, "old.pt")
        assert cal.method == "temperature" and temperature_of(meta) == 2.5
        assert np.array_equal(cal.probabilities(z), plain_sigmoid(z / 2.5))


def test_a_platt_entry_gives_sigmoid_of_a_z_plus_b():
    z = np.linspace(-12.0, 12.0, 97)
    meta = {"calibration": {"method": "platt", "a": 1.0958, "b": -0.5558}}
    cal = calibration_of(meta, "m.pt")
    assert cal == Calibration.platt(1.0958, -0.5558)
    assert np.array_equal(cal.probabilities(z), plain_sigmoid(1.0958 * z - 0.5558))
    assert cal.describe() == "platt sigmoid(1.096 z - 0.5558)"
    assert calibration_of({"calibration": cal.to_dict()}) == cal
    assert temperature_of(meta) == 1.0  # a Platt scaling has no temperature


@pytest.mark.parametrize("entry,key", [
    ({"method": "platt", "b": 0.1}, "calibration.a"),
    ({"method": "platt", "a": 0.0, "b": 0.1}, "calibration.a"),
    ({"method": "platt", "a": -1.0, "b": 0.1}, "calibration.a"),
    ({"method": "platt", "a": 1.0, "b": float("nan")}, "calibration.b"),
    ({"method": "platt", "a": 1.0, "b": True}, "calibration.b"),
    ({"method": "platt", "a": "1", "b": 0.0}, "calibration.a"),
    ({"method": "isotonic"}, "calibration.method"),
    ({"method": "temperature", "temperature": -2.0}, "calibration.temperature"),
    ([1.0, 0.0], "calibration"),
])
def test_malformed_entries_name_the_file_and_the_key(entry, key):
    with pytest.raises(InputError) as err:
        calibration_of({"calibration": entry}, "weights/m.pt")
    text = str(err.value)
    assert "weights/m.pt" in text and key in text


def test_calibration_meta_holds_plain_floats_that_read_back():
    z, y = biased_logits(1.2, -0.4, n=5000, seed=3)
    fit = fit_report(z, y)
    meta = calibration_meta(fit, "/data/val", {"seed": 2}, mirror=True)
    assert meta["method"] == "platt" and meta["fitted_on"] == "/data/val"
    assert meta["val_nll"] == fit.nll_after and meta["mirror"] is True
    assert all(type(meta[k]) is float for k in ("a", "b", "val_nll", "ece_after"))
    assert calibration_of({"calibration": json.loads(json.dumps(meta))}) == fit.calibration


def test_the_calibration_api_imports_no_torch():
    code = ("import sys, numpy as np; from learn.calibrate import calibration_of; "
            "calibration_of({}).probabilities(np.zeros(3)); "
            "assert 'torch' not in sys.modules, 'torch imported'")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_packaged_default_weights_carry_the_calibration_their_manifest_records():
    from learn import checkpoint
    from learn.predictor import DEFAULT_WEIGHTS, AfpPredictor

    _, meta = checkpoint.load(DEFAULT_WEIGHTS)
    man = json.loads((DEFAULT_WEIGHTS.parent / "manifest.json").read_text())["calibration"]
    cal = calibration_of(meta, DEFAULT_WEIGHTS)
    assert cal == Calibration.platt(man["a"], man["b"]) and cal.a > 0
    assert meta["calibration"]["mirror"] is True
    # fitted on the validation seed (2), not on the test seed (3) its figures are measured on
    assert meta["calibration"]["data_manifest"]["config"]["seed"] == 2
    assert meta["calibration"]["n"] == man["val"]["n"]
    # the predictor of today (temperature only) still loads them, with no temperature
    assert AfpPredictor("default", threads=1).temperature == 1.0
