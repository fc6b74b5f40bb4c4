"""Local inline, local process pool and Ray give byte-identical shards for the same seed,
with the real labeller (real PyBullet and OMPL checks)."""

from __future__ import annotations

import posixpath

import pytest

from geometry.errors import InputError
from learn import dataset as ds
from learn.backends import LocalBackend, RayBackend, make_backend
from learn.generate import GenerateConfig, generate

CFG = GenerateConfig(scenes=2, seed=11, n_boxes=2, image_size=16, scenes_per_shard=1)


def _bytes(d):
    return {p.name: p.read_bytes() for p in ds.shard_paths(d)}


@pytest.fixture(scope="module")
def inline(tmp_path_factory):
    out = tmp_path_factory.mktemp("inline")
    man = generate(CFG, out, LocalBackend(1), chunk_size=1)
    assert man["complete"] and man["time"]["last_run_backend"] == "local"
    return out


@pytest.mark.slow
def test_process_pool_matches_inline(inline, tmp_path):
    man = generate(CFG, tmp_path, LocalBackend(2), chunk_size=1)
    assert man["complete"] and man["time"]["last_run_workers"] == 2
    assert _bytes(tmp_path) == _bytes(inline) and len(_bytes(inline)) == 2


@pytest.mark.slow  # in .ci/run's slow subset
def test_ray_backend_runs_tasks_and_tags_their_results():
    """The Ray backend on a local instance, with a cheap task (the labelling through Ray is
    `test_ray_matches_inline`, slow: Ray's start and its workers' imports take most of it)."""
    pytest.importorskip("ray")
    backend = RayBackend(workers=2)
    try:
        got = dict(backend.map_unordered(posixpath.join, [("a", "b"), ("c", "d"), ("e", "f")]))
        assert backend.workers == 2
    finally:
        backend.close()
    assert got == {0: "a/b", 1: "c/d", 2: "e/f"}


@pytest.mark.slow
def test_ray_matches_inline(inline, tmp_path):
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        backend = RayBackend()
        man = generate(CFG, tmp_path, backend, chunk_size=1)
        backend.close()
    finally:
        ray.shutdown()
    assert man["complete"] and man["time"]["last_run_backend"] == "ray"
    assert _bytes(tmp_path) == _bytes(inline)


def test_results_arrive_tagged_whatever_the_order():
    got = dict(LocalBackend(2).map_unordered(pow, [(2, 3), (3, 2), (5, 1)]))
    assert got == {0: 8, 1: 9, 2: 5}


def test_make_backend_rejects_bad_options():
    with pytest.raises(InputError):
        make_backend("slurm")
    with pytest.raises(InputError):
        make_backend("local", address="ray://x:10001")
    with pytest.raises(InputError):
        LocalBackend(0)
