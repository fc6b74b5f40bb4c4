"""When this process started, on the `time.perf_counter()` clock, so that a command's time
limit counts its start-up (the interpreter, imports, loading weights) too."""

from __future__ import annotations

import os
import time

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
