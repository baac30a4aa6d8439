"""``eulerfilter fix`` and ``eulerfilter check`` end to end (through ``cli.main``)."""

from __future__ import annotations

import io
import json
import os
import shutil
import stat
from pathlib import Path

import numpy as np
import pytest
from conftest import EXCERPT_DIR

from eulerfilter.bvh import JointSpec, format_bvh, read_bvh, repair
from eulerfilter.cli import main
from eulerfilter.commands.batch import Progress

SPEC = [JointSpec("Hips", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition",
                                            "Zrotation", "Yrotation", "Xrotation"))]
WRAPPED = format_bvh(SPEC, [[0, 0, 0, 170, 10, 0], [0, 0, 0, -175, 10, 0],
                            [0, 0, 0, -20, 170, -170]], 0.01, decimals=4)
CLEAN = format_bvh(SPEC, [[0, 0, 0, 10, 10, 0], [1, 2, 3, 12, 11, 1]], 0.01, decimals=4)
BROKEN = WRAPPED.replace("-175.0000 10.0000", "-175.0000")


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def files(tmp_path):
    (tmp_path / "in").mkdir()
    (tmp_path / "in" / "sub").mkdir()
    (tmp_path / "in" / "wrapped.bvh").write_text(WRAPPED)
    (tmp_path / "in" / "sub" / "clean.bvh").write_text(CLEAN)
    return tmp_path


def listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_fix_without_a_destination_is_a_usage_error(files, capsys):
    before = listing(files)
    code, out, err = run(capsys, "fix", files / "in" / "wrapped.bvh")
    assert code == 2
    assert "--in-place" in err and out == ""
    assert listing(files) == before


def test_fix_output_file_and_json_summary(files, capsys):
    target = files / "out.bvh"
    code, out, err = run(capsys, "fix", files / "in" / "wrapped.bvh", "-o", target, "--json")
    assert code == 0, err
    [summary] = json.loads(out)
    assert summary["needs_fix"] and (summary["wraps"], summary["flips"]) == (1, 1)
    assert summary["output"] == str(target)
    assert summary["channels_changed"] == 3 and summary["frames_changed"] == 2
    assert target.read_text().splitlines()[-2:] == ["0.0000 0.0000 0.0000 185.0000 10.0000 0.0000",
                                                    "0.0000 0.0000 0.0000 160.0000 10.0000 10.0000"]
    assert (files / "in" / "wrapped.bvh").read_text() == WRAPPED  # input untouched


def test_fix_table_lists_every_file(files, capsys):
    code, out, _ = run(capsys, "fix", files / "in", "--out-dir", files / "out")
    assert code == 0
    assert "wrapped.bvh" in out and "clean.bvh" in out and "worst step" in out
    assert (files / "out" / "sub" / "clean.bvh").read_text() == CLEAN
    assert read_bvh(files / "out" / "wrapped.bvh").values[1, 3] == 185.0


def test_fix_out_dir_inside_the_input_folder_is_not_reprocessed(files, capsys):
    for _ in range(2):
        assert run(capsys, "fix", files / "in", "--out-dir", files / "in" / "fixed")[0] == 0
    assert not (files / "in" / "fixed" / "fixed").exists()
    assert sorted(p.name for p in (files / "in" / "fixed").rglob("*.bvh")) == [
        "clean.bvh", "wrapped.bvh"]


def test_fix_empty_suffix_names_the_problem(files, capsys):
    code, _, err = run(capsys, "fix", files / "in" / "wrapped.bvh", "--suffix", "")
    assert code == 2 and "--suffix: expected a non-empty name part" in err


def test_fix_suffix_writes_beside_and_skips_earlier_outputs(files, capsys):
    assert run(capsys, "fix", files / "in", "--suffix", ".fixed")[0] == 0
    assert (files / "in" / "wrapped.fixed.bvh").exists()
    assert (files / "in" / "sub" / "clean.fixed.bvh").exists()
    code, out, _ = run(capsys, "fix", files / "in", "--suffix", ".fixed", "--json")
    assert code == 0
    assert sorted(Path(s["file"]).name for s in json.loads(out)) == ["clean.bvh", "wrapped.bvh"]
    assert not list((files / "in").rglob("*.fixed.fixed.bvh"))


def test_fix_in_place_then_check_passes(files, capsys):
    path = files / "in" / "wrapped.bvh"
    os.chmod(path, 0o640)
    assert run(capsys, "check", path)[0] == 1
    assert run(capsys, "fix", path, "--in-place")[0] == 0
    assert path.read_text() != WRAPPED
    assert stat.S_IMODE(path.stat().st_mode) == 0o640
    code, out, _ = run(capsys, "check", path)
    assert code == 0 and out.startswith(f"{path}: ok")
    assert listing(files / "in") == ["sub", "sub/clean.bvh", "wrapped.bvh"]  # no temp files


