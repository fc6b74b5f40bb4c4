"""Post-hoc calibration of AFP-Net's probabilities: temperature scaling, fitted on validation
logits and kept in the checkpoint's metadata; isotonic regression for comparison.

Temperature scaling divides every logit by one number T > 0, fitted to minimise the negative
log-likelihood (NLL) of the validation labels. It keeps the order of the predictions (AUC is
unchanged) and moves each p towards 0.5 (T > 1) or away from it (T < 1); p = 0.5 stays where it
is, so F1, TPR and TNR at threshold 0.5 do not change either. It has one parameter, so a few
thousand validation actions fit it well. The NLL of logits z / T is convex in 1 / T, hence
unimodal in log T, and a bounded golden-section search on log T finds its minimum.

A calibrated checkpoint holds, in `meta["calibration"]`, the method, T, the data it was fitted on
and the figures before and after; the tensors are those of the uncalibrated model, so the same
weights serve with and without it. `temperature_of(meta)` reads T back (1.0 when there is none,
so an uncalibrated checkpoint predicts exactly as it did).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from geometry.errors import InputError, Location

META_KEY = "calibration"
# T is searched in [1 / 20, 20]: far wider than any useful temperature, narrow enough that
# the search never divides by (almost) zero.
LOG_T_BOUNDS = (-math.log(20.0), math.log(20.0))


def nll(logits, labels, temperature: float = 1.0) -> float:
    """Mean binary cross-entropy (nats) of sigmoid(logits / temperature) against 0/1 labels,
    computed stably from the logits (softplus(z) - y z)."""
    z = np.asarray(logits, dtype=np.float64).ravel() / float(temperature)
    y = np.asarray(labels, dtype=np.float64).ravel()
    if z.shape != y.shape:
        raise ValueError(f"{z.size} logits but {y.size} labels")
    if not z.size:
        return float("nan")
    return float(np.mean(np.logaddexp(0.0, z) - y * z))


def fit_temperature(logits, labels, tol: float = 1e-5) -> float:
    """The T in exp(LOG_T_BOUNDS) that minimises `nll(logits, labels, T)`: golden-section
    search on log T to a bracket narrower than `tol`. ValueError without both classes (with
    one class only the NLL falls towards T -> 0 or T -> inf, and no T is meaningful)."""
    z = np.asarray(logits, dtype=np.float64).ravel()
    y = np.asarray(labels).ravel()
    if z.shape != y.shape:
        raise ValueError(f"{z.size} logits but {y.size} labels")
    if not np.isfinite(z).all():
        raise ValueError("logits must be finite")
    if not (np.any(y == 1) and np.any(y == 0)):
        raise ValueError("fitting a temperature needs both feasible and infeasible examples")
    y = y.astype(np.float64)
    inv_phi = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = LOG_T_BOUNDS
    c, d = b - inv_phi * (b - a), a + inv_phi * (b - a)
    fc, fd = nll(z, y, math.exp(c)), nll(z, y, math.exp(d))
    while b - a > tol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - inv_phi * (b - a)
            fc = nll(z, y, math.exp(c))
        else:
            a, c, fc = c, d, fd
            d = a + inv_phi * (b - a)
            fd = nll(z, y, math.exp(d))
    return math.exp(0.5 * (a + b))


def temperature_of(meta: dict, source: str | Path = "<checkpoint>") -> float:
    """The temperature a checkpoint's metadata asks for: `meta["calibration"]["temperature"]`,
    or 1.0 when the checkpoint is not calibrated. InputError naming `source` if the entry is
    there but is not a finite positive number."""
    cal = meta.get(META_KEY)
    if cal is None:
        return 1.0
    where = Location(str(source))
    if not isinstance(cal, dict) or "temperature" not in cal:
        raise InputError("malformed calibration metadata: expected a dict with a "
                         "'temperature'", where, key=META_KEY)
    t = cal["temperature"]
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t <= 0:
        raise InputError(f"calibration temperature must be a finite positive number, got {t!r}",
                         where, key=f"{META_KEY}.temperature")
    return float(t)


@dataclass(frozen=True)
class TemperatureFit:
    """A fitted temperature and what it does on the data it was fitted on."""

    temperature: float
    n: int
    nll_before: float
    nll_after: float
    ece_before: float
    ece_after: float
    mce_before: float
    mce_after: float


def fit_report(logits, labels) -> TemperatureFit:
    """`fit_temperature` and the NLL, ECE and MCE (15 bins) before and after it."""
    from learn.metrics import calibration

    z = np.asarray(logits, dtype=np.float64).ravel()
    t = fit_temperature(z, labels)
    before, after = calibration(_sigmoid(z), labels), calibration(_sigmoid(z / t), labels)
    return TemperatureFit(t, int(z.size), nll(z, labels), nll(z, labels, t),
                          before.ece, after.ece, before.mce, after.mce)


def calibration_meta(fit: TemperatureFit, data: str, data_manifest: dict,
                     mirror: bool) -> dict:
    """The `meta["calibration"]` entry of a checkpoint calibrated by `fit` on dataset `data`
    (its manifest's scalar fields), with mirror averaging on or off as the logits were."""
    return {"method": "temperature", **asdict(fit), "fitted_on": data,
            "data_manifest": data_manifest, "mirror": bool(mirror),
            "applies_to": "logits, after mirror averaging: p = sigmoid(logit / temperature)"}


def write_calibrated(model_path: str | Path, out: str | Path, calibration: dict) -> Path:
    """Write the checkpoint at `model_path` to `out` with `calibration` as its
    `meta["calibration"]` (replacing any there): the same config and tensors, bit for bit, and
    no resumable training state (a calibrated model is for prediction)."""
    from learn import checkpoint

    payload = checkpoint.read(model_path)
    model = checkpoint.build(payload, model_path)  # not flushed: the tensors stay as they are
    meta = {**payload["meta"], META_KEY: calibration}
    return checkpoint.save(model, out, extra=meta)


def isotonic_fit(scores, labels) -> tuple[np.ndarray, np.ndarray]:
    """Isotonic regression of 0/1 labels on scores (pool-adjacent-violators): (x, y) with x the
    sorted distinct scores and y the fitted non-decreasing frequency at each; `isotonic_apply`
    interpolates between them. For comparison with temperature scaling in measurements."""
    s = np.asarray(scores, dtype=np.float64).ravel()
    lab = np.asarray(labels, dtype=np.float64).ravel()
    xs, inv = np.unique(s, return_inverse=True)
    w = np.bincount(inv).astype(np.float64)
    v = np.bincount(inv, weights=lab) / w
    # blocks as a stack of (value, weight, number of distinct scores)
    vals: list[float] = []
    wts: list[float] = []
    lens: list[int] = []
    for vi, wi in zip(v, w, strict=True):
        vals.append(float(vi))
        wts.append(float(wi))
        lens.append(1)
        while len(vals) > 1 and vals[-2] > vals[-1]:
            w2 = wts[-2] + wts[-1]
            vals[-2] = (vals[-2] * wts[-2] + vals[-1] * wts[-1]) / w2
            wts[-2] = w2
            lens[-2] += lens[-1]
            del vals[-1], wts[-1], lens[-1]
    return xs, np.repeat(np.array(vals), np.array(lens, dtype=np.int64))


def isotonic_apply(fit: tuple[np.ndarray, np.ndarray], scores) -> np.ndarray:
    """Calibrated probabilities of `scores` under an `isotonic_fit`."""
    xs, ys = fit
    return np.interp(np.asarray(scores, dtype=np.float64), xs, ys)


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-z))
