"""A `dataset generate` killed with SIGKILL leaves no process behind: its pool workers, the
multiprocessing forkserver and the resource tracker all end within seconds (Linux: read from
/proc)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


def _group(pgid: int) -> dict[int, tuple[int, str]]:
    """pid -> (parent pid, command line) of the live (not zombie) processes of a group."""
    found = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue  # ended while we looked
        state, ppid, pgrp = stat[stat.rindex(")") + 2:].split()[:3]
        if int(pgrp) == pgid and state not in ("Z", "X"):
            found[int(d.name)] = (int(ppid), cmd)
    return found


def _workers(group: dict[int, tuple[int, str]], caller: int) -> list[int]:
    """The pool workers: the forkserver's children, or spawned processes of the caller."""
    forkservers = {pid for pid, (ppid, cmd) in group.items()
                   if ppid == caller and "forkserver" in cmd}
    return [pid for pid, (ppid, cmd) in group.items()
            if ppid in forkservers or (ppid == caller and "spawn_main" in cmd)]


def test_sigkill_of_dataset_generate_leaves_no_process(tmp_path):
    cmd = [sys.executable, "-m", "afp_pddl.cli.main", "dataset", "generate", "--scenes", "8",
           "--seed", "1", "--out", str(tmp_path / "d"), "--workers", "2", "--image-size", "16",
           "--scenes-per-shard", "1", "--chunk", "1"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    pgid = proc.pid  # a new session: the command leads its own process group
    try:
        start = time.monotonic()
        while len(_workers(_group(pgid), proc.pid)) < 2:
            assert proc.poll() is None, "dataset generate ended before its workers started"
            assert time.monotonic() - start < 90, "no two workers started"
            time.sleep(0.2)
        time.sleep(1.0)  # the workers are inside their first tasks
        before = _group(pgid)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        gone_by = time.monotonic() + 5.0
        left = _group(pgid)
        while left and time.monotonic() < gone_by:
            time.sleep(0.1)
            left = _group(pgid)
        assert len(before) >= 4  # the command, its forkserver (or tracker) and two workers
        assert left == {}, f"still running 5 s after the SIGKILL: {left}"
    finally:
        if proc.poll() is None:
            proc.kill()
        if _group(pgid):
            os.killpg(pgid, signal.SIGKILL)
