"""Fuzzing the scene and bridge readers: whatever the bytes, the result is a scene or binding, or
an InputError located in the file; never another exception."""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from afp_pddl.pddl.parser import parse_domain_file
from afp_pddl.tamp.binding import binding_from_text
from geometry.errors import InputError
from geometry.scene_file import scene_from_text
from geometry.yaml_reader import decode

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"
SCENE = (DOMAINS / "reorder-2.scene.yaml").read_text()
BRIDGE = (DOMAINS / "bridge.yaml").read_text()
DOMAIN = parse_domain_file(DOMAINS / "domain.pddl")

FUZZ = settings(max_examples=100, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])
YAMLISH = st.lists(st.sampled_from(list("{}[]:,-&*!|>'\"#%@`?<= \n\t.")
                                    + ["<<", "~", "yes", "nan", ".inf", "1e300", "0x1f",
                                       "2001-02-30", "boxes", "poses", "size", "b1", "actions",
                                       "kind", "pick", "\x00", "é", "\ufeff", "9" * 30]),
                   max_size=60).map("".join)
TOKENS = ["1.0e+300", "-0", ".nan", "-.inf", "9" * 400, "&a", "*a", "<<: *a", "{", "]", ": ",
          "\n  ", "\t", "'", "!!binary", "!!python/object:os.system", "? ", "|", "~", "é", "\x00"]


def _read(what: str, data: bytes) -> None:
    """Read `data` as a scene or bridge file: anything but an InputError fails the test."""
    source = f"fuzz.{what}.yaml"
    try:
        text = decode(data, source)
        if what == "scene":
            scene_from_text(text, source)
        else:
            binding_from_text(text, DOMAIN, source)
    except InputError as exc:
        assert exc.location.file == source
        exc.format()


@st.composite
def mutations(draw, base: str) -> bytes:
    """`base` with a few slices deleted, repeated, or replaced by hostile tokens or bytes."""
    data = base.encode()
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(data)))
        j = draw(st.integers(i, min(len(data), i + 12)))
        op = draw(st.sampled_from(["delete", "repeat", "token", "bytes"]))
        if op == "delete":
            data = data[:i] + data[j:]
        elif op == "repeat":
            data = data[:j] + data[i:j] + data[j:]
        elif op == "token":
            data = data[:i] + draw(st.sampled_from(TOKENS)).encode() + data[j:]
        else:
            data = data[:i] + draw(st.binary(min_size=1, max_size=4)) + data[j:]
    return data


@FUZZ
@given(what=st.sampled_from(["scene", "bridge"]), data=st.binary(max_size=200))
def test_random_bytes(what, data):
    _read(what, data)


@FUZZ
@given(what=st.sampled_from(["scene", "bridge"]), text=YAMLISH)
def test_random_yamlish_text(what, text):
    _read(what, text.encode("utf-8", "surrogatepass"))


@FUZZ
@given(data=mutations(SCENE))
def test_mutated_scene(data):
    _read("scene", data)


@FUZZ
@given(data=mutations(BRIDGE))
def test_mutated_bridge(data):
    _read("bridge", data)