@pytest.mark.parametrize(
    "argv",
    [
        ["-o", "OUT", "IN", "IN2"],  # -o with two inputs
        ["-o", "IN"],  # output is the input
        ["--suffix", "", "IN"],
        ["--suffix", "a/b", "IN"],
        ["--jobs", "0", "--in-place", "IN"],
        ["--in-place", "--suffix", "x", "IN"],
    ],
)
def test_fix_usage_errors_exit_2_and_write_nothing(files, capsys, argv):
    names = {"IN": files / "in" / "wrapped.bvh", "IN2": files / "in" / "sub" / "clean.bvh",
             "OUT": files / "o.bvh"}
    before = listing(files)
    code, _, err = run(capsys, "fix", *[names.get(a, a) for a in argv])
    assert code == 2 and err
    assert listing(files) == before


def test_a_bad_file_is_reported_and_the_others_go_on(files, capsys):
    (files / "in" / "broken.bvh").write_text(BROKEN)
    code, out, err = run(capsys, "fix", files / "in", "--out-dir", files / "out")
    assert code == 1
    assert err.startswith(f"eulerfilter fix: error: {files / 'in' / 'broken.bvh'}:11: expected 6 values")
    assert err.count("\n") == 1  # once, on stderr
    assert listing(files / "out") == ["sub", "sub/clean.bvh", "wrapped.bvh"]
    [row] = [line for line in out.splitlines() if "broken.bvh" in line]
    assert row.split()[1:] == ["failed", "(see", "the", "error", "above)"]
    assert "expected 6" not in out


@pytest.mark.parametrize(
    "text",
    [BROKEN, WRAPPED.replace("Frame Time: 0.01\n", ""), WRAPPED.replace("Xrotation", "Qrotation"),
     WRAPPED.replace("-175.0000", "-17x.0000"), WRAPPED[: WRAPPED.rindex(" 10.0000")] + "\n"],
    ids=["too few values", "no frame time", "unknown channel", "non-number", "truncated"],
)
def test_malformed_input_leaves_no_output_behind(tmp_path, capsys, text):
    source = tmp_path / "bad.bvh"
    source.write_text(text)
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "out.bvh")
    assert code == 1
    assert err.startswith(f"eulerfilter fix: error: {source}:") and err.count("\n") == 1
    line = int(err.split(f"{source}:")[1].split(":")[0])
    assert 1 <= line <= text.count("\n") + 1
    assert listing(tmp_path) == ["bad.bvh"]


@pytest.mark.parametrize(("command", "expected"), [("check", 3), ("fix", 1)])
def test_missing_input_is_a_processing_failure(tmp_path, capsys, command, expected):
    extra = ["--out-dir", tmp_path / "out"] if command == "fix" else []
    code, _, err = run(capsys, command, tmp_path / "nope.bvh", *extra)
    assert code == expected
    assert err == f"eulerfilter {command}: error: {tmp_path / 'nope.bvh'}: No such file or directory\n"


def test_unwritable_destination_is_reported(files, capsys):
    blocker = files / "blocker"
    blocker.write_text("a file, not a folder")
    code, _, err = run(capsys, "fix", files / "in" / "wrapped.bvh", "-o", blocker / "x.bvh")
    assert code == 1 and "cannot write" in err


def test_check_json_matches_repair(files, capsys):
    code, out, _ = run(capsys, "check", files / "in", "--json")
    assert code == 1
    by_name = {Path(s["file"]).name: s for s in json.loads(out)}
    assert not by_name["clean.bvh"]["needs_fix"]
    result = repair(read_bvh(files / "in" / "wrapped.bvh"))
    wrapped = by_name["wrapped.bvh"]
    assert wrapped["joint_frames_changed"] == int(result.changed.any(axis=1).sum())
    assert wrapped["joint_details"][0]["wrap_frames"] == [1]
    assert wrapped["joint_details"][0]["flip_frames"] == [2]


def test_check_threshold_changes_real_jumps_only(files, capsys):
    path = files / "in" / "wrapped.bvh"
    low = json.loads(run(capsys, "check", path, "--json", "--threshold", "5")[1])[0]
    high = json.loads(run(capsys, "check", path, "--json", "--threshold", "90")[1])[0]
    assert len(low["real_jumps"]) > len(high["real_jumps"]) == 0
    assert low["joint_frames_changed"] == high["joint_frames_changed"]
    assert run(capsys, "check", path, "--threshold", "-3")[0] == 2


