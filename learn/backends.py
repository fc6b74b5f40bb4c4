"""Where labelling tasks run: in this process, on a local process pool, or on a Ray cluster.

A task is a call `fn(*args)` of a top-level (picklable) function, here
`learn.labels.label_chunk(seeds, n_boxes, image_size, ...)`; results come back to the caller,
which alone writes files (remote Ray workers need no shared file system). Results are yielded as
they finish, tagged with the task's index, so the order of completion never matters: a scene's
labels depend on its seed only, and every backend gives the same shards for the same seed.

* `LocalBackend(workers=1)`: runs inline (no process; easiest to profile and debug).
* `LocalBackend(workers=K)`: a `concurrent.futures.ProcessPoolExecutor` with the forkserver
  start method (spawn where that is missing; never fork, which is unsafe with PyBullet). Workers
  ignore SIGINT so that Ctrl-C reaches only the caller, which cancels what has not started and
  stops the workers. Workers also die with the caller, however it ends (SIGKILL, a crash): each
  watches the caller's pid from a thread (a pidfd on Linux, else polling) and exits when it is
  gone; where the caller is the worker's parent (spawn), a parent-death signal (Linux
  `prctl(PR_SET_PDEATHSIG)`) does the same. The forkserver and multiprocessing's resource
  tracker then end on their own, as they end once no process holds their pipes.
* `RayBackend(address=None, workers=None)`: `ray.init(address=...)` to join a cluster, or a local
  instance with `workers` CPUs; the same function runs as a Ray remote task (one CPU each).
  Ray is optional (`pip install afp-pddl[ray]`).
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import multiprocessing
import os
import select
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, Protocol

from geometry.errors import InputError

log = logging.getLogger(__name__)


class Backend(Protocol):
    name: str
    workers: int

    def map_unordered(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        """Yield (task index, fn(*task)) as tasks finish; stops everything if the consumer
        stops early (an exception, Ctrl-C)."""
        ...

    def close(self) -> None: ...


PR_SET_PDEATHSIG = 1
POLL_SECONDS = 0.5


def _init_worker(caller: int) -> None:
    """Initializer of every pool worker: ignore SIGINT (Ctrl-C is the caller's to handle) and
    die with the caller process `caller`."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if os.getppid() == caller:
        _parent_death_signal()
    try:
        fd: int | None = os.pidfd_open(caller)
    except ProcessLookupError:
        os._exit(1)  # the caller is already gone
    except (AttributeError, OSError):
        fd = None  # no pidfds here (not Linux, or a kernel before 5.3): poll
    threading.Thread(target=_exit_when_gone, args=(caller, fd), daemon=True,
                     name="caller-watchdog").start()


def _parent_death_signal() -> None:
    """Ask Linux to SIGKILL this process when its parent ends (nothing elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)


def _exit_when_gone(caller: int, fd: int | None) -> None:
    """Block until process `caller` has ended, then end this process at once (its tasks'
    results have nobody to go to)."""
    if fd is not None:
        select.select([fd], [], [])  # a pidfd turns readable when its process ends
    else:
        while _alive(caller):
            time.sleep(POLL_SECONDS)
    os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class LocalBackend:
    """Inline for one worker, a process pool for more."""

    name = "local"

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise InputError(f"--workers must be at least 1, got {workers}", key="workers")
        self.workers = workers

    def map_unordered(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        if self.workers == 1:
            for i, args in enumerate(tasks):
                yield i, fn(*args)
            return
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        pool = ProcessPoolExecutor(max_workers=min(self.workers, max(len(tasks), 1)),
                                   mp_context=ctx, initializer=_init_worker,
                                   initargs=(os.getpid(),))
        futures = {pool.submit(fn, *args): i for i, args in enumerate(tasks)}
        pending = set(futures)
        finished = False
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=futures.__getitem__):
                    yield futures[fut], fut.result()
            finished = True
        finally:
            if finished:
                pool.shutdown(wait=True)
            else:
                _stop_pool(pool)

    def close(self) -> None:
        pass


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel queued tasks and end the worker processes now (their running tasks' results are
    not wanted any more)."""
    processes = list(getattr(pool, "_processes", {}).values())  # no public way to stop them
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    for proc in processes:
        proc.join(timeout=5)


class RayBackend:
    """Ray remote tasks on a cluster (`address`) or on a local instance."""

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise InputError("the Ray backend needs Ray: pip install 'afp-pddl[ray]'",
                             key="backend") from None
        self._ray = ray
        self._owns = False
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                      "logging_level": logging.WARNING}
            if address:
                ray.init(address=address, **kwargs)
            else:
                ray.init(num_cpus=workers, **kwargs)
            self._owns = True
        self.workers = int(ray.cluster_resources().get("CPU", workers or 1))

    def map_unordered(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        ray = self._ray
        remote = ray.remote(num_cpus=1, max_retries=2)(fn)
        refs = {remote.remote(*args): i for i, args in enumerate(tasks)}
        pending = list(refs)
        finished = False
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    yield refs[ref], ray.get(ref)
            finished = True
        finally:
            if not finished:
                for ref in pending:
                    ray.cancel(ref, force=True)

    def close(self) -> None:
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()
            self._owns = False


def make_backend(name: str, workers: int | None = None, address: str | None = None) -> Backend:
    """The backend for `--backend NAME`; `workers` None means every CPU core (local) or every
    CPU of the cluster (Ray)."""
    if name == "local":
        if address:
            raise InputError("--address is only for --backend ray", key="address")
        return LocalBackend(workers if workers is not None else (os.cpu_count() or 1))
    if name == "ray":
        return RayBackend(address=address, workers=workers)
    raise InputError(f"unknown backend {name!r}; expected local or ray", key="backend")
