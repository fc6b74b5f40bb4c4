"""PyBullet, imported once for the whole package with its C-level chatter silenced.

PyBullet's C module prints ``pybullet build time: ...`` when it is imported (on stderr in the
wheels on the package index, on stdout in some builds), which would land in every command's
output. Every module of `geometry` takes ``p`` (the ``pybullet`` module) and ``pybullet_data``
from here, and wraps calls that print from C (``p.connect``) in `c_output_silenced`.

Logging at INFO for ``geometry`` (the command line's ``--verbose``) leaves the output alone.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import sys
from collections.abc import Iterator

log = logging.getLogger("geometry")


def _flush_c_stdio() -> None:
    """Flush C's stdio buffers, so that what C code printed goes where its descriptor
    pointed at the time."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).fflush(None)


def _flush_python() -> None:
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, OSError, ValueError):
            stream.flush()


@contextlib.contextmanager
def c_output_silenced() -> Iterator[None]:
    """Point file descriptors 1 and 2 at /dev/null meanwhile, so that what C code prints is
    dropped; Python's streams are flushed before and C's stdio after, so nothing printed
    outside the block is lost or moved. A no-op where a descriptor cannot be duplicated
    (e.g. no stdout at all), and with INFO logging on for ``geometry``."""
    if log.isEnabledFor(logging.INFO):
        yield
        return
    _flush_python()
    saved: list[tuple[int, int]] = []
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
    except OSError:
        yield
        return
    try:
        for fd in (1, 2):
            try:
                saved.append((fd, os.dup(fd)))
            except OSError:
                continue
            os.dup2(devnull, fd)
        yield
    finally:
        _flush_c_stdio()
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


with c_output_silenced():
    import pybullet as p
    import pybullet_data

__all__ = ["c_output_silenced", "p", "pybullet_data"]