def test_check_clean_real_file_passes(capsys, real_bvh):
    code, out, _ = run(capsys, "check", real_bvh.path("cmu_crlf_02_01.bvh"))
    assert code == 0 and out.strip().endswith(": ok")


def test_check_text_report_on_a_real_file(capsys, real_bvh):
    code, out, _ = run(capsys, "check", real_bvh.path("cmu_iclone_005_07.bvh"))
    assert code == 1
    assert "NEEDS FIX" in out and "CC_Base_R_Hand" in out and "near gimbal lock" in out


def test_parallel_fix_of_the_real_files_matches_serial(tmp_path, capsys):
    names = ["cmu_crlf_05_06.bvh", "cmu_iclone_005_07.bvh", "cmu_crlf_02_01.bvh"]
    for name in names:
        shutil.copy(EXCERPT_DIR / name, tmp_path / name)
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    inputs = [tmp_path / n for n in names]
    assert run(capsys, "fix", *inputs, "--out-dir", serial, "--jobs", "1")[0] == 0
    code, out, _ = run(capsys, "fix", *inputs, "--out-dir", parallel, "--jobs", "2", "--json")
    assert code == 0
    for name in names:
        assert (serial / name).read_bytes() == (parallel / name).read_bytes()
    summaries = json.loads(out)
    assert [Path(s["file"]).name for s in summaries] == names  # input order kept
    assert (tmp_path / "cmu_crlf_02_01.bvh").read_bytes() == (parallel / names[2]).read_bytes()
    assert run(capsys, "check", parallel, "--jobs", "2")[0] == 0


def test_progress_bar_draws_on_a_terminal_only():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal, pipe = Terminal(), io.StringIO()
    for stream in (terminal, pipe):
        bar = Progress(3, stream)
        for name in "abc":
            bar.update(name)
        bar.close()
    assert "3/3 c" in terminal.getvalue() and terminal.getvalue().endswith("\n")
    assert pipe.getvalue() == ""
    single = Terminal()
    Progress(1, single).update("a")
    assert single.getvalue() == ""  # no bar for a single file


def test_python_dash_m_entry_point_runs_check(tmp_path):
    import subprocess
    import sys

    path = tmp_path / "w.bvh"
    path.write_text(WRAPPED)
    done = subprocess.run([sys.executable, "-m", "eulerfilter", "check", str(path)],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 1 and "NEEDS FIX" in done.stdout
    assert np.isfinite(read_bvh(path).values).all()


def test_rotation_value_out_of_range_is_a_file_error(tmp_path, capsys):
    (tmp_path / "in").mkdir()
    (tmp_path / "in" / "big.bvh").write_text(
        "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
        "MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n200000000 0 0\n")
    (tmp_path / "in" / "clean.bvh").write_text(CLEAN)
    code, _, err = run(capsys, "fix", tmp_path / "in", "--out-dir", tmp_path / "out")
    assert code == 1
    assert "big.bvh:11: rotation value 200000000.0 of joint 'A' in frame 1 is outside" in err
    assert (tmp_path / "out" / "clean.bvh").read_text() == CLEAN
    assert not (tmp_path / "out" / "big.bvh").exists()


@pytest.mark.parametrize(("order", "lock"), [("ZYX", 90.0), ("XZY", -90.0)])
def test_keys_at_exact_lock_pass_check_and_fix_changes_nothing(tmp_path, capsys, order, lock):
    # Issue 16: keyed ramps through a key at exactly gimbal lock (the outer angles moving in
    # opposite directions in the second joint) were reported as 180-degree flips, and fix
    # doubled the worst step.
    t = np.arange(-3, 4, dtype=float)
    ramp = np.stack([40 + 7.5 * t, lock + 10 * t, -20 + 7.5 * t], -1)
    against = np.stack([40 + 7.5 * t, lock - 10 * t, -20 - 7.5 * t], -1)
    channels = tuple(f"{axis}rotation" for axis in order)
    spec = [JointSpec("A", None, (0, 0, 0), channels), JointSpec("B", 0, (0, 1, 0), channels)]
    text = format_bvh(spec, np.hstack([ramp, against]), 1 / 24, decimals=4)
    path = tmp_path / "keys.bvh"
    path.write_text(text)
    code, out, _ = run(capsys, "check", path)
    assert code == 0, out
    code, _, _ = run(capsys, "fix", path, "-o", tmp_path / "fixed.bvh")
    assert code == 0
    assert (tmp_path / "fixed.bvh").read_text() == text
