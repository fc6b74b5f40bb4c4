"""How many threads numpy's OpenBLAS uses, for a block of code.

The numpy inference engine (`learn.numpy_net`) multiplies small matrices (one box's patches);
OpenBLAS splits them across every core and, on a machine whose cores are busy, its threads wait
for one another (measured on 2 loaded cores: a 2-10x slower encoder, with wide scatter).
`limit(n)` sets the count for a block and restores it afterwards, like the predictor does for
torch's threads. It finds OpenBLAS among the libraries loaded into the process (numpy's wheels
bundle it under a prefixed name); where it is absent (another BLAS, another OS), it does
nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
from collections.abc import Iterator
from functools import lru_cache

_NAMES = (("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
          ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
          ("openblas_set_num_threads64_", "openblas_get_num_threads64_"),
          ("openblas_set_num_threads", "openblas_get_num_threads"))


@lru_cache(maxsize=1)
def _functions() -> tuple | None:
    """(set, get) of the OpenBLAS loaded with numpy, or None where not found."""
    import numpy  # noqa: F401 - loads its BLAS

    try:
        with open("/proc/self/maps", encoding="ascii", errors="replace") as f:
            paths = sorted({line.split()[-1] for line in f
                            if "openblas" in line.lower() and ".so" in line})
    except OSError:
        return None
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in _NAMES:
            if hasattr(lib, set_name) and hasattr(lib, get_name):
                setter, getter = getattr(lib, set_name), getattr(lib, get_name)
                setter.argtypes, setter.restype = [ctypes.c_int], None
                getter.argtypes, getter.restype = [], ctypes.c_int
                return setter, getter
    return None


@lru_cache(maxsize=1)
def _cores() -> int:
    return os.cpu_count() or 1


def current() -> int | None:
    """OpenBLAS's thread count now, or None where it is not found."""
    fns = _functions()
    return None if fns is None else int(fns[1]())


@contextlib.contextmanager
def limit(n: int | None) -> Iterator[None]:
    """Run the block with at most `n` OpenBLAS threads (None: leave the setting)."""
    fns = _functions() if n else None
    if fns is None:
        yield
        return
    setter, getter = fns
    before = int(getter())
    want = max(1, min(int(n or 1), _cores()))
    if want != before:
        setter(want)
    try:
        yield
    finally:
        if want != before:
            setter(before)
