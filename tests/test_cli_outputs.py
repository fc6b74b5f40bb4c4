"""Output paths of `plan`, `verify` and the dataset commands: checked before any work (exit 2
naming the option and the path), missing directories created, and a found plan printed on
stdout even when an output cannot be written afterwards (exit 4)."""

from __future__ import annotations

import json
import stat
from pathlib import Path

import pytest

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.main import main
from afp_pddl.pddl.plan_io import write_plan

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = ROOT / "benchmarks" / "pddl" / "blocks"
CLASSICAL = [str(BLOCKS / "domain.pddl"), str(BLOCKS / "probBLOCKS-4-1.pddl")]
PICK = ROOT / "domains" / "pick-place"
TAMP = [str(PICK / "domain.pddl"), str(PICK / "reorder-2.pddl")]
FULL = Path("/dev/full")  # every write fails with ENOSPC


def _run(argv, capsys) -> tuple[int, str, str]:
    rc = main(argv)
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err
    return rc, cap.out, cap.err


def test_missing_directories_of_an_output_are_created(tmp_path, capsys):
    out = tmp_path / "a" / "b" / "plan.txt"
    rc, text, _ = _run(["plan", *CLASSICAL, "--out", str(out)], capsys)
    assert rc == ExitCode.OK and out.read_text() == text and text.startswith("(")


@pytest.mark.parametrize("make, why", [
    (lambda d: (d / "file").write_text("x") and d / "file" / "plan.txt", "is not a directory"),
    (lambda d: d, "is a directory; expected a file name"),
    (lambda d: Path(CLASSICAL[1]), "is the input file"),
])
def test_an_unwritable_output_is_refused_before_planning(tmp_path, capsys, make, why):
    target = make(tmp_path)
    before = sorted(tmp_path.iterdir())
    problem = Path(CLASSICAL[1]).read_bytes()
    rc, out, err = _run(["plan", *CLASSICAL, "--out", str(target)], capsys)
    assert rc == ExitCode.BAD_INPUT and out == ""
    assert err.startswith(f"--out: cannot write {target}: ") and why in err
    assert "expanded" not in err and "search" not in err.lower()  # no planning was done
    assert sorted(tmp_path.iterdir()) == before  # no DIR.tmp, nothing else left
    assert Path(CLASSICAL[1]).read_bytes() == problem


def test_two_outputs_on_one_path_are_refused(tmp_path, capsys):
    same = str(tmp_path / "x.json")
    rc, _, err = _run(["plan", *TAMP, "--stats", same, "--trajectory", same], capsys)
    assert rc == ExitCode.BAD_INPUT and "--stats" in err and "--trajectory" in err


def test_a_failed_plan_file_write_leaves_no_temporary_file(tmp_path):
    (tmp_path / "plan.txt").mkdir()
    with pytest.raises(OSError):
        write_plan(tmp_path / "plan.txt", [])
    assert [p.name for p in tmp_path.iterdir()] == ["plan.txt"]


@pytest.mark.skipif(not FULL.exists(), reason="needs /dev/full")
def test_a_plan_survives_an_output_that_fails_after_planning(capsys):
    rc, out, err = _run(["plan", *CLASSICAL, "--out", str(FULL)], capsys)
    assert rc == ExitCode.OUTPUT_ERROR
    assert out.startswith("(") and "; cost = " in out  # the plan, on stdout
    assert "--out: cannot write /dev/full: No space left on device" in err
    assert stat.S_ISCHR(FULL.stat().st_mode)  # written in place, not renamed over


@pytest.mark.skipif(not FULL.exists(), reason="needs /dev/full")
def test_tamp_prints_the_plan_and_writes_what_it_can(tmp_path, capsys):
    traj = tmp_path / "new" / "t.json"
    rc, out, err = _run(["plan", *TAMP, "--seed", "1", "--stats", str(FULL),
                         "--trajectory", str(traj)], capsys)
    assert rc == ExitCode.OUTPUT_ERROR
    assert out.splitlines()[-1].startswith("; cost = 4")
    assert "--stats: cannot write /dev/full" in err
    assert json.loads(traj.read_text())["ok"]


@pytest.mark.parametrize("argv", [
    ["plan", *TAMP, "--render", "{f}/pics"],
    ["plan", *TAMP, "--trajectory", "{f}/t.json"],
    ["verify", *TAMP, CLASSICAL[1], "--trajectory", "{f}/t.json"],
    ["dataset", "generate", "--scenes", "1", "--seed", "1", "--out", "{f}/d"],
    ["dataset", "show", str(ROOT), "--out", "{f}/pics"],
    ["dataset", "reencode", str(ROOT), "--out", "{f}/d"],
])
def test_every_command_checks_its_outputs_first(tmp_path, capsys, argv):
    f = tmp_path / "file"
    f.write_text("not a directory")
    argv = [a.replace("{f}", str(f)) for a in argv]
    rc, out, err = _run(argv, capsys)
    assert rc == ExitCode.BAD_INPUT and out == ""
    option = argv[argv.index(next(a for a in argv if "{" not in a and str(f) in a)) - 1]
    assert err.startswith(f"{option}: cannot write {f}/")
    assert f.read_text() == "not a directory"
