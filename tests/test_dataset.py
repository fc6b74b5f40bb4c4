"""Dataset files: shard writing/reading, the LabelledSet reader, byte-reproducibility,
interrupted and resumed generation, corrupt files.

The file machinery is tested here with a cheap, deterministic stand-in for the motion checks
(`RuleChecker`) so that many generations stay fast; the real checks are exercised end to end in
tests/test_labels.py and tests/test_backends.py.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from geometry.errors import InputError
from geometry.grasp_types import ActionKind, GraspType, action_index
from geometry.grasps import graspable
from learn import dataset as ds
from learn.generate import GenerateConfig, generate, scene_seed, shard_seeds
from learn.labels import ITEM_PICK, ITEM_PLACE, CheckOutcome, label_scene


class RuleChecker:
    """Feasible iff within 0.7 m of the base and not a top grasp at a covered box."""

    def begin_scene(self, scene):
        self.scene = scene

    def graspable(self, box, pose, grasp):
        return graspable(box, pose, grasp)

    def _rule(self, pose, grasp):
        if math.hypot(pose.x, pose.y) > 0.7:
            return CheckOutcome(False, "no_ik")
        covered = any(s.bottom > pose.z and abs(s.center[0] - pose.x) < s.size[0] / 2
                      for s in self.scene.surfaces)
        if covered and grasp in (GraspType.TOP_X, GraspType.TOP_Y):
            return CheckOutcome(False, "approach_collision")
        return CheckOutcome(True, "")

    def pick(self, scene, box, grasp, seed):
        return self._rule(scene.placements[box], grasp)

    def place(self, scene, box, grasp, target, seed):
        return self._rule(target, grasp)

    def close(self):
        pass


CALLS: list[list[int]] = []


def rule_chunk(seeds, n_boxes, image_size, place_grasps, local=0.0, layout="paper"):
    CALLS.append(list(seeds))
    checker = RuleChecker()
    return [label_scene(s, n_boxes, image_size, checker, place_grasps, local, layout)
            for s in seeds]


CFG = GenerateConfig(scenes=7, seed=3, n_boxes=2, image_size=16, scenes_per_shard=3)


def _gen(out: Path, cfg=CFG, **kw):
    return generate(cfg, out, task_fn=rule_chunk, **kw)


def _bytes(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in ds.shard_paths(d)}


def test_label_scene_structure():
    part = label_scene(11, 2, 16, RuleChecker())
    assert part.images.dtype == np.uint8 and part.images.shape[1:] == (10, 16, 16)
    assert part.n_items == 2 * 7  # per box: one pick item, six place targets
    assert list(part.item_kind) == ([ITEM_PICK] + [ITEM_PLACE] * 6) * 2
    assert part.item_placement[0] == -1 and part.item_placement[7] == -1
    for got, drawn in zip(part.item_placement[1:7], [0, 0, 1, 1, 2, 2], strict=False):
        assert got in (drawn, 0)  # the drawn type, or RANDOM when it was impossible
    picks = part.action < 6
    assert set(part.item[picks]) <= {0, 7}
    assert (part.item_kind[part.item[~picks]] == ITEM_PLACE).all()
    assert part.label.dtype == np.uint8 and set(np.unique(part.label)) <= {0, 1}
    assert all((r == "") == bool(lab) for r, lab in zip(part.reason, part.label, strict=False))
    # a pick item shows its box in the views and in the masks
    assert part.images[0, :5].any() and part.images[0, 5:].any()


def test_one_place_grasp_per_target():
    every = label_scene(11, 2, 16, RuleChecker())
    one = label_scene(11, 2, 16, RuleChecker(), place_grasps="one")
    assert np.array_equal(one.images, every.images)
    place = one.action >= 6
    items = one.item[place]
    assert len(items) == len(set(items.tolist())) == 12  # one place label per target
    assert (one.action[~place] == every.action[every.action < 6]).all()  # picks unchanged
    for it, a in zip(items, one.action[place], strict=False):
        assert a in every.action[(every.item == it)]
    assert label_scene(11, 2, 16, RuleChecker(), place_grasps="one").action.tolist() == \
        one.action.tolist()
    with pytest.raises(InputError):
        GenerateConfig(scenes=2, seed=1, place_grasps="some").validate()


def test_write_read_round_trip(tmp_path):
    parts = [label_scene(s, 2, 16, RuleChecker()) for s in (1, 2)]
    path = ds.write_shard(tmp_path, 4, parts, {"dataset_seed": 0})
    assert path.name == "shard-00004.npz"
    data = ds.read_shard(path)
    assert list(data)[:len(ds.MEMBERS)] == list(ds.MEMBERS)  # fixed member order
    m0 = parts[0].n_items
    assert np.array_equal(data["images"], np.concatenate([p.images for p in parts]))
    assert np.array_equal(data["item"][parts[0].n_labels:], parts[1].item + m0)
    assert data["item_scene"].tolist() == [1] * m0 + [2] * parts[1].n_items
    names = [str(r) for r in data["reasons"]]
    got = [names[i] if i >= 0 else "" for i in data["reason"]]
    assert got == parts[0].reason + parts[1].reason
    assert data["meta_dict"] == {"dataset_seed": 0, "format": ds.FORMAT_VERSION, "shard": 4}
    # ordinary numpy can read it without pickles
    with np.load(path, allow_pickle=False) as z:
        assert z["label"].shape == data["label"].shape


def test_generate_and_load(tmp_path):
    man = _gen(tmp_path / "d")
    assert man["complete"] and man["n_shards"] == 3
    assert sorted(man["shards"]) == ["shard-00000.npz", "shard-00001.npz", "shard-00002.npz"]
    assert man["scene_seeds"] == {"rule": "seed * 1000000 + i", "first": 3_000_000,
                                  "last": 3_000_006}
    data = ds.load(tmp_path / "d")
    assert isinstance(data, ds.LabelledSet)
    assert data.images.dtype == np.uint8 and data.images.shape[1:] == (10, 16, 16)
    assert data.item.dtype == np.int32 and data.action.dtype == np.int8
    assert data.label.dtype == np.uint8 and data.reason.dtype == np.int8
    assert data.item_scene.dtype == np.int64
    assert data.item.max() < len(data.images)
    assert sorted(set(data.item_scene.tolist())) == [scene_seed(3, i) for i in range(7)]
    assert ((data.reason == -1) == (data.label == 1)).all()
    assert set(data.reasons) <= {"no_ik", "approach_collision"}
    c = man["counts"]
    assert c["scenes"] == 7 and c["items"] == len(data.images) == 7 * 14
    assert c["labels"] == len(data) and c["feasible"] == int(data.label.sum())
    assert man["balance"]["feasible_fraction"] == pytest.approx(data.label.mean())
    shares = sum(v["share"] for v in man["reasons"].values())
    assert shares == pytest.approx(1.0)
    assert man["time"]["labelling_seconds"] > 0 and man["rate"]["scenes_per_second"] > 0
    # labels agree with a fresh labelling of the same scene
    again = label_scene(scene_seed(3, 5), 2, 16, RuleChecker())
    rows = data.item_scene[data.item] == scene_seed(3, 5)
    assert np.array_equal(data.label[rows], again.label)
    assert np.array_equal(data.action[rows], again.action)


def test_same_seed_same_bytes_other_seed_other_scenes(tmp_path):
    _gen(tmp_path / "a")
    _gen(tmp_path / "b", chunk_size=1)
    a, b = _bytes(tmp_path / "a"), _bytes(tmp_path / "b")
    assert a == b and len(a) == 3
    other = GenerateConfig(scenes=3, seed=4, n_boxes=2, image_size=16, scenes_per_shard=3)
    _gen(tmp_path / "c", other)
    assert not set(ds.load(tmp_path / "c").item_scene) & set(ds.load(tmp_path / "a").item_scene)


def test_npz_is_deterministic_and_atomic(tmp_path):
    arrays = {"x": np.arange(10, dtype=np.int8), "y": np.ones((2, 3), np.uint8)}
    ds.write_npz(tmp_path / "one.npz", arrays)
    ds.write_npz(tmp_path / "two.npz", arrays)
    assert (tmp_path / "one.npz").read_bytes() == (tmp_path / "two.npz").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.npz", "two.npz"]  # no temp left

    def boom(f):
        f.write(b"partial")
        raise RuntimeError("disk full")
    with pytest.raises(RuntimeError):
        ds._atomic_write(tmp_path / "one.npz", boom)
    assert (tmp_path / "one.npz").read_bytes() == (tmp_path / "two.npz").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.npz", "two.npz"]


class Interrupt(KeyboardInterrupt):
    pass


def test_interrupted_generation_resumes_without_loss_or_duplicates(tmp_path):
    full = tmp_path / "full"
    _gen(full)
    part = tmp_path / "part"

    def stop_after_first(index, path):
        raise Interrupt

    CALLS.clear()
    with pytest.raises(KeyboardInterrupt):
        _gen(part, on_shard=stop_after_first)
    assert [p.name for p in ds.shard_paths(part)] == ["shard-00000.npz"]
    man = json.loads((part / "manifest.json").read_text())
    assert man["complete"] is False and list(man["shards"]) == ["shard-00000.npz"]
    with pytest.raises(InputError, match="incomplete"):
        ds.load(part)
    assert len(ds.load(part, allow_partial=True).item_scene) > 0
    kept = (part / "shard-00000.npz").stat().st_mtime_ns

    CALLS.clear()
    seen = []
    man = _gen(part, progress=seen.append)
    assert seen[0] == 3  # the finished shard's scenes count as done from the start
    assert sum(seen) == 7
    done_now = sorted(s for c in CALLS for s in c)
    assert done_now == shard_seeds(CFG, 1) + shard_seeds(CFG, 2)  # shard 0 not redone
    assert (part / "shard-00000.npz").stat().st_mtime_ns == kept
    assert man["complete"] and _bytes(part) == _bytes(full)
    data = ds.load(part)
    seeds = data.item_scene[data.item_kind == ITEM_PICK]
    assert len(seeds) == len(set(seeds.tolist())) * 2  # two boxes per scene, none twice
    assert sorted(set(seeds.tolist())) == [scene_seed(3, i) for i in range(7)]

    CALLS.clear()
    _gen(part)  # a finished dataset: nothing to do
    assert CALLS == []


def test_corrupt_shard_is_reported_and_redone(tmp_path):
    d = tmp_path / "d"
    _gen(d)
    good = _bytes(d)
    path = d / "shard-00001.npz"
    path.write_bytes(path.read_bytes()[: len(good["shard-00001.npz"]) // 2])
    with pytest.raises(InputError) as err:
        ds.read_shard(path)
    assert "shard-00001.npz" in err.value.format()
    with pytest.raises(InputError):
        ds.load(d)
    CALLS.clear()
    _gen(d)
    assert sorted(s for c in CALLS for s in c) == shard_seeds(CFG, 1)
    assert _bytes(d) == good


def test_other_options_in_the_same_directory_are_refused(tmp_path):
    d = tmp_path / "d"
    _gen(d)
    with pytest.raises(InputError, match="another dataset"):
        _gen(d, GenerateConfig(scenes=7, seed=4, n_boxes=2, image_size=16, scenes_per_shard=3))


def test_bad_inputs(tmp_path):
    with pytest.raises(InputError, match="not a dataset directory"):
        ds.load(tmp_path)
    (tmp_path / "manifest.json").write_text("{nope")
    with pytest.raises(InputError, match="JSON"):
        ds.load(tmp_path)
    with pytest.raises(InputError):
        GenerateConfig(scenes=0, seed=1).validate()
    with pytest.raises(InputError):
        GenerateConfig(scenes=5, seed=-1).validate()
    bad = tmp_path / "bad.npz"
    ds.write_npz(bad, {"images": np.zeros((1, 10, 4, 4), np.uint8)})
    with pytest.raises(InputError, match="no member"):
        ds.read_shard(bad)


def test_load_merges_reason_codes_across_shards(tmp_path):
    a = label_scene(1, 2, 16, RuleChecker())
    b = label_scene(2, 2, 16, RuleChecker())
    b.reason = ["zz_other" if r else "" for r in b.reason]  # a reason only shard 1 has
    ds.write_shard(tmp_path, 0, [a], {})
    ds.write_shard(tmp_path, 1, [b], {})
    ds.write_json(tmp_path / "manifest.json", {"complete": True, "n_shards": 2})
    data = ds.load(tmp_path)
    names = [data.reasons[i] if i >= 0 else "" for i in data.reason]
    assert names == a.reason + b.reason
    assert np.array_equal(data.item[a.n_labels:], b.item + a.n_items)


def test_action_indices_follow_the_shared_order():
    part = label_scene(21, 2, 16, RuleChecker())
    assert action_index(ActionKind.PICK, GraspType.TOP_X) == 0
    assert ((part.action >= 0) & (part.action < 12)).all()
    place = part.action >= 6
    assert (part.item_kind[part.item[place]] == ITEM_PLACE).all()


# ---------------------------------------------------------------- the CLI, with the real checks

@pytest.mark.slow  # in .ci/run's slow subset
def test_cli_generate_and_show_end_to_end(tmp_path, capsys):
    from afp_pddl.cli.main import main

    out = tmp_path / "data"
    rc = main(["dataset", "generate", "--scenes", "2", "--seed", "9", "--out", str(out),
               "--workers", "1", "--image-size", "16", "--scenes-per-shard", "1"])
    cap = capsys.readouterr()
    assert rc == 0
    assert "2 scenes" in cap.out and "labels" in cap.out
    assert "labelling" in cap.err and "scene/s" in cap.err  # the progress bar, on stderr
    data = ds.load(out)
    assert sorted(set(data.item_scene.tolist())) == [9_000_000, 9_000_001]
    assert set(data.reasons) <= {"no_ik", "grasp_collision", "approach_collision", "no_path"}
    man = json.loads((out / "manifest.json").read_text())
    assert man["counts"]["labels"] == len(data) and man["complete"]

    rc = main(["dataset", "show", str(out), "--out", str(tmp_path / "pics"), "--samples", "2"])
    cap = capsys.readouterr()
    assert rc == 0
    assert f"{len(data)}:" in cap.out and "reasons of the infeasible labels" in cap.out
    pngs = sorted(p.name for p in (tmp_path / "pics").iterdir())
    assert pngs == ["sample-0.png", "sample-1.png"]
    assert (tmp_path / "pics" / "sample-0.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_interrupt_and_bad_input(tmp_path, capsys, monkeypatch):
    import learn.generate
    from afp_pddl.cli.main import main

    def interrupted(*args, **kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(learn.generate, "generate", interrupted)
    rc = main(["dataset", "generate", "--scenes", "2", "--seed", "1", "--out",
               str(tmp_path / "d"), "--workers", "1"])
    assert rc == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "run the same command again" in err
    assert "Traceback" not in err
    monkeypatch.undo()
    assert main(["dataset", "generate", "--scenes", "0", "--seed", "1", "--out",
                 str(tmp_path / "e")]) == 2
    assert "scenes" in capsys.readouterr().err
    assert main(["dataset", "show", str(tmp_path / "nothing")]) == 2


def test_five_box_scenes_label_every_box():
    part = label_scene(4, 5, 16, RuleChecker())
    assert part.n_items == 5 * 7 and sorted(set(part.item_box.tolist())) == [0, 1, 2, 3, 4]
    assert part.n_labels > 5 * 6


# ------------------------------------------------------------------ re-encoding

def test_reencode_gives_the_dataset_that_generate_writes(tmp_path):
    """Zoom channels added to a labelled dataset without relabelling: the same shard bytes and
    manifest config as a generation with the zoom; the labels untouched; a rerun is a no-op."""
    from dataclasses import replace

    from learn.reencode import reencode

    _gen(tmp_path / "plain")
    zoom_cfg = replace(CFG, local_extent=0.3)
    direct = _gen(tmp_path / "direct", zoom_cfg)
    CALLS.clear()
    man = reencode(tmp_path / "plain", tmp_path / "re", local_extent=0.3)
    assert CALLS == []  # not one action checked
    assert _bytes(tmp_path / "re") == _bytes(tmp_path / "direct")
    assert man["config"] == direct["config"] and man["config"]["local_extent"] == 0.3
    assert man["reencoded"]["from_config"] == _gen(tmp_path / "plain")["config"]
    a, b = ds.load(tmp_path / "plain"), ds.load(tmp_path / "re")
    assert b.images.shape[1:] == (20, 16, 16)
    np.testing.assert_array_equal(b.images[:, :10], a.images)
    np.testing.assert_array_equal(a.label, b.label)
    before = _bytes(tmp_path / "re")
    reencode(tmp_path / "plain", tmp_path / "re", local_extent=0.3)   # all shards kept
    assert _bytes(tmp_path / "re") == before
    # and back: dropping the zoom gives the plain dataset again
    reencode(tmp_path / "re", tmp_path / "back", local_extent=0.0)
    assert _bytes(tmp_path / "back") == _bytes(tmp_path / "plain")


def test_reencode_bad_input(tmp_path):
    from learn.reencode import reencode

    with pytest.raises(InputError, match="manifest"):
        reencode(tmp_path / "none", tmp_path / "out")
    _gen(tmp_path / "d")
    with pytest.raises(InputError, match="another directory"):
        reencode(tmp_path / "d", tmp_path / "d", local_extent=0.3)
    with pytest.raises(InputError, match="half-extent"):
        reencode(tmp_path / "d", tmp_path / "o", local_extent=-1)


def test_more_scenes_grow_a_dataset_as_if_generated_at_once(tmp_path):
    from dataclasses import replace

    _gen(tmp_path / "d")                                    # 7 scenes: shards of 3, 3, 1
    CALLS.clear()
    man = _gen(tmp_path / "d", replace(CFG, scenes=10))     # 10 scenes: shards 3, 3, 3, 1
    labelled = sorted(s for call in CALLS for s in call)
    # the two full shards are kept; the partial one is redone with its new scenes
    assert labelled == [scene_seed(3, i) for i in range(6, 10)]
    assert man["complete"] and man["config"]["scenes"] == 10
    _gen(tmp_path / "direct", replace(CFG, scenes=10))
    assert _bytes(tmp_path / "d") == _bytes(tmp_path / "direct")
    with pytest.raises(InputError, match="another dataset"):
        _gen(tmp_path / "d", replace(CFG, scenes=4))        # shrinking is not growing


def test_several_directories_load_as_one_set(tmp_path):
    """2-box and 5-box scenes trained together: items, labels and reasons of both, in order,
    with item indices remapped; the manifest keeps both parts and only the shared config."""
    two = _gen(tmp_path / "two")
    five_cfg = GenerateConfig(scenes=2, seed=4, n_boxes=5, image_size=16, scenes_per_shard=3)
    five = _gen(tmp_path / "five", five_cfg)
    a, b = ds.load(tmp_path / "two"), ds.load(tmp_path / "five")
    both = ds.load_many([tmp_path / "two", tmp_path / "five"])
    assert len(both) == len(a) + len(b) and len(both.images) == len(a.images) + len(b.images)
    assert np.array_equal(both.images, np.concatenate([a.images, b.images]))
    assert np.array_equal(both.item, np.concatenate([a.item, b.item + len(a.images)]))
    assert np.array_equal(both.label, np.concatenate([a.label, b.label]))
    assert np.array_equal(both.item_scene, np.concatenate([a.item_scene, b.item_scene]))
    names = [both.reasons[i] if i >= 0 else "" for i in both.reason]
    assert names == ([a.reasons[i] if i >= 0 else "" for i in a.reason]
                     + [b.reasons[i] if i >= 0 else "" for i in b.reason])
    assert both.manifest["parts"] == [two, five]
    assert both.manifest["config"]["image_size"] == 16 and "n_boxes" not in both.manifest["config"]
    assert ds.load_many([tmp_path / "two"]).manifest == two


def test_several_directories_refuse_what_would_be_wrong(tmp_path):
    _gen(tmp_path / "a")
    with pytest.raises(InputError, match="given twice"):
        ds.load_many([tmp_path / "a", tmp_path / "." / "a"])
    _gen(tmp_path / "same-seeds", GenerateConfig(scenes=2, seed=3, n_boxes=2, image_size=16,
                                                 scenes_per_shard=3))
    with pytest.raises(InputError, match="scene seed 3000000 is also in") as e:
        ds.load_many([tmp_path / "a", tmp_path / "same-seeds"])
    assert "same-seeds" in str(e.value)
    _gen(tmp_path / "big", GenerateConfig(scenes=2, seed=5, n_boxes=2, image_size=32,
                                          scenes_per_shard=3))
    with pytest.raises(InputError, match="disagree on the image shape") as e:
        ds.load_many([tmp_path / "a", tmp_path / "big"])
    assert "big" in str(e.value)
    with pytest.raises(InputError, match="no dataset"):
        ds.load_many([])


def test_the_cupboards_layout_is_recorded_and_kept(tmp_path):
    """A `--layout cupboards` dataset: other scenes than the paper's from the same seeds, the
    layout in its manifest and shards (a rerun with another layout is refused), and kept by a
    re-encoding, whose images equal a generation at the new size."""
    from dataclasses import replace

    from learn.reencode import reencode

    cup = replace(CFG, layout="cupboards")
    man = _gen(tmp_path / "cup", cup)
    plain = _gen(tmp_path / "plain")
    assert man["config"]["layout"] == "cupboards" and "layout" not in plain["config"]
    a, b = ds.load(tmp_path / "cup"), ds.load(tmp_path / "plain")
    assert np.array_equal(a.item_scene[:1], b.item_scene[:1])  # the same seeds...
    assert not np.array_equal(a.images[:len(b.images)], b.images[:len(a.images)])  # ...other scenes
    assert ds.read_shard(ds.shard_paths(tmp_path / "cup")[0])["meta_dict"]["layout"] == "cupboards"
    with pytest.raises(InputError, match="another dataset"):
        _gen(tmp_path / "cup")
    again = _gen(tmp_path / "cup", cup)  # the same layout: every shard kept
    assert again["config"] == man["config"]
    re = reencode(tmp_path / "cup", tmp_path / "re", image_size=8)
    assert re["config"]["layout"] == "cupboards"
    _gen(tmp_path / "direct8", replace(cup, image_size=8))
    assert _bytes(tmp_path / "re") == _bytes(tmp_path / "direct8")
    with pytest.raises(InputError, match="expected one of paper, cupboards"):
        GenerateConfig(scenes=1, seed=1, layout="attic").validate()


def test_shards_carry_the_hand_clearances_of_their_items(tmp_path):
    """Every image comes with the 24 clearances of `geometry.clearance` for the same scene, box
    and pose (the place items' scene lacks the box, as their images do)."""
    from geometry.clearance import hand_clearance
    from learn.labels import scene_items
    from learn.scene_sampler import sample_scene

    _gen(tmp_path / "d")
    data = ds.load(tmp_path / "d")
    assert data.item_clearance.shape == (data.images.shape[0], 24)
    assert data.item_clearance.dtype == np.float32
    at = 0
    for seed in np.unique(data.item_scene)[:2]:
        scene = sample_scene(int(seed), CFG.n_boxes)
        for it in scene_items(scene, int(seed)):
            want = hand_clearance(it.shown, scene.boxes[it.box_index].name, it.pose)
            np.testing.assert_array_equal(data.item_clearance[at], want)
            at += 1


def test_a_dataset_from_before_the_clearances_loads_and_reencode_adds_them(tmp_path):
    """Shards without `item_clearance` (datasets made before it) still load; a model that needs
    them says how to add them; `dataset reencode` adds them without checking an action, giving
    the bytes that a generation writes now."""
    from learn.reencode import reencode
    from learn.train import ActionSet

    _gen(tmp_path / "now")
    old = tmp_path / "old"
    old.mkdir()
    manifest = ds.read_manifest(tmp_path / "now")
    for info in manifest["shards"].values():  # it predates the shard checksums too
        del info["sha256"], info["bytes"]
    ds.write_json(old / ds.MANIFEST, manifest)
    for path in ds.shard_paths(tmp_path / "now"):
        with np.load(path) as z:
            ds.write_npz(old / path.name, {k: z[k] for k in z.files if k != "item_clearance"})
    data = ds.load(old)
    assert data.item_clearance is None
    s = ActionSet.of(data, str(old))
    with pytest.raises(InputError, match="dataset reencode") as err:
        s.clearances(s.item[:3])
    assert err.value.location.file == str(old)
    CALLS.clear()
    reencode(old, tmp_path / "re")
    assert CALLS == []
    assert _bytes(tmp_path / "re") == _bytes(tmp_path / "now")
