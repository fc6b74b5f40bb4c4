"""Corrupted weights never load silently: flipped or overwritten bytes in a tensor fail the
checkpoint's checksum, a nan or infinite weight fails the finiteness check, and every command that
loads weights exits 2 naming the file."""

from __future__ import annotations

import json
import struct
import zipfile
from pathlib import Path

import pytest
import torch

from afp_pddl.cli.main import main
from geometry.errors import InputError
from learn import checkpoint
from learn.model import AFPNet, AFPNetConfig
from learn.predictor import PACKAGED, default_model_path

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"
SMALL = PACKAGED["small"]
TINY = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=24,
                    action_dim=8, hidden_dims=(16,))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    """A checkpoint of a tiny network, written by `checkpoint.save`."""
    torch.manual_seed(0)
    return checkpoint.save(AFPNet(TINY), tmp_path_factory.mktemp("tiny") / "tiny.pt")


def _largest_tensor_bytes(path: Path) -> tuple[int, int]:
    """(offset, length) in the file of the largest tensor's raw bytes (zip records are stored,
    not compressed)."""
    with zipfile.ZipFile(path) as z:
        info = max((i for i in z.infolist() if "/data/" in i.filename), key=lambda i: i.file_size)
    assert info.compress_type == zipfile.ZIP_STORED
    with open(path, "rb") as f:
        f.seek(info.header_offset)
        header = f.read(30)
    name_len, extra_len = struct.unpack("<HH", header[26:30])
    return info.header_offset + 30 + name_len + extra_len, info.file_size


def _corrupt(source: Path, out: Path, nbytes: int, fill: bytes | None = None) -> Path:
    """A copy of checkpoint `source` at `out` with `nbytes` bytes in the middle of its largest
    tensor xor-ed (or overwritten with the repeated `fill`)."""
    data = bytearray(source.read_bytes())
    start, length = _largest_tensor_bytes(source)
    at = start + length // 2
    for i in range(at, at + nbytes):
        data[i] = fill[i % len(fill)] if fill else data[i] ^ 0x5A
    out.write_bytes(bytes(data))
    return out


def _expect(path: Path, *fragments: str) -> None:
    with pytest.raises(InputError) as info:
        checkpoint.load(path)
    text = info.value.format()
    assert str(path) in text
    for f in fragments:
        assert f in text, text


def test_packaged_weights_carry_the_checksum_their_manifests_record():
    for path, manifest in ((default_model_path(), "manifest.json"),
                           (SMALL, "manifest-small.json")):
        payload = checkpoint.read(path)
        digest = checkpoint.state_digest(payload["state_dict"])
        assert payload["checksum"] == {"sha256": digest}
        man = json.loads((path.parent / manifest).read_text())
        assert man["file"] == path.name and man["state_dict_sha256"] == digest


def test_flipped_bytes_fail_the_checksum(tmp_path):
    bad = _corrupt(SMALL, tmp_path / "flipped.pt", 64)  # a copy of the packaged weights
    # torch itself notices nothing: the tensors load, one of them changed
    raw = torch.load(bad, weights_only=True)
    assert checkpoint.state_digest(raw["state_dict"]) != raw["checksum"]["sha256"]
    _expect(bad, "do not match their checksum", "corrupt")


def test_overwritten_floats_fail_the_checksum(tmp_path):
    bad = _corrupt(SMALL, tmp_path / "overwritten.pt", 4 * 4096, fill=struct.pack("<f", 0.5))
    _expect(bad, "do not match their checksum")


def test_nan_weights_fail_even_without_a_checksum(tmp_path, tiny):
    payload = torch.load(tiny, weights_only=True)
    name = next(k for k, v in payload["state_dict"].items() if v.is_floating_point())
    payload["state_dict"][name].view(-1)[:3] = float("nan")
    with_sum = tmp_path / "nan.pt"
    torch.save(payload, with_sum)
    _expect(with_sum, f"weight {name!r} has 3 value(s) that are nan or infinite")
    del payload["checksum"]  # a file written before checksums existed
    old = tmp_path / "nan-old.pt"
    torch.save(payload, old)
    _expect(old, "nan or infinite")
    payload["state_dict"][name].view(-1)[:3] = 0.0
    torch.save(payload, old)
    model, _ = checkpoint.load(old)  # finite and without a checksum: loads
    assert model.config == TINY


def test_save_writes_a_checksum_that_load_checks(tmp_path, tiny):
    model = checkpoint.build(checkpoint.read(tiny), tiny)
    path = checkpoint.save(model, tmp_path / "again.pt")
    payload = torch.load(path, weights_only=True)
    assert payload["checksum"]["sha256"] == checkpoint.read(tiny)["checksum"]["sha256"]
    payload["checksum"] = {"sha256": 3}
    torch.save(payload, path)
    _expect(path, "malformed checksum")


@pytest.mark.parametrize("command", ["plan", "evaluate"])
def test_commands_that_load_weights_exit_2_naming_the_file(tmp_path, capsys, tiny, command):
    bad = _corrupt(tiny, tmp_path / "flipped.pt", 64)
    if command == "plan":
        args = ["plan", str(DOMAINS / "domain.pddl"), str(DOMAINS / "swap-2.pddl"),
                "--predictor", "afpnet", "--model", str(bad)]
    else:
        args = ["evaluate", "--data", str(tmp_path / "no-data"), "--model", str(bad)]
    rc = main(args)
    captured = capsys.readouterr()
    assert rc == 2, captured.err
    assert str(bad) in captured.err and "checksum" in captured.err
    assert "Traceback" not in captured.err and captured.out == ""
