"""Post-hoc calibration of AFP-Net's probabilities, fitted on validation logits and kept in the
checkpoint's metadata: Platt scaling (the default) or temperature scaling; isotonic regression
for comparison in measurements.

Platt scaling maps a logit z to sigmoid(a z + b), with a > 0 and b fitted to minimise the
negative log-likelihood (NLL) of the validation labels. The scale a corrects over- or
under-confidence, the offset b a bias towards one class (such as the one a class-weighted
training loss leaves); a one-parameter temperature (a = 1 / T, b = 0) cannot correct an offset.
Both keep the order of the predictions, so AUC is unchanged; an offset moves the p = 0.5
threshold and so F1, TPR and TNR at 0.5 with it. Two parameters are fitted well by a few
thousand validation actions.

A calibrated checkpoint holds, in `meta["calibration"]`, the method and its parameters as plain
floats, the data it was fitted on and the figures before and after; the tensors are those of the
uncalibrated model, so the same weights serve with and without it. `calibration_of(meta)` reads
it back as a `Calibration` whose `probabilities(logits)` is numpy only (no torch), and is
exactly the plain sigmoid for an uncalibrated checkpoint, so that one predicts as it did.
`temperature_of(meta)` reads a temperature calibration only (the entry checkpoints had before
Platt scaling existed).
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


def _fit_data(logits, labels, what: str) -> tuple[np.ndarray, np.ndarray]:
    """Flat float64 logits and 0/1 labels to fit `what` on; ValueError for mismatched sizes,
    non-finite logits or a single class."""
    z = np.asarray(logits, dtype=np.float64).ravel()
    y = np.asarray(labels).ravel()
    if z.shape != y.shape:
        raise ValueError(f"{z.size} logits but {y.size} labels")
    if not np.isfinite(z).all():
        raise ValueError("logits must be finite")
    if not (np.any(y == 1) and np.any(y == 0)):
        raise ValueError(f"fitting {what} needs both feasible and infeasible examples")
    return z, y.astype(np.float64)


def fit_temperature(logits, labels, tol: float = 1e-5) -> float:
    """The T in exp(LOG_T_BOUNDS) that minimises `nll(logits, labels, T)`: golden-section
    search on log T to a bracket narrower than `tol`. ValueError without both classes (with
    one class only the NLL falls towards T -> 0 or T -> inf, and no T is meaningful)."""
    z, y = _fit_data(logits, labels, "a temperature")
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


METHODS = ("platt", "temperature")
# |a| and |b| above these mean the fit ran away (separable data); real fits are near (1, 0).
PLATT_LIMIT = 1e3


def fit_platt(logits, labels, tol: float = 1e-12, max_iter: int = 100) -> tuple[float, float]:
    """(a, b) minimising the mean NLL of sigmoid(a z + b) against 0/1 labels: Newton's method
    with a halving line search on this convex two-parameter problem, from (1, 0). ValueError
    without both classes, with non-finite logits, where the logits (almost) separate the
    labels (the NLL then falls towards a -> inf: no finite minimum, or one beyond
    `PLATT_LIMIT`), or where the fitted a is not positive (logits that do not rank feasible
    above infeasible)."""
    z, y = _fit_data(logits, labels, "a calibration")
    if z[y == 0].max() < z[y == 1].min():
        raise ValueError("no finite Platt fit: the logits separate the labels (every "
                         "feasible action above every infeasible one)")
    w = np.array([1.0, 0.0])
    f = nll(z, y)
    for _ in range(max_iter):
        p = _sigmoid(w[0] * z + w[1])
        r, v = p - y, p * (1.0 - p)
        g = np.array([np.mean(r * z), np.mean(r)])
        h = np.array([[np.mean(v * z * z), np.mean(v * z)], [np.mean(v * z), np.mean(v)]])
        step = np.linalg.lstsq(h, g, rcond=None)[0]
        scale, cand, fc = 1.0, w, f
        while scale > 1e-10:
            cand = w - scale * step
            fc = nll(cand[0] * z + cand[1], y)
            if fc <= f:
                break
            scale *= 0.5
        if fc > f or abs(cand[0]) > PLATT_LIMIT or abs(cand[1]) > PLATT_LIMIT:
            break
        done = f - fc < tol
        w, f = cand, fc
        if done:
            break
    a, b = float(w[0]), float(w[1])
    if abs(a) > PLATT_LIMIT / 2 or abs(b) > PLATT_LIMIT / 2 or not (
            math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"no finite Platt fit: the logits (almost) separate the labels "
                         f"(a {a:g}, b {b:g})")
    if a <= 0.0:
        raise ValueError(f"the fitted scale a = {a:.4g} is not positive: these logits do not "
                         "rank feasible actions above infeasible ones")
    return a, b


@dataclass(frozen=True)
class Calibration:
    """The map from a model's logits (after mirror averaging) to probabilities: `none`
    (p = sigmoid(z)), `temperature` (p = sigmoid(z / temperature)) or `platt`
    (p = sigmoid(a z + b))."""

    method: str = "none"
    temperature: float = 1.0
    a: float = 1.0
    b: float = 0.0

    @classmethod
    def platt(cls, a: float, b: float) -> Calibration:
        return cls("platt", a=float(a), b=float(b))

    @classmethod
    def of_temperature(cls, temperature: float) -> Calibration:
        return cls("temperature", temperature=float(temperature))

    @property
    def is_identity(self) -> bool:
        return self.method == "none"

    def logits(self, logits: np.ndarray) -> np.ndarray:
        """The calibrated logits (float64): z, z / temperature or a z + b."""
        z = np.asarray(logits, dtype=np.float64)
        if self.method == "temperature":
            return z / self.temperature
        if self.method == "platt":
            return self.a * z + self.b
        return z

    def probabilities(self, logits: np.ndarray) -> np.ndarray:
        """float64 probabilities of `logits` (any shape); for `none` exactly the plain sigmoid
        1 / (1 + exp(-z)) of the float64 logits, with no arithmetic before it."""
        return _sigmoid(self.logits(logits))

    def describe(self) -> str:
        """One line for reports: "none", "temperature 0.992", "platt sigmoid(1.096 z - 0.556)"."""
        if self.method == "temperature":
            return f"temperature {self.temperature:.4g}"
        if self.method == "platt":
            sign = "-" if self.b < 0 else "+"
            return f"platt sigmoid({self.a:.4g} z {sign} {abs(self.b):.4g})"
        return "none"

    def to_dict(self) -> dict:
        """The method and its parameters as plain floats (the part `calibration_of` reads)."""
        if self.method == "temperature":
            return {"method": "temperature", "temperature": self.temperature}
        if self.method == "platt":
            return {"method": "platt", "a": self.a, "b": self.b}
        return {"method": "none"}


NO_CALIBRATION = Calibration()


def _finite_number(cal: dict, key: str, where: Location, positive: bool = False) -> float:
    v = cal.get(key)
    ok = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
    if not ok or (positive and v <= 0):
        what = "a finite positive number" if positive else "a finite number"
        raise InputError(f"calibration {key} must be {what}, got {v!r}", where,
                         key=f"{META_KEY}.{key}")
    return float(v)


def calibration_of(meta: dict, source: str | Path = "<checkpoint>") -> Calibration:
    """The calibration a checkpoint's metadata asks for: `NO_CALIBRATION` without a
    `meta["calibration"]` entry; a temperature for an entry with `"temperature"` and no method
    or method "temperature" (as every calibrated checkpoint before Platt scaling has); Platt's
    (a, b) for method "platt". InputError naming `source` for anything else: an unknown
    method, a missing parameter, a parameter that is not a finite number, T <= 0 or a <= 0."""
    cal = meta.get(META_KEY)
    if cal is None:
        return NO_CALIBRATION
    where = Location(str(source))
    if not isinstance(cal, dict):
        raise InputError("malformed calibration metadata: expected a dict with a 'method'",
                         where, key=META_KEY)
    method = cal.get("method", "temperature")
    if method == "temperature":
        if "temperature" not in cal:
            raise InputError("malformed calibration metadata: expected a dict with a "
                             "'temperature'", where, key=META_KEY)
        return Calibration.of_temperature(_finite_number(cal, "temperature", where, True))
    if method == "platt":
        return Calibration.platt(_finite_number(cal, "a", where, True),
                                 _finite_number(cal, "b", where))
    raise InputError(f"unknown calibration method {method!r}; expected one of "
                     f"{', '.join(METHODS)}", where, key=f"{META_KEY}.method")


def temperature_of(meta: dict, source: str | Path = "<checkpoint>") -> float:
    """The temperature of a checkpoint's temperature calibration, or 1.0 when it has none or a
    calibration of another method (a Platt scaling has no temperature; `calibration_of`
    applies it). InputError naming `source` if the entry is malformed."""
    cal = calibration_of(meta, source)
    return cal.temperature if cal.method == "temperature" else 1.0


@dataclass(frozen=True)
class CalibrationFit:
    """A fitted calibration and what it does on the data it was fitted on."""

    calibration: Calibration
    n: int
    nll_before: float
    nll_after: float
    ece_before: float
    ece_after: float
    mce_before: float
    mce_after: float


def fit_calibration(logits, labels, method: str = "platt") -> Calibration:
    """The calibration of `method` ("platt" or "temperature") that minimises the NLL of the
    labels; ValueError for an unknown method or data that cannot fit one."""
    if method == "platt":
        return Calibration.platt(*fit_platt(logits, labels))
    if method == "temperature":
        return Calibration.of_temperature(fit_temperature(logits, labels))
    raise ValueError(f"unknown calibration method {method!r}; expected one of "
                     f"{', '.join(METHODS)}")


def fit_report(logits, labels, method: str = "platt") -> CalibrationFit:
    """`fit_calibration` and the NLL, ECE and MCE (15 bins) before and after it."""
    from learn.metrics import calibration

    z = np.asarray(logits, dtype=np.float64).ravel()
    y = np.asarray(labels).ravel()
    cal = fit_calibration(z, y, method)
    after = cal.logits(z)
    c0, c1 = calibration(_sigmoid(z), y), calibration(_sigmoid(after), y)
    return CalibrationFit(cal, int(z.size), nll(z, y), nll(after, y),
                          c0.ece, c1.ece, c0.mce, c1.mce)


def calibration_meta(fit: CalibrationFit, data: str, data_manifest: dict,
                     mirror: bool) -> dict:
    """The `meta["calibration"]` entry of a checkpoint calibrated by `fit` on dataset `data`
    (its manifest's scalar fields), with mirror averaging on or off as the logits were: the
    method's parameters, `val_nll` (the NLL after it on `data`) and the figures before and
    after, all plain floats."""
    figures = {k: v for k, v in asdict(fit).items() if k != "calibration"}
    formula = {"platt": "p = sigmoid(a * logit + b)",
               "temperature": "p = sigmoid(logit / temperature)"}[fit.calibration.method]
    return {**fit.calibration.to_dict(), **figures, "val_nll": fit.nll_after,
            "fitted_on": data, "data_manifest": data_manifest, "mirror": bool(mirror),
            "applies_to": f"logits, after mirror averaging: {formula}"}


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
    """1 / (1 + exp(-z)), the formula of `learn.train.sigmoid`; exp overflowing to inf for
    very negative z gives exactly 0, as it should, so that warning is silenced."""
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-z))
