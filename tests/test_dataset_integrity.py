"""Damaged datasets: every shard's size and SHA-256 are in the manifest; showing, loading and
resuming check them, name each damaged or missing shard (exit 2 on the command line, never a
zlib traceback), and a resume relabels exactly those shards, giving the bytes of a fresh run.
Datasets from before the checksums are checked for structure instead.

Uses the cheap stand-in labeller of tests/test_dataset.py (the real checks are end to end
there and in tests/test_backends.py)."""

from __future__ import annotations

import json
import logging
import shutil
import struct
import zipfile
from pathlib import Path

import pytest
from test_dataset import CALLS, _bytes, _gen

from afp_pddl.cli.main import main
from geometry.errors import InputError
from learn import dataset as ds
from learn.generate import GenerateConfig, shard_seeds
from learn.shard_check import file_sha256

CFG = GenerateConfig(scenes=3, seed=3, n_boxes=2, image_size=16, scenes_per_shard=1)


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> Path:
    """A whole, undamaged run of `CFG` (3 shards); tests damage copies of it."""
    d = tmp_path_factory.mktemp("whole") / "d"
    _gen(d, CFG)
    return d


@pytest.fixture()
def fresh(whole) -> dict[str, bytes]:
    return _bytes(whole)


@pytest.fixture()
def copy(whole, tmp_path) -> Path:
    return Path(shutil.copytree(whole, tmp_path / "d"))


def _garble_member(path: Path, member: str = "images.npy") -> None:
    """Flip bytes inside one member's deflate stream (the zip directory stays intact)."""
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo(member)
    data = bytearray(path.read_bytes())
    name_len, extra_len = struct.unpack("<HH", data[info.header_offset + 26:
                                                    info.header_offset + 30])
    start = info.header_offset + 30 + name_len + extra_len
    for i in range(start + 20, start + 60):
        data[i] ^= 0xFF
    path.write_bytes(bytes(data))


def _garble_directory_crc(path: Path, member: str = "images.npy") -> None:
    """Change the CRC that the zip's central directory records for one member."""
    data = bytearray(path.read_bytes())
    at = data.index(b"PK\x01\x02")
    while True:
        name_len = struct.unpack("<H", data[at + 28:at + 30])[0]
        if data[at + 46:at + 46 + name_len] == member.encode():
            break
        at = data.index(b"PK\x01\x02", at + 4)
    data[at + 16:at + 20] = bytes(b ^ 0x5A for b in data[at + 16:at + 20])
    path.write_bytes(bytes(data))


def _show(d: Path, capsys) -> tuple[int, str, str]:
    rc = main(["dataset", "show", str(d), "--samples", "0"])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_the_manifest_records_each_shards_size_and_checksum(whole):
    man = ds.read_manifest(whole)
    assert sorted(man["shards"]) == [p.name for p in ds.shard_paths(whole)] and man["complete"]
    for path in ds.shard_paths(whole):
        info = man["shards"][path.name]
        assert info["bytes"] == path.stat().st_size
        assert info["sha256"] == file_sha256(path)


def test_a_deflate_corrupt_shard_is_named_and_relabelled_alone(copy, fresh, capsys):
    _garble_member(copy / "shard-00001.npz")
    with pytest.raises(InputError) as err:
        ds.read_shard(copy / "shard-00001.npz")       # no zlib.error escapes
    assert "shard-00001.npz" in err.value.format()
    with pytest.raises(InputError, match=r"1 damaged .*shard-00001.npz: its SHA-256 differs"):
        ds.load(copy)
    rc, out, err_text = _show(copy, capsys)
    assert rc == 2 and out == ""
    assert "shard-00001.npz" in err_text and "shard-00000" not in err_text
    assert "Traceback" not in err_text and "zlib" not in err_text
    CALLS.clear()
    man = _gen(copy, CFG)
    assert sorted(s for c in CALLS for s in c) == shard_seeds(CFG, 1)
    assert man["complete"] and _bytes(copy) == fresh
    assert _show(copy, capsys)[0] == 0


def test_missing_shards_and_a_garbled_zip_directory_are_named(copy, fresh, capsys):
    (copy / "shard-00002.npz").unlink()
    _garble_directory_crc(copy / "shard-00000.npz")
    rc, out, err = _show(copy, capsys)
    assert rc == 2 and "complete" not in out
    assert "2 damaged or missing shard(s)" in err
    assert "shard-00000.npz: its SHA-256 differs" in err and "shard-00002.npz: missing" in err
    with pytest.raises(InputError, match="shard-00002.npz: missing"):
        ds.load(copy)
    CALLS.clear()
    _gen(copy, CFG)
    assert sorted(s for c in CALLS for s in c) == shard_seeds(CFG, 0) + shard_seeds(CFG, 2)
    assert _bytes(copy) == fresh


def test_train_and_evaluate_refuse_a_damaged_dataset_naming_the_shard(copy, capsys):
    _garble_member(copy / "shard-00002.npz")
    for argv in (["evaluate", "--data", str(copy)],
                 ["train", "--data", str(copy), "--out", str(copy / "m.pt"), "--epochs", "1"]):
        rc, _, err = main(argv), *capsys.readouterr()
        assert rc == 2 and "shard-00002.npz: its SHA-256 differs" in err, argv
        assert "Traceback" not in err
    (copy / ds.MANIFEST).write_text("[]")
    with pytest.raises(InputError, match="not a JSON object"):
        ds.load(copy)


def test_a_dataset_without_checksums_is_checked_for_structure(copy, fresh, capsys, caplog):
    """Made before checksums were recorded: loads with a note; a garbled shard is still found
    (its zip CRC or deflate stream), and a resume relabels it and records the checksums."""
    path = copy / ds.MANIFEST
    man = json.loads(path.read_text())
    for info in man["shards"].values():
        del info["sha256"], info["bytes"]
    path.write_text(json.dumps(man))
    with caplog.at_level(logging.WARNING):
        assert len(ds.load(copy)) == man["counts"]["labels"]
    assert "no checksum" in caplog.text
    rc, out, err = _show(copy, capsys)
    assert rc == 0 and "complete" in out and "3 shard(s) have no checksum" in err

    _garble_member(copy / "shard-00002.npz")
    _garble_directory_crc(copy / "shard-00000.npz", "action.npy")
    rc, out, err = _show(copy, capsys)
    assert rc == 2 and "shard-00002.npz: a member does not decompress" in err
    assert "shard-00000.npz: member action.npy fails its CRC check" in err
    assert "Traceback" not in err
    CALLS.clear()
    man = _gen(copy, CFG)
    assert sorted(s for c in CALLS for s in c) == shard_seeds(CFG, 0) + shard_seeds(CFG, 2)
    assert _bytes(copy) == fresh
    assert all("sha256" in info for info in man["shards"].values())
