"""When this process started, on the `time.perf_counter()` clock, so that a command's time
limit counts its start-up (the interpreter, imports, loading weights) too, and an alarm that
holds a command to its limit.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from typing import NoReturn

from afp_pddl.planning.deadline import TimeLimitReached

_IMPORTED = time.perf_counter()


def _seconds_since_start() -> float | None:
    """Seconds since the kernel started this process (Linux), or None where unknown."""
    try:
        with open(f"/proc/{os.getpid()}/stat", encoding="ascii") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        with open("/proc/uptime", encoding="ascii") as f:
            uptime = float(f.read().split()[0])
        return uptime - int(fields[19]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


_AGE = _seconds_since_start()
_START = _IMPORTED - _AGE if _AGE is not None and 0.0 <= _AGE < 60.0 else _IMPORTED


def process_start() -> float:
    """The process's start time on the `time.perf_counter()` clock (where the kernel does not
    tell, the time this module was first imported, which the CLI does first)."""
    return _START


GRACE = 0.05
"""How far past its limit a command may run (a share of the limit) before the alarm stops it:
the search stops itself at the limit; the alarm stops what cannot check the clock (imports,
loading, one long motion-planning call)."""


@contextlib.contextmanager
def hard_limit(started: float, limit: float | None) -> Iterator[None]:
    """Raise `TimeLimitReached` in the main thread once `limit` seconds (plus `GRACE`) have
    passed since `started` (a `time.perf_counter()` time); no alarm for None, for a bad limit
    (the command rejects it) or where signals are unavailable."""
    if (limit is None or not limit > 0 or not hasattr(signal, "setitimer")
            or threading.current_thread() is not threading.main_thread()):
        yield
        return

    def _alarm(signum, frame) -> None:
        raise TimeLimitReached(f"{limit:g} s")

    remaining = started + limit * (1.0 + GRACE) - time.perf_counter()
    before = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, max(remaining, 1e-3))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, before)


def exit_now(code: int) -> NoReturn:
    """End the process with ``code`` at once, with stdout, stderr and the logs flushed: a
    command out of time skips freeing what it built object by object (seconds for a grounded
    task of a million operators) and the interpreter's teardown. Only for a command run from
    the shell, whose files are all written and closed."""
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)
