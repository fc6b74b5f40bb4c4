"""`afp-pddl serve` through a real pipe: one JSON response per request line, in order, nothing
else on stdout, a clean error code for every bad request, and the service alive after it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"
CMD = [sys.executable, "-m", "afp_pddl.cli.main", "serve", str(DOMAINS / "domain.pddl"),
       str(DOMAINS / "reorder-2.pddl")]
INIT = ["(handempty)", "(at red a-low-1)", "(at green a-up-1)"]
PLAN = ["(pick red front a-low-1)", "(place red front b-up-1)",
        "(pick green front a-up-1)", "(place green front b-low-1)"]

BAD = [  # (request line, expected error code)
    ("{not json", "bad_json"),
    (b"\xff\xfe{}", "bad_json"),
    ("[1, 2]", "bad_request"),
    ('{"id": 1}', "bad_request"),
    ('{"id": 2, "op": "fly"}', "bad_request"),
    ('{"id": 3, "op": "predict"}', "bad_request"),
    ('{"id": 4, "op": "predict", "actions": "(pick red front a-low-1)"}', "bad_request"),
    ('{"id": 5, "op": "predict", "actions": [], "extra": 1}', "bad_request"),
    ('{"id": 6, "op": "predict", "actions": [], "check": "yes"}', "bad_request"),
    ('{"id": 7, "op": "predict", "actions": [42]}', "bad_request"),
    ('{"id": 8, "op": "predict", "state": ["(at red)"], "actions": []}', "unknown_atom"),
    ('{"id": 9, "op": "predict", "state": ["(at red a-low-1)", "(at red b-up-1)", '
     '"(at green a-up-1)"], "actions": []}', "inconsistent_state"),
    ('{"id": 10, "op": "predict", "actions": ["(jump red)"]}', "unknown_action"),
    ('{"id": 11, "op": "predict", "actions": ["(place red front b-up-1)"]}', "not_applicable"),
    ('{"id": 12, "op": "score", "plan": ["(place red front b-up-1)"]}', "not_applicable"),
    ('{"id": 13, "op": "score", "plan": "(pick red front"}', "bad_request"),
    ('{"id": 14, "op": "score", "plan": {"a": 1}}', "bad_request"),
    ('{"id": 15, "op": "score", "plan": [], "threshold": "high"}', "bad_request"),
    ('{"id": 16, "op": "rank", "plans": "x"}', "bad_request"),
    ('{"id": 17, "op": "verify", "plan": [], "seed": 1.5}', "bad_request"),
    ('{"id": 18, "op": "verify", "plan": [], "budget": -1}', "bad_request"),
]


def _serve(lines: list[str | bytes], *extra: str) -> tuple[subprocess.CompletedProcess, list]:
    data = b"".join((x if isinstance(x, bytes) else x.encode()) + b"\n" for x in lines)
    proc = subprocess.run([*CMD, *extra], input=data, capture_output=True, timeout=300)
    out = proc.stdout.decode()
    return proc, [json.loads(line) for line in out.splitlines()]


def test_protocol_errors_and_answers_in_order():
    good = [
        json.dumps({"id": "p", "op": "predict", "actions": PLAN[:1]}),
        json.dumps({"id": "s", "op": "score", "plan": PLAN}),
        json.dumps({"id": "r", "op": "rank", "plans": [PLAN[:2], PLAN]}),
        json.dumps({"id": "f", "op": "repair", "plan": "\n".join(PLAN)}),
        json.dumps({"id": "v", "op": "verify", "plan": ["(pick red top-x a-low-1)"],
                    "seed": 0}),
    ]
    lines = [b for b, _ in BAD] + [""] + good + ['{"id": "end", "op": "shutdown"}',
                                                 '{"id": "after", "op": "predict"}']
    proc, replies = _serve(lines, "--predictor", "none")
    err = proc.stderr.decode()
    assert proc.returncode == 0, err
    assert "Traceback" not in err and "ready" in err
    assert len(replies) == len(BAD) + len(good) + 1        # none for the blank line, none after
    for (_, code), reply in zip(BAD, replies, strict=False):
        assert reply["ok"] is False and reply["error"]["code"] == code, reply
        assert reply["error"]["message"]
    assert [r["id"] for r in replies[3:len(BAD)]] == list(range(1, len(BAD) - 2))
    p, s, r, f, v, end = replies[len(BAD):]
    assert p == {"id": "p", "ok": True, "p": [1.0]}
    assert s["log_p"] == 0.0 and s["reaches_goal"] and s["first_below"] is None
    assert r["order"] == [0, 1] and r["log_p"] == [0.0, 0.0]
    assert f["plan"] == PLAN and f["changed"] == []
    assert v["ok"] and v["feasible"] is False and v["failed_step"] == 0
    assert v["reason"] == "grasp_collision" and "green" in v["collision"]
    assert v["reaches_goal"] is False
    assert end == {"id": "end", "ok": True}


def test_end_of_input_stops_cleanly_and_bad_files_exit_2(tmp_path):
    proc, replies = _serve([json.dumps({"op": "predict", "state": INIT, "actions": []})],
                           "--predictor", "none")
    assert proc.returncode == 0 and replies == [{"id": None, "ok": True, "p": []}]
    proc = subprocess.run([*CMD[:-1], str(tmp_path / "missing.pddl")], input=b"",
                          capture_output=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == b""
    assert b"missing.pddl" in proc.stderr and b"Traceback" not in proc.stderr
