"""``eulerfilter demo`` through ``cli.main``, and the synthetic motion behind it."""

from __future__ import annotations

import contextlib
import io
import sys

import numpy as np
import pytest
from pictures import png_size

from eulerfilter.bvh import read_bvh
from eulerfilter.cli import main
from eulerfilter.commands import demo_motion
from eulerfilter.plot import INSTALL_HINT


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """Run the demo once; return its folder and what it printed."""
    out = tmp_path_factory.mktemp("demo") / "out"  # created by the demo itself
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = main(["demo", "--out", str(out)])
    return out, code, stdout.getvalue()


@pytest.mark.slow
def test_demo_writes_its_files(demo):
    out, code, printed = demo
    assert code == 0
    for name in ("naive.bvh", "repaired.bvh", "demo.png"):
        assert (out / name).is_file()
        assert str(out / name) in printed or f"  {name}" in printed
    assert f"Files in {out}" in printed


def test_repaired_file_passes_check_and_naive_fails(demo, capsys):
    out, _, _ = demo
    assert main(["check", str(out / "naive.bvh")]) == 1
    assert "NEEDS FIX" in capsys.readouterr().out
    assert main(["check", str(out / "repaired.bvh")]) == 0
    assert ": ok" in capsys.readouterr().out


def test_demo_prints_check_before_and_after(demo):
    _, _, printed = demo
    before, after = [part for part in printed.split("\n$ ")[1:] if " check " in part.split("\n")[0]]
    assert "NEEDS FIX" in before
    assert "180-degree flips" in before and "360-degree wraps" in before
    assert "near gimbal lock" in before
    assert "ok" in after.splitlines()[1]


def test_demo_png_is_one_row_per_joint(demo):
    out, _, _ = demo
    assert (out / "demo.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = png_size(out / "demo.png")
    # One row of two panels per joint: taller than wide once there are four rows.
    assert height > width * 0.9 and len(demo_motion.SKELETON) == 4


def test_repair_recovers_the_true_motion(demo):
    out, _, _ = demo
    naive = read_bvh(out / "naive.bvh")
    repaired = read_bvh(out / "repaired.bvh")
    truth = demo_motion.true_angles()
    for index, joint in enumerate(repaired.joints):
        columns = list(joint.rotation_columns)
        # The naive file is far from the truth (wraps and flips), the repaired one is on it.
        assert np.abs(naive.values[:, columns] - truth[:, index]).max() > 170
        np.testing.assert_allclose(repaired.values[:, columns], truth[:, index], atol=1e-5)


def test_demo_motion_has_every_problem():
    naive = demo_motion.naive_angles()
    steps = np.abs(np.diff(naive, axis=0))
    assert (steps.max(axis=(0, 2)) > 300).all()  # every joint jumps somewhere
    arm = [j.name for j in demo_motion.SKELETON].index("LeftArm")
    assert np.abs(demo_motion.true_angles()[:, arm, 1]).max() > 90  # passes gimbal lock
    assert len(set(demo_motion.ORDERS)) == len(demo_motion.SKELETON)


@pytest.mark.slow
def test_default_out_folder_and_same_bytes_every_run(demo, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["demo"]) == 0
    assert "Files in eulerfilter-demo" in capsys.readouterr().out
    folder = tmp_path / "eulerfilter-demo"
    assert (folder / "naive.bvh").read_bytes() == (demo[0] / "naive.bvh").read_bytes()
    assert (folder / "repaired.bvh").read_bytes() == (demo[0] / "repaired.bvh").read_bytes()


def test_demo_without_matplotlib(tmp_path, capsys, monkeypatch):
    for name in ("matplotlib", "matplotlib.figure", "matplotlib.backends.backend_agg"):
        monkeypatch.setitem(sys.modules, name, None)
    assert main(["demo", "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert INSTALL_HINT in captured.err
    assert (tmp_path / "repaired.bvh").is_file()
    assert not (tmp_path / "demo.png").exists()


def test_demo_out_is_a_file(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    assert main(["demo", "--out", str(target)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("eulerfilter demo: error: ")
    assert str(target) in err
    assert target.read_text() == "not a folder"


@pytest.mark.slow
def test_every_command_the_demo_prints_runs_as_printed(tmp_path):
    """After ``make demo`` the venv is not on PATH: the printed commands must still work."""
    import os
    import shlex
    import subprocess

    program = os.path.join(os.path.dirname(sys.executable), "eulerfilter")
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}  # no venv on PATH
    done = subprocess.run([program, "demo"], cwd=tmp_path, env=env, capture_output=True,
                          text=True, check=False)
    assert done.returncode == 0, done.stderr
    commands = [line[2:] for line in done.stdout.splitlines() if line.startswith("$ ")]
    commands += [line[len("Next: "):] for line in done.stdout.splitlines()
                 if line.startswith("Next: ")]
    assert len(commands) == 4 and commands[-1].endswith("plot eulerfilter-demo/naive.bvh "
                                                        "--joint LeftArm")
    for command in commands:
        ran = subprocess.run(shlex.split(command), cwd=tmp_path, env=env, capture_output=True,
                             text=True, check=False)
        assert ran.returncode in (0, 1), (command, ran.stderr)  # check exits 1 on naive.bvh
        assert "Traceback" not in ran.stderr and "not found" not in ran.stderr
    assert (tmp_path / "naive-LeftArm.png").is_file()
