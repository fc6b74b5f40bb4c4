"""`afp-pddl serve DOMAIN PROBLEM`: the feasibility bridge as a JSON-lines service on stdin and
stdout, for planners in any language (the protocol: `afp_pddl.tamp.service`).

Stdout carries the responses and nothing else: before anything is loaded, file descriptor 1
is pointed at stderr for the whole process (PyBullet's build banner, OMPL's log and any print
go there), and the responses are written to a private copy of the original stdout, one line
each, flushed at once. A line on stderr says when the service is ready. It reads until
`shutdown` or the end of stdin and exits OK; a bad file at start-up exits BAD_INPUT.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time
from typing import IO

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.problem_args import add_predictor_arguments, add_problem_files, add_scene_files
from afp_pddl.tamp.query_errors import ErrorCode

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``serve`` to the ``afp-pddl`` command line."""

    s = subparsers.add_parser(
        "serve", help="answer feasibility requests as JSON lines on stdin/stdout",
        description="Predict, score, rank, repair and verify PDDL actions and plans of one "
                    "problem: one JSON request per line on stdin, one JSON response per line "
                    "on stdout (ops predict, score, rank, repair, verify, shutdown; see the "
                    "README). Exit codes: 0 after shutdown or end of input, 2 bad files.")
    add_problem_files(s)
    add_scene_files(s)
    add_predictor_arguments(s, default="afpnet")
    s.set_defaults(func=serve_command)


def _private_stdout() -> IO[str]:
    """A line-buffered copy of stdout for the responses; fd 1 itself then goes to stderr."""
    sys.stdout.flush()
    out = os.fdopen(os.dup(1), "w", encoding="utf-8", buffering=1)
    os.dup2(2, 1)
    return out


def serve_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl serve``."""
    out = _private_stdout()
    from afp_pddl.tamp.feasibility_api import FeasibilityBridge
    from afp_pddl.tamp.service import Service

    bridge = FeasibilityBridge.open(args.domain, args.problem, scene=args.scene,
                                    bridge=args.bridge, predictor=args.predictor,
                                    model=args.model)
    service = Service(bridge, debug=args.debug)
    print(f"afp-pddl serve: ready ({args.problem}, predictor {args.predictor}, "
          f"{time.perf_counter() - args.started:.2f} s)", file=sys.stderr, flush=True)
    try:
        for raw in sys.stdin.buffer:
            if not raw.strip():
                continue
            reply = service.handle(raw)
            try:
                line = reply.line()
            except ValueError as exc:   # a number JSON cannot carry: report, keep serving
                line = service.error(reply.body.get("id"), ErrorCode.INTERNAL, str(exc)).line()
            out.write(line + "\n")
            out.flush()
            if reply.stop:
                break
    except BrokenPipeError:
        log.info("the client closed stdout")
    finally:
        bridge.close()
    return ExitCode.OK

