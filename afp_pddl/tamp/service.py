"""The JSON-lines protocol of `afp-pddl serve`: one request object in, one response object out.

`Service.handle(line)` answers one request line of a `FeasibilityBridge`; it never raises for
anything a client can send. Requests carry `"op"` and, optionally, `"id"` (any JSON value,
echoed; null when absent):

    predict  state? (atoms; absent: the initial state), actions, check? (true)  -> p
    score    plan, state?, threshold? (0.5)          -> p, log_p, first_below, reaches_goal
    rank     plans, state?, threshold?               -> order, log_p
    repair   plan, state?, threshold?                -> plan, changed, p, log_p
    verify   plan, seed? (0), budget? (s per motion plan), trajectory? (false)
             -> feasible, failed_step, reason, detail, collision, reaches_goal, motion_calls,
                time, and trajectory when asked
    shutdown                                         -> (nothing more)

Atoms and actions are PDDL text, `"(at b1 p1)"`, `"(pick b1 top-x p1)"`; a plan is a list of
actions or IPC plan text in one string. Steps are numbered from 0. `log_p` is null when some
p is 0 (log 0 is not a JSON number). Every response has `"ok"`; a failure is
`{"id": ..., "ok": false, "error": {"code": CODE, "message": ...}}` with a code of
`afp_pddl.tamp.query_errors.ErrorCode`, and the service goes on.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

from afp_pddl.errors import InputError
from afp_pddl.tamp.feasibility_api import FeasibilityBridge
from afp_pddl.tamp.plan_scoring import DEFAULT_THRESHOLD, PlanScore
from afp_pddl.tamp.query_errors import ErrorCode, QueryError

log = logging.getLogger(__name__)

_FIELDS = {  # op -> (required fields, optional fields)
    "predict": (("actions",), ("state", "check")),
    "score": (("plan",), ("state", "threshold")),
    "rank": (("plans",), ("state", "threshold")),
    "repair": (("plan",), ("state", "threshold")),
    "verify": (("plan",), ("seed", "budget", "trajectory")),
    "shutdown": ((), ()),
}


@dataclass
class Reply:
    """A response to write, and whether the service stops after it."""

    body: dict
    stop: bool = False

    def line(self) -> str:
        return json.dumps(self.body, separators=(",", ":"), allow_nan=False)


def _log_p(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _score_body(s: PlanScore) -> dict:
    return {"p": list(s.p), "log_p": _log_p(s.log_p), "first_below": s.first_below,
            "reaches_goal": s.reaches_goal}


class Service:
    """Answers request lines with one `FeasibilityBridge` (see the module docstring)."""

    def __init__(self, bridge: FeasibilityBridge, *, debug: bool = False):
        self.bridge = bridge
        self.debug = debug
        self._ops: dict[str, Callable[[dict], dict]] = {
            "predict": self._predict, "score": self._score, "rank": self._rank,
            "repair": self._repair, "verify": self._verify, "shutdown": lambda r: {},
        }

    def handle(self, line: str | bytes) -> Reply:
        """The reply to one request line."""
        rid = None
        try:
            try:
                req = json.loads(line)
            except (ValueError, UnicodeDecodeError) as exc:
                raise QueryError(ErrorCode.BAD_JSON, f"the request is not JSON: {exc}") from None
            if not isinstance(req, dict):
                raise QueryError(ErrorCode.BAD_REQUEST, "expected a JSON object with \"op\", "
                                                        f"got {type(req).__name__}")
            rid = req.get("id")
            op = self._check_fields(req)
            body = {"id": rid, "ok": True, **self._ops[op](req)}
            return Reply(body, stop=op == "shutdown")
        except QueryError as exc:
            return self.error(rid, exc.code, exc.message)
        except InputError as exc:
            return self.error(rid, ErrorCode.BAD_REQUEST, exc.format(with_source=False))
        except Exception as exc:   # a fault of ours: report it, keep serving
            log.error("internal error on a request", exc_info=self.debug)
            return self.error(rid, ErrorCode.INTERNAL, f"{type(exc).__name__}: {exc}")

    @staticmethod
    def error(rid: object, code: ErrorCode, message: str) -> Reply:
        """The failure reply to the request `rid`."""
        return Reply({"id": rid, "ok": False, "error": {"code": code.value, "message": message}})

    @staticmethod
    def _check_fields(req: dict) -> str:
        op = req.get("op")
        if not isinstance(op, str) or op not in _FIELDS:
            raise QueryError(ErrorCode.BAD_REQUEST, f"unknown op {op!r}; expected one of "
                                                    f"{', '.join(_FIELDS)}")
        required, optional = _FIELDS[op]
        for key in required:
            if key not in req:
                raise QueryError(ErrorCode.BAD_REQUEST, f"{op}: missing field {key!r}")
        extra = sorted(set(req) - {"id", "op", *required, *optional})
        if extra:
            raise QueryError(ErrorCode.BAD_REQUEST,
                             f"{op}: unknown field(s) {', '.join(map(repr, extra))}; expected "
                             f"{', '.join(map(repr, (*required, *optional)))}")
        return op

    # -- ops ----------------------------------------------------------------------------------
    def _predict(self, req: dict) -> dict:
        actions = _list(req, "actions")
        check = _bool(req, "check", True)
        return {"p": self.bridge.predict(_state(req), actions, check=check)}

    def _score(self, req: dict) -> dict:
        s = self.bridge.score(req["plan"], state=_state(req), threshold=_threshold(req))
        return _score_body(s)

    def _rank(self, req: dict) -> dict:
        r = self.bridge.rank(_list(req, "plans"), state=_state(req), threshold=_threshold(req))
        return {"order": list(r.order), "log_p": [_log_p(s.log_p) for s in r.scores]}

    def _repair(self, req: dict) -> dict:
        r = self.bridge.repair(req["plan"], state=_state(req), threshold=_threshold(req))
        return {"plan": list(r.plan), "changed": list(r.changed), **_score_body(r.score)}

    def _verify(self, req: dict) -> dict:
        seed = req.get("seed", 0)
        kw = {} if "budget" not in req else {"budget": req["budget"]}
        v = self.bridge.verify(req["plan"], seed=seed, **kw)
        body: dict[str, object] = {"feasible": v.feasible, "failed_step": v.failed_step,
                "reason": None if v.reason is None else v.reason.value, "detail": v.detail,
                "collision": None if v.collided is None else list(v.collided),
                "reaches_goal": v.reaches_goal, "motion_calls": v.motion_calls,
                "time": round(v.time, 4)}
        if _bool(req, "trajectory", False):
            body["trajectory"] = v.trajectory_json()
        return body


def _state(req: dict) -> list[str] | None:
    state = req.get("state")
    if state is None:
        return None
    if not isinstance(state, list):
        raise QueryError(ErrorCode.BAD_REQUEST, "state: expected a list of atoms as PDDL text")
    return state


def _list(req: dict, key: str) -> list:
    value = req[key]
    if not isinstance(value, list):
        raise QueryError(ErrorCode.BAD_REQUEST, f"{key}: expected a list, got "
                                                f"{type(value).__name__}")
    return value


def _bool(req: dict, key: str, default: bool) -> bool:
    value = req.get(key, default)
    if not isinstance(value, bool):
        raise QueryError(ErrorCode.BAD_REQUEST, f"{key}: expected true or false, got {value!r}")
    return value


def _threshold(req: dict) -> float:
    t = req.get("threshold", DEFAULT_THRESHOLD)
    if isinstance(t, bool) or not isinstance(t, int | float):
        raise QueryError(ErrorCode.BAD_REQUEST, f"threshold: expected a number, got {t!r}")
    return float(t)
