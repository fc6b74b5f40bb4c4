"""learn.checkpoint: round trip gives identical outputs; every kind of bad file is an
InputError that names the file and what is wrong."""

from __future__ import annotations

import pickle

import pytest
import torch

from geometry.errors import InputError
from learn import checkpoint
from learn.model import AFPNet, AFPNetConfig

SMALL = AFPNetConfig(image_size=32, stem_width=8, widths=(8, 16), blocks=(1, 1), latent_dim=24,
                     action_dim=8, hidden_dims=(16,))


@pytest.fixture
def saved(tmp_path):
    torch.manual_seed(0)
    model = AFPNet(SMALL)
    # move BN running stats away from their init so that they are part of what is checked
    model.train()
    with torch.no_grad():
        model.encode(torch.rand(8, 10, 32, 32) * 3)
    model.eval()
    path = checkpoint.save(model, tmp_path / "m.pt", extra={"val_auc": 0.9, "seeds": [1, 2]})
    return model, path


def test_round_trip_identical_outputs(saved, tmp_path):
    model, path = saved
    loaded, meta = checkpoint.load(path)
    assert meta == {"val_auc": 0.9, "seeds": [1, 2]}
    assert loaded.config == model.config and not loaded.training
    x = torch.rand(4, 10, 32, 32)
    with torch.no_grad():
        assert torch.equal(model.decode_all(model.encode(x)), loaded.decode_all(loaded.encode(x)))
    # atomic write leaves no temporary file behind
    assert [p.name for p in tmp_path.iterdir()] == ["m.pt"]


def test_load_flushes_subnormal_weights_without_changing_outputs(tmp_path):
    """Weight decay leaves weights in the subnormal range, which slow CPU arithmetic down;
    `load` zeroes them, and the outputs stay bit-identical. `build` (used to resume training)
    keeps them, so a resumed run continues exactly."""
    torch.manual_seed(1)
    model = AFPNet(SMALL).eval()
    tiny = torch.finfo(torch.float32).tiny
    with torch.no_grad():
        for p in model.parameters():
            mask = torch.rand(p.shape) < 0.3
            p[mask] = (torch.rand(int(mask.sum())) - 0.5) * tiny  # subnormal or zero
    n_sub = sum(int(((p != 0) & (p.abs() < tiny)).sum()) for p in model.parameters())
    assert n_sub > 1000
    path = checkpoint.save(model, tmp_path / "m.pt")
    loaded, _ = checkpoint.load(path)
    assert all(not ((p != 0) & (p.abs() < tiny)).any() for p in loaded.parameters())
    kept = checkpoint.build(checkpoint.read(path), path)
    assert sum(int(((p != 0) & (p.abs() < tiny)).sum()) for p in kept.parameters()) == n_sub
    assert checkpoint.flush_subnormal(kept) == n_sub
    x = torch.rand(6, 10, 32, 32)
    with torch.no_grad():
        assert torch.equal(model.decode_all(model.encode(x)), loaded.decode_all(loaded.encode(x)))


def test_loads_with_weights_only(saved):
    _, path = saved
    payload = torch.load(path, weights_only=True)
    assert payload["format"] == "afp-net" and payload["config"]["widths"] == [8, 16]


def _expect(path, *fragments):
    with pytest.raises(InputError) as info:
        checkpoint.load(path)
    text = info.value.format()
    assert str(path) in text
    for f in fragments:
        assert f in text, text
    return info.value


def test_missing_file(tmp_path):
    _expect(tmp_path / "nope.pt", "not found")


def test_truncated(saved, tmp_path):
    _, path = saved
    data = path.read_bytes()
    bad = tmp_path / "truncated.pt"
    bad.write_bytes(data[: len(data) // 2])
    _expect(bad, "not a readable AFP-Net checkpoint")


def test_corrupt_bytes(saved, tmp_path):
    _, path = saved
    data = bytearray(path.read_bytes())
    bad = tmp_path / "corrupt.pt"
    bad.write_bytes(b"\x00" * 64 + bytes(data[64:]))
    _expect(bad, "not a readable AFP-Net checkpoint")
    text = tmp_path / "text.pt"
    text.write_text("hello, I am not a model\n")
    _expect(text, "not a readable AFP-Net checkpoint")


def test_arbitrary_pickle_is_refused(tmp_path):
    """A pickle with a class in it would run code when unpickled; weights_only refuses it."""
    bad = tmp_path / "evil.pt"
    with open(bad, "wb") as f:
        torch.save({"format": "afp-net", "version": 1, "obj": pickle.Pickler}, f)
    _expect(bad, "not a readable AFP-Net checkpoint")


def test_wrong_format(saved, tmp_path):
    model, _ = saved
    plain = tmp_path / "plain_state_dict.pt"
    torch.save(model.state_dict(), plain)
    err = _expect(plain, "not an AFP-Net checkpoint", "format")
    assert err.key == "format"
    lst = tmp_path / "list.pt"
    torch.save([1, 2, 3], lst)
    _expect(lst, "not an AFP-Net checkpoint", "list")


def _tamper(path, tmp_path, name, fn):
    """A copy of the checkpoint changed by `fn`, its checksum made to match again (a file that is
    consistent but wrong, as another version of the code could write it)."""
    payload = torch.load(path, weights_only=True)
    fn(payload)
    if isinstance(payload.get("state_dict"), dict) and "checksum" in payload:
        payload["checksum"] = {"sha256": checkpoint.state_digest(payload["state_dict"])}
    out = tmp_path / name
    torch.save(payload, out)
    return out


def test_version_mismatch(saved, tmp_path):
    _, path = saved
    bad = _tamper(path, tmp_path, "v99.pt", lambda p: p.__setitem__("version", 99))
    _expect(bad, "unsupported checkpoint version 99")


def test_missing_keys(saved, tmp_path):
    _, path = saved
    bad = _tamper(path, tmp_path, "missing.pt",
                  lambda p: p["state_dict"].pop("encoder.fc.weight"))
    _expect(bad, "missing weights", "encoder.fc.weight")


def test_unexpected_keys(saved, tmp_path):
    _, path = saved
    bad = _tamper(path, tmp_path, "extra.pt",
                  lambda p: p["state_dict"].__setitem__("head.99.weight", torch.zeros(1)))
    _expect(bad, "unexpected weights", "head.99.weight")


def test_shape_mismatch(saved, tmp_path):
    _, path = saved
    bad = _tamper(path, tmp_path, "shape.pt",
                  lambda p: p["state_dict"].__setitem__("encoder.fc.weight", torch.zeros(3, 3)))
    _expect(bad, "encoder.fc.weight", "(3, 3)", "needs")


def test_config_that_does_not_match_weights(saved, tmp_path):
    _, path = saved
    bad = _tamper(path, tmp_path, "cfg.pt",
                  lambda p: p["config"].__setitem__("latent_dim", 48))
    _expect(bad, "shape")
    bad2 = _tamper(path, tmp_path, "cfg2.pt",
                   lambda p: p["config"].__setitem__("no_such_option", 1))
    _expect(bad2, "invalid network config", "no_such_option")
    bad3 = _tamper(path, tmp_path, "cfg3.pt", lambda p: p.pop("config"))
    _expect(bad3, "missing or malformed 'config'")
