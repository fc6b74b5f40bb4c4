"""`bench.false_positives`: a model's errors on a real labelled dataset, re-checked with the
labeller's own checks, sorted by the robot part and the phase that decided each label."""

from __future__ import annotations

import pytest

from bench.false_positives import main, part_of, phase_of


@pytest.mark.parametrize("detail, part, phase", [
    ("at the place pose: panda_link5 with s0 (32.4 mm deep)", "arm", "at the place pose"),
    ("lift: panda_leftfinger with plate-left (1.9 mm deep)", "finger", "lift"),
    ("retreat: panda_hand with plate-right (2.5 mm deep)", "hand", "retreat"),
    ("descent: b1 with s2 (2.7 mm deep)", "held box", "descent"),
    ("retreat from b0: no_ik inverse kinematics", "-", "retreat"),
    ("no IK solution to place b1 (top_x)", "-", "no IK solution"),
    ("transit to the pre-grasp of b1: timeout", "-", "transit"),
    ("", "-", "other"),
])
def test_a_checks_detail_names_its_part_and_phase(detail, part, phase):
    assert part_of(detail) == part and phase_of(detail) == phase


def test_the_errors_of_the_packaged_weights_on_real_scenes_are_re_checked(tmp_path, capsys):
    from learn.generate import GenerateConfig, generate

    data = tmp_path / "data"
    generate(GenerateConfig(scenes=6, seed=3, place_grasps="one"), data)
    capsys.readouterr()
    assert main(["--data", str(data), "--show", "2"]) == 0
    out = capsys.readouterr().out
    counts = {}
    for block in out.split("\n\n")[1:]:
        head, *rows = block.strip().splitlines()
        name, n = head.split(":")[0], int(head.split(":")[1].split()[0])
        assert f"({n} re-checked)" in head  # the labeller gives the stored labels again
        tally = [r for r in rows if r.strip()[:1].isdigit()]
        assert sum(int(r.split()[0]) for r in tally) == n
        counts[name] = n
    assert set(counts) == {"false positives", "false negatives"}
    # these six scenes hold both kinds of error
    assert counts["false positives"] > 0 and counts["false negatives"] > 0
    assert "p 0." in out  # the most confident errors are listed with their p
