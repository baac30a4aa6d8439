"""The fault classes of issue 17: each class has tests that fail when its fault comes back.

1 a dead worker, 2 links in the destination, 3 owners, 4 float/half precision, 5 hard links,
6 unbounded inputs, 7 bad inputs that were internal errors, 8 value clips, 9 all or nothing
with --follow-references, 10 many globs, 11 long names; then the smaller points.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from eulerfilter.bvh import JointSpec, format_bvh, read_bvh
from eulerfilter.cli import main
from eulerfilter.commands import fix as fix_command

SPEC = [JointSpec("Hips", None, (0, 0, 0), ("Zrotation", "Yrotation", "Xrotation"))]
WRAPPED = format_bvh(SPEC, [[170, 10, 0], [-175, 10, 0]], 0.01, decimals=4)
CLEAN = format_bvh(SPEC, [[10, 10, 0], [12, 11, 1]], 0.01, decimals=4)
SRC = str(Path(__file__).resolve().parents[1] / "src")


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


def five_files(tmp_path) -> Path:
    folder = tmp_path / "in"
    folder.mkdir()
    for name in "abcde":
        (folder / f"{name}.bvh").write_text(WRAPPED)
    return folder


def leftovers(*folders) -> list[str]:
    """Temporary files of eulerfilter's writes, and its private folders of this test's run."""
    found = [str(p) for folder in folders if folder.exists() for p in folder.rglob("*")
             if p.name.endswith(".eftmp")]
    return found


# -- 1. a dead worker --------------------------------------------------------------------------

_real_fix_file = fix_command.fix_file


def _killed_on_c(task):
    """fix_file, except that the worker repairing c.bvh is killed as the OOM killer would."""
    if os.path.basename(task.source) == "c.bvh":
        from eulerfilter._atomic import private_folder

        folder = os.path.dirname(os.path.abspath(task.target))
        os.makedirs(folder, exist_ok=True)
        # What a write cut short leaves: a named temporary file and a private folder.
        Path(folder, f".ef.{os.getpid()}.0123abcd.eftmp").write_text("half")
        private_folder().__enter__()
        os.kill(os.getpid(), signal.SIGKILL)
    return _real_fix_file(task)


def test_a_killed_worker_fails_its_file_only_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    import tempfile

    monkeypatch.setattr(fix_command, "fix_file", _killed_on_c)
    before = set(os.listdir(tempfile.gettempdir()))
    folder, out = five_files(tmp_path), tmp_path / "out"
    code, stdout, err = run(capsys, "fix", folder, "--out-dir", out, "--jobs", "2", "--json")
    assert code == 1
    assert err == (f"eulerfilter fix: error: {folder / 'c.bvh'}: the worker process was killed "
                   "by SIGKILL (out of memory?) before it finished this file\n")
    assert sorted(os.listdir(out)) == ["a.bvh", "b.bvh", "d.bvh", "e.bvh"]
    assert [("error" in s) for s in json.loads(stdout)] == [False, False, True, False, False]
    assert leftovers(out) == []
    new = set(os.listdir(tempfile.gettempdir())) - before
    assert not [name for name in new if name.startswith("eulerfilter-")]


def test_check_reports_a_killed_worker_as_unchecked(tmp_path, capsys, monkeypatch):
    from eulerfilter.commands import check as check_command

    def killed(task):
        if task.source.endswith("b.bvh"):
            os.kill(os.getpid(), signal.SIGKILL)
        return real(task)

    real = check_command.check_file
    monkeypatch.setattr(check_command, "check_file", killed)
    code, _, err = run(capsys, "check", five_files(tmp_path), "--jobs", "3")
    assert code == 3 and err.count("killed by SIGKILL") == 1 and "b.bvh" in err


_HANG = """
import os, signal, sys
from pathlib import Path
sys.path.insert(0, {src!r})
from eulerfilter.commands import fix
real = fix.fix_file
def hang(task):
    if task.source.endswith("c.bvh"):
        from eulerfilter._atomic import atomic_output
        with atomic_output(os.path.join({out!r}, "c.bvh")) as file:
            file.write("half")
            Path({marker!r}).write_text(str(os.getpid()))
            signal.pause()  # until the parent's SIGTERM unwinds it
    return real(task)
fix.fix_file = hang
from eulerfilter.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "expected"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_to_the_parent_stops_the_batch_and_its_workers(tmp_path, signum, expected):
    folder, out, marker = five_files(tmp_path), tmp_path / "out", tmp_path / "hung"
    out.mkdir()
    script = tmp_path / "run.py"
    script.write_text(_HANG.format(src=SRC, out=str(out), marker=str(marker)))
    parent = subprocess.Popen([sys.executable, str(script), "fix", str(folder), "--out-dir",
                               str(out), "--jobs", "2", "--no-progress"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    while not marker.exists():  # the worker is inside the write of c.bvh
        assert parent.poll() is None, parent.communicate()
        time.sleep(0.05)
    worker = int(marker.read_text())
    parent.send_signal(signum)
    _, err = parent.communicate()
    assert parent.returncode == expected, err
    with pytest.raises(ProcessLookupError):
        os.kill(worker, 0)  # the worker was stopped and reaped
    assert "c.bvh" not in os.listdir(out) and leftovers(out) == []
    assert b"Traceback" not in err


# -- 2. a link in the output folder ------------------------------------------------------------

def _usd_text(values=(170.0, -175.0)) -> str:
    samples = ", ".join(f"{t}: {v}" for t, v in enumerate(values))
    return ('#usda 1.0\ndef Xform "Lid"\n{\n    float xformOp:rotateX.timeSamples = { '
            + samples + ' }\n    uniform token[] xformOpOrder = ["xformOp:rotateX"]\n}\n')


@pytest.mark.parametrize("kind", ["bvh", "usda"])
@pytest.mark.parametrize("way", ["-o", "--out-dir", "--suffix"])
def test_a_planted_link_at_the_destination_is_replaced_not_written_through(tmp_path, capsys,
                                                                           kind, way):
    source = tmp_path / f"walk.{kind}"
    source.write_text(WRAPPED if kind == "bvh" else _usd_text())
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("victim")
    if way == "-o":
        link, argv = out / f"walk.{kind}", ["-o", out / f"walk.{kind}"]
    elif way == "--out-dir":
        link, argv = out / f"walk.{kind}", ["--out-dir", out]
    else:
        link, argv = tmp_path / f"walk.fixed.{kind}", ["--suffix", ".fixed"]
    link.symlink_to(os.path.relpath(victim, link.parent))
    code, _, err = run(capsys, "fix", source, *argv)
    assert code == 0, err
    assert victim.read_text() == "victim"
    assert not link.is_symlink()
    assert ("Lid" if kind == "usda" else "HIERARCHY") in link.read_text()


@pytest.mark.slow
def test_demo_out_replaces_planted_links(tmp_path, capsys):
    out = tmp_path / "demo"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("victim")
    for name in ("naive.bvh", "repaired.bvh", "demo.png"):
        (out / name).symlink_to("../victim.txt")
    run(capsys, "demo", "--out", out)
    assert victim.read_text() == "victim"
    assert not any((out / name).is_symlink() for name in ("naive.bvh", "repaired.bvh"))


def test_a_folder_link_inside_out_dir_is_refused(tmp_path, capsys):
    folder = tmp_path / "in"
    (folder / "sub").mkdir(parents=True)
    (folder / "sub" / "walk.bvh").write_text(WRAPPED)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "sub").symlink_to(elsewhere)
    code, _, err = run(capsys, "fix", folder, "--out-dir", out)
    assert code == 2 and "outside" in err and os.listdir(elsewhere) == []


@pytest.mark.parametrize("kind", ["bvh", "usda"])
def test_in_place_writes_through_a_link_and_keeps_it(tmp_path, capsys, kind):
    real = tmp_path / f"real.{kind}"
    real.write_text(WRAPPED if kind == "bvh" else _usd_text())
    link = tmp_path / f"link.{kind}"
    link.symlink_to(real.name)
    code, _, err = run(capsys, "fix", link, "--in-place")
    assert code == 0, err
    assert link.is_symlink() and ("190" in real.read_text() or "185" in real.read_text())


# -- 3. owner and group; 5. hard links ---------------------------------------------------------

@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0,
                    reason="needs root to give a file to another user")
@pytest.mark.parametrize("kind", ["bvh", "usda"])
def test_in_place_keeps_the_owner_group_and_mode(tmp_path, capsys, kind):
    import pwd
    import stat

    nobody = pwd.getpwnam("nobody")
    path = tmp_path / f"walk.{kind}"
    path.write_text(WRAPPED if kind == "bvh" else _usd_text())
    os.chown(path, nobody.pw_uid, nobody.pw_gid)
    os.chmod(path, 0o640)
    code, _, err = run(capsys, "fix", path, "--in-place")
    assert code == 0 and err == ""
    status = path.stat()
    assert (status.st_uid, status.st_gid) == (nobody.pw_uid, nobody.pw_gid)
    assert stat.S_IMODE(status.st_mode) == 0o640


@pytest.mark.parametrize("kind", ["bvh", "usda"])
def test_an_owner_that_cannot_be_kept_is_a_warning_on_stderr(tmp_path, capsys, monkeypatch,
                                                             kind):
    path = tmp_path / f"walk.{kind}"
    path.write_text(WRAPPED if kind == "bvh" else _usd_text())

    def refuse(fd, uid, gid):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "fchown", refuse)
    monkeypatch.setattr(os, "geteuid", lambda: path.stat().st_uid + 1)
    code, _, err = run(capsys, "fix", path, "--in-place", "--jobs", "1")
    assert code == 0
    assert err.startswith(f"eulerfilter fix: warning: {path}: written, but this process may "
                          "not keep its owner")


@pytest.mark.parametrize("kind", ["bvh", "usda"])
def test_other_hard_links_are_a_warning_on_stderr(tmp_path, capsys, kind):
    path = tmp_path / f"walk.{kind}"
    path.write_text(WRAPPED if kind == "bvh" else _usd_text())
    os.link(path, tmp_path / f"other.{kind}")
    code, out, err = run(capsys, "fix", path, "--in-place", "--json")
    assert code == 0
    assert err == (f"eulerfilter fix: warning: {path}: has 1 other hard link(s), which keep "
                   "the old content: the name now points to a new file\n")
    assert json.loads(out)[0]["warnings"] == [err.split("warning: ", 1)[1].rstrip("\n")]


# -- 11. long names ----------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["bvh", "usda"])
@pytest.mark.parametrize("way", ["-o", "--in-place"])
def test_a_name_of_255_bytes_can_be_written(tmp_path, capsys, kind, way):
    long = tmp_path / ("n" * (255 - len(kind) - 1) + "." + kind)
    text = WRAPPED if kind == "bvh" else _usd_text()
    if way == "-o":
        source = tmp_path / f"walk.{kind}"
        source.write_text(text)
        argv = [source, "-o", long]
    else:
        long.write_text(text)
        argv = [long, "--in-place"]
    code, _, err = run(capsys, "fix", *argv)
    assert code == 0, err
    assert long.read_text() != text and not [p for p in os.listdir(tmp_path) if "eftmp" in p]


@pytest.mark.parametrize("kind", ["bvh", "usda"])
def test_a_failed_output_into_a_new_deep_path_leaves_no_folders(tmp_path, capsys, monkeypatch,
                                                                 kind):
    from eulerfilter import _atomic

    source = tmp_path / f"walk.{kind}"
    source.write_text(WRAPPED if kind == "bvh" else _usd_text())

    def full(self, file):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_atomic._Pending, "finish", full)
    target = tmp_path / "a" / "b" / "c" / f"out.{kind}"
    code, _, err = run(capsys, "fix", source, "-o", target)
    assert code == 1
    assert err == f"eulerfilter fix: error: {target}: cannot write: No space left on device\n"
    assert sorted(os.listdir(tmp_path)) == [source.name]


# -- 9. all or nothing with --follow-references ------------------------------------------------

def _asset(path: Path, prim: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_usd_text().replace('"Lid"', f'"{prim}"'))


def _shot(tmp_path) -> tuple[Path, Path, Path]:
    _asset(tmp_path / "open" / "a.usda", "A")
    _asset(tmp_path / "locked" / "b.usda", "B")
    shot = tmp_path / "shot.usda"
    shot.write_text(_usd_text().replace(
        'def Xform "Lid"\n{', 'def Xform "Lid" (\n    prepend references = [@./open/a.usda@</A>, '
        '@./locked/b.usda@</B>]\n)\n{'))
    return shot, tmp_path / "open" / "a.usda", tmp_path / "locked" / "b.usda"


def test_follow_references_writes_every_layer_or_none(tmp_path, capsys, monkeypatch):
    shot, writable, blocked = _shot(tmp_path)
    texts = {path: path.read_text() for path in (shot, writable, blocked)}
    assert run(capsys, "check", shot, "--follow-references")[0] == 1  # all three wrap
    real_access = os.access

    def access(path, mode, **kwargs):  # the user may not write b.usda (root included)
        if mode & os.W_OK and os.path.abspath(path) == str(blocked):
            return False
        return real_access(path, mode, **kwargs)

    monkeypatch.setattr(os, "access", access)
    code, _, err = run(capsys, "fix", shot, "--in-place", "--follow-references")
    assert code == 1
    assert err == (f"eulerfilter fix: error: {shot}: cannot write {blocked}: Permission denied; "
                   "no file was changed (the layers are written all or none)\n")
    assert {path: path.read_text() for path in texts} == texts
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".eftmp")]
    monkeypatch.setattr(os, "access", real_access)
    code, _, err = run(capsys, "fix", shot, "--in-place", "--follow-references")
    assert code == 0, err
    assert all(path.read_text() != text for path, text in texts.items())


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root may write into a read-only folder")
def test_follow_references_with_a_read_only_folder_changes_nothing(tmp_path, capsys):
    shot, writable, blocked = _shot(tmp_path)
    texts = {path: path.read_text() for path in (shot, writable, blocked)}
    os.chmod(blocked.parent, 0o555)
    try:
        code, _, err = run(capsys, "fix", shot, "--in-place", "--follow-references")
    finally:
        os.chmod(blocked.parent, 0o755)
    assert code == 1 and str(blocked) in err
    assert {path: path.read_text() for path in texts} == texts


# -- 8. value clips ----------------------------------------------------------------------------

CLIPPED_SHOT = """#usda 1.0
(
    startTimeCode = 0
    endTimeCode = 1
)
def Xform "Lid" (
    clips = {
        dictionary default = {
            asset[] assetPaths = [@./clip1.usda@]
            string primPath = "/Lid"
            double2[] active = [(0, 0)]
            double2[] times = [(0, 0), (1, 1)]
        }
    }
)
{
    uniform token[] xformOpOrder = ["xformOp:rotateX"]
}
"""


def test_value_clips_are_checked_and_repaired_without_usds_generated_manifest(tmp_path, capsys):
    (tmp_path / "clip1.usda").write_text(_usd_text())
    shot = tmp_path / "shot.usda"
    shot.write_text(CLIPPED_SHOT)
    code, out, err = run(capsys, "check", shot, "--follow-references", "--json")
    assert code == 1, err
    [summary] = json.loads(out)
    assert summary["layers"] == [str(shot), str(tmp_path / "clip1.usda")]
    code, _, err = run(capsys, "fix", shot, "--follow-references", "--in-place")
    assert code == 0, err
    assert run(capsys, "check", shot, "--follow-references")[0] == 0
    assert "185" in (tmp_path / "clip1.usda").read_text()


# -- 4. float and half ops keep their rotation ---------------------------------------------------

def _layer(type_name: str, op: str, samples) -> object:
    from pxr import Sdf

    values = ", ".join(f"{t}: {v}" for t, v in enumerate(samples))
    layer = Sdf.Layer.CreateAnonymous(".usda")
    layer.ImportFromString('#usda 1.0\ndef Xform "A"\n{\n    ' + type_name + f' xformOp:{op}'
                           '.timeSamples = { ' + values + ' }\n}\n')
    return layer


def _turn_error(before, after) -> float:
    import numpy as np

    delta = np.asarray(after, dtype=float) - np.asarray(before, dtype=float)
    return float(np.abs(delta - 360.0 * np.round(delta / 360.0)).max(initial=0.0))


PRECISION_CASES = [
    ("float", [99999992, 12.3]),
    ("float", [12.3, 99999992]),
    ("float", [-99999000, 170, -170, 99999000]),
    ("float", [3e7, -3e7 + 170.5, 0.1]),
    ("half", [65000, -65000, 100]),
    ("half", [65400, 65500, -65500, 100]),
    ("half", [-60000, 100.5, 60000, -0.3]),
    ("half", [30000, -30000.0, 45.7]),
]


@pytest.mark.parametrize(("type_name", "samples"), PRECISION_CASES)
def test_a_float_or_half_sample_never_turns_beyond_its_precision(type_name, samples):
    import numpy as np

    from eulerfilter.usd import repair_layer

    layer = _layer(type_name, "rotateX", samples)
    before = [layer.QueryTimeSample("/A.xformOp:rotateX", t) for t in range(len(samples))]
    dtype = np.float32 if type_name == "float" else np.float16
    with np.errstate(all="raise"):  # no raw NumPy warning either
        report = repair_layer(layer)
    after = [layer.QueryTimeSample("/A.xformOp:rotateX", t) for t in range(len(samples))]
    [op] = report.ops
    if after == before:
        exact = _layer("double", "rotateX", [repr(float(v)) for v in before])
        if repair_layer(exact).needs_fix:  # a repair was due: it was refused, and said so
            assert op.warnings and "left unchanged" in op.warnings[0]
    else:
        assert not op.warnings
        own = np.finfo(dtype).eps * np.exp2(np.floor(np.log2(np.maximum(np.abs(before), 360))))
        for b, a, tol in zip(before, after, own, strict=True):
            assert _turn_error([b], [a]) <= max(2 * tol, 1e-3), (b, a)


@pytest.mark.parametrize("type_name", ["float3", "half3"])
def test_a_three_axis_float_or_half_op_keeps_its_rotation(type_name):
    import numpy as np

    from eulerfilter.usd import repair_layer

    big = 99999000 if type_name == "float3" else 65000
    samples = [f"({big}, 10, 0)", f"({-big}, 10, 0)", "(12.3, 10, 0)"]
    layer = _layer(type_name, "rotateXYZ", samples)
    before = [tuple(layer.QueryTimeSample("/A.xformOp:rotateXYZ", t)) for t in range(3)]
    with np.errstate(all="raise"):
        [op] = repair_layer(layer).ops
    after = [tuple(layer.QueryTimeSample("/A.xformOp:rotateXYZ", t)) for t in range(3)]
    if after == before:  # refused, and said so
        assert "left unchanged" in op.warnings[0]
        return
    # Repaired: every sample keeps its rotation to its type's precision near its own value.
    dtype = np.float32 if type_name == "float3" else np.float16
    for b, a in zip(before, after, strict=True):
        own = np.finfo(dtype).eps * np.exp2(np.floor(np.log2(max(abs(b[0]), 360.0))))
        assert _turn_error([b[0]], [a[0]]) <= max(2 * own, 1e-3), (b, a)


def test_the_precision_warning_reaches_the_command_line(tmp_path, capsys):
    source = tmp_path / "lid.usda"
    source.write_text(_usd_text((99999992, 12.3)))
    code, out, err = run(capsys, "fix", source, "-o", tmp_path / "out.usda", "--json")
    assert code == 0
    assert err == (f"eulerfilter fix: warning: {source}: /Lid.xformOp:rotateX: left unchanged: "
                   "stored as float, the repair of time code 1 would turn its rotation by 3.7 "
                   "degrees (1 of 2 samples cannot be held); store it as double to repair it\n")
    assert json.loads(out)[0]["warnings"] and json.loads(out)[0]["frames_changed"] == 0
    code, _, err = run(capsys, "check", source)
    assert code == 0 and "left unchanged" in err


@pytest.mark.slow
@pytest.mark.parametrize("type_name", ["float", "half"])
def test_any_float_or_half_samples_keep_their_rotation(type_name):
    from hypothesis import given, settings
    from hypothesis import strategies as st

    limit = 1e8 if type_name == "float" else 65504
    width = 32 if type_name == "float" else 16
    values = st.lists(st.floats(-limit, limit, width=width), min_size=2, max_size=6)

    @settings(max_examples=150, deadline=None, derandomize=True)
    @given(values)
    def check(samples):
        test_a_float_or_half_sample_never_turns_beyond_its_precision(
            type_name, [repr(float(v)) for v in samples])

    check()


# -- 6. unbounded inputs -----------------------------------------------------------------------

@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe.bvh"
    os.mkfifo(path)
    return path


def _in_a_child(argv, tmp_path):
    """Run the command line in a child process, so that a fault that blocks cannot block us."""
    return subprocess.run([sys.executable, "-m", "eulerfilter", *map(str, argv)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path,
                          env=dict(os.environ, PYTHONPATH=SRC))


@pytest.mark.slow
@pytest.mark.parametrize("where", ["input", "limits", "usd reference", "usd clip", "csv",
                                   "no extension"])
def test_a_fifo_or_device_is_refused_before_it_is_opened(tmp_path, fifo, where):
    walk = tmp_path / "walk.bvh"
    walk.write_text(WRAPPED)
    if where == "input":
        argv, expected = ["check", fifo, walk, "--jobs", "2"], 3
    elif where == "limits":
        argv, expected = ["check", walk, "--limits", fifo], 2
    elif where == "csv":
        csv = tmp_path / "pipe.csv"
        os.mkfifo(csv)
        argv, expected = ["convert", csv, tmp_path / "out.csv", "--from", "quat", "--to",
                          "euler:ZXY"], 1
    elif where == "usd clip":
        shot = tmp_path / "shot.usda"
        os.mkfifo(tmp_path / "pipe.usda")
        shot.write_text(CLIPPED_SHOT.replace("@./clip1.usda@", "@./pipe.usda@"))
        argv, expected = ["check", shot, "--follow-references"], 3
    elif where == "no extension":
        other = tmp_path / "pipe.motion"
        os.mkfifo(other)
        argv, expected = ["check", other], 3
    else:
        shot = tmp_path / "shot.usda"
        os.mkfifo(tmp_path / "pipe.usda")
        shot.write_text('#usda 1.0\ndef Xform "A" (\n    prepend references = @./pipe.usda@\n'
                        ')\n{\n}\n')
        argv, expected = ["check", shot, "--follow-references"], 3
    done = _in_a_child(argv, tmp_path)  # (a child blocked on the FIFO would time out here)
    assert done.returncode == expected, done.stderr
    assert "FIFO (named pipe), not a regular file" in done.stderr
    assert "Traceback" not in done.stderr and "internal error" not in done.stderr


@pytest.mark.slow
@pytest.mark.parametrize("argv", [["check", "/dev/zero"], ["check", "walk.bvh", "--limits",
                                                                     "/dev/zero"]])
def test_dev_zero_is_refused_not_read(tmp_path, argv):
    (tmp_path / "walk.bvh").write_text(WRAPPED)
    done = _in_a_child(argv, tmp_path)
    assert done.returncode == (3 if len(argv) == 2 else 2)
    assert "/dev/zero: " in done.stderr and "a device, not a regular file" in done.stderr


def test_a_file_larger_than_its_kind_may_hold_is_refused_from_its_size(tmp_path, capsys):
    from eulerfilter import _inputs

    limits = tmp_path / "limits.toml"
    with open(limits, "wb") as file:  # sparse: nothing is written, the size says it all
        file.truncate(_inputs.MAX_LIMITS_BYTES + 1)
    motion = tmp_path / "huge.bvh"
    with open(motion, "wb") as file:
        file.truncate(_inputs.MAX_MOTION_BYTES + 1)
    walk = tmp_path / "walk.bvh"
    walk.write_text(WRAPPED)
    code, _, err = run(capsys, "check", walk, "--limits", limits)
    assert code == 2 and "too large" in err
    code, _, err = run(capsys, "check", motion)
    assert code == 3 and f"{motion}: too large (1,073,741,825 bytes" in err


# -- 7. inputs that are only bad: their one-line message, not "internal error" -------------------

BAD_INPUTS = {
    "latin1.usda": b'#usda 1.0\n(\n    doc = "caf\xe9"\n)\ndef Xform "A"\n{\n}\n',
    "empty.usda": (b'#usda 1.0\ndef Xform "A"\n{\n    float3 xformOp:rotateXYZ.timeSamples = '
                   b'{ }\n}\n'),
    "halfover.usda": (b'#usda 1.0\ndef Xform "A"\n{\n    half xformOp:rotateX.timeSamples = '
                      b'{ 0: 65400, 1: 65500, 2: -65500, 3: 100 }\n}\n'),
}


def _corrupt_crate(tmp_path, seed: int) -> Path:
    """A crate file with a few bytes changed (seeded, so always the same)."""
    import random

    from pxr import Sdf

    layer = Sdf.Layer.CreateAnonymous(".usda")
    layer.ImportFromString(_usd_text((170.0, -175.0, -160.0, 150.0)))
    good = tmp_path / "good.usdc"
    layer.Export(str(good))
    mutated = bytearray(good.read_bytes())
    rng = random.Random(seed)
    for _ in range(rng.randint(1, 4)):
        mutated[rng.randrange(len(mutated))] = rng.randrange(256)
    path = tmp_path / "corrupt.usdc"
    path.write_bytes(bytes(mutated))
    return path


@pytest.mark.parametrize("name", sorted(BAD_INPUTS))
@pytest.mark.parametrize("command", ["check", "fix"])
def test_a_bad_usd_file_gets_its_message_not_an_internal_error(tmp_path, capsys, name, command):
    import warnings

    path = tmp_path / name
    path.write_bytes(BAD_INPUTS[name])
    argv = [path] if command == "check" else [path, "-o", tmp_path / f"out-{name}"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no raw NumPy RuntimeWarning either
        code, _, err = run(capsys, command, *argv)
    assert "internal error" not in err and "Warning" not in err, err
    if name == "latin1.usda":
        assert code == (3 if command == "check" else 1)
        assert err.endswith(f"{path}: not a USD layer USD can read: the file holds text that is "
                            "not UTF-8\n")
    else:
        assert code == 0, err


@pytest.mark.parametrize("seed", range(39))  # (seed 39: USD itself takes 18 s)
@pytest.mark.parametrize("follow", [[], ["--follow-references"]])
def test_corrupt_crate_files_are_reported_never_internal_errors(tmp_path, capsys, seed, follow):
    code, _, err = run(capsys, "check", _corrupt_crate(tmp_path, seed), *follow)
    assert "internal error" not in err, err
    assert code in (0, 1, 3)


@pytest.mark.parametrize("text", ["x = " + "[" * 5000 + "]" * 5000,
                                  "x = " + "{a = " * 5000 + "1" + "}" * 5000,
                                  "[" + "a." * 5000 + "b]\nX = [0, 1]"])
def test_a_limits_file_nested_too_deeply_is_a_usage_error(tmp_path, capsys, text):
    walk = tmp_path / "walk.bvh"
    walk.write_text(WRAPPED)
    limits = tmp_path / "deep.toml"
    limits.write_text(text)
    code, _, err = run(capsys, "check", walk, "--limits", limits)
    assert code == 2, err
    assert err.startswith(f"eulerfilter check: error: {limits}: ") and "internal" not in err


@pytest.mark.slow
@pytest.mark.parametrize("command", ["check", "fix"])
def test_a_closed_stdout_is_said_not_an_internal_error(tmp_path, command):
    walk = tmp_path / "walk.bvh"
    walk.write_text(WRAPPED)
    argv = [sys.executable, "-m", "eulerfilter", command, str(walk)]
    if command == "fix":
        argv += ["-o", str(tmp_path / "out.bvh")]
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          env=dict(os.environ, PYTHONPATH=SRC), timeout=120,
                          preexec_fn=lambda: os.close(1))
    assert done.stderr == (f"eulerfilter {command}: error: cannot write the output: standard "
                           "output is closed\n")
    assert done.returncode == (3 if command == "check" else 1)
    if command == "fix":
        assert read_bvh(tmp_path / "out.bvh").frame_count == 2


# -- 10. a limits file with many globs --------------------------------------------------------

@pytest.mark.slow
def test_fifty_thousand_globs_are_each_compiled_once(tmp_path, capsys, monkeypatch):
    import fnmatch
    import re

    compiled = []
    real_compile = re.compile
    monkeypatch.setattr(fnmatch, "fnmatchcase", None)  # the per-call path is gone
    monkeypatch.setattr(re, "compile", lambda *a, **k: compiled.append(a) or real_compile(*a, **k))
    limits = tmp_path / "limits.toml"
    limits.write_text("".join(f'["*Joint{i}?x*"]\nX = [-10, 10]\n' for i in range(50_000))
                      + '["H*s"]\nZ = [100, 300]\n')
    walk = tmp_path / "walk.bvh"
    walk.write_text(WRAPPED)
    code, out, err = run(capsys, "check", walk, "--limits", limits, "--json")
    assert code == 1, err
    globs = [a for a in compiled if a and isinstance(a[0], str) and "Joint" in a[0]]
    assert len(globs) == 50_000  # once each, not once per joint


@pytest.mark.slow
def test_the_glob_matcher_is_fnmatchcase():
    import fnmatch

    from hypothesis import given, settings
    from hypothesis import strategies as st

    from eulerfilter.commands.limits import glob_matcher

    text = st.text(alphabet="ab*?[]!x", max_size=8)

    @settings(max_examples=400, deadline=None, derandomize=True)
    @given(text, st.text(alphabet="ab*?[]!x", max_size=10))
    def check(pattern, name):
        if any(c in pattern for c in "*?["):
            assert glob_matcher(pattern)(name) == fnmatch.fnmatchcase(name, pattern)

    check()


# -- the smaller points ------------------------------------------------------------------------

def test_a_full_disk_names_the_destination_of_a_usd_output(tmp_path, capsys, monkeypatch):
    from eulerfilter import _atomic

    source = tmp_path / "scene.usda"
    source.write_text(_usd_text())

    def full(self, file):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_atomic._Pending, "finish", full)
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "o.usdc")
    assert code == 1
    assert err == (f"eulerfilter fix: error: {tmp_path / 'o.usdc'}: cannot write: No space left "
                   "on device\n")


@pytest.mark.parametrize("command", ["check", "fix"])
def test_a_folder_without_motion_files_in_a_batch_is_said(tmp_path, capsys, command):
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "notes.txt").write_text("no motion here")
    walk = tmp_path / "walk.bvh"
    walk.write_text(WRAPPED)
    extra = ["--out-dir", tmp_path / "out"] if command == "fix" else []
    code, _, err = run(capsys, command, empty, walk, *extra)
    assert code in (0, 1)
    assert err == (f"eulerfilter {command}: warning: {empty}: no .bvh, .usd/.usda/.usdc or "
                   ".gltf/.glb files in this folder\n")


@pytest.mark.parametrize("argv", [["fix", "walk.bvh", "-o", "-"], ["fix", "-", "-o", "x.bvh"],
                                  ["check", "-"]])
def test_a_dash_is_refused_not_taken_for_a_file_name(tmp_path, capsys, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "walk.bvh").write_text(WRAPPED)
    code, _, err = run(capsys, *argv)
    assert code == 2 and "'-' (standard" in err and "not supported" in err
    assert sorted(os.listdir(tmp_path)) == ["walk.bvh"]


@pytest.mark.parametrize("text", ["\u0661\u0660:20", "1_0:20", "-10:2_0", "\uff11:5", "0x10:20"])
def test_range_takes_what_the_csv_reader_takes(tmp_path, capsys, text):
    walk = tmp_path / "walk.bvh"
    walk.write_text(WRAPPED)
    code, _, err = run(capsys, "check", walk, "--range", text)
    assert code == 2 and "--range" in err


def test_sigterm_while_a_module_loads_is_not_swallowed():
    from eulerfilter.commands.batch import Terminated, sigterm_deferred

    previous = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Terminated):
        with sigterm_deferred():
            try:  # what a loader that catches everything would do
                os.kill(os.getpid(), signal.SIGTERM)
                signal.pthread_sigmask(signal.SIG_BLOCK, [])  # a point where handlers run
            except BaseException:  # noqa: BLE001
                pass
    assert signal.getsignal(signal.SIGTERM) == previous


_LOADING = """
import os, signal, sys
sys.path.insert(0, {src!r})
import builtins
real_import = builtins.__import__
def swallowing_import(name, *args, **kwargs):
    if name == "pxr" or name.startswith("pxr."):
        try:
            os.kill(os.getpid(), signal.SIGTERM)  # arrives while pxr loads
            return real_import(name, *args, **kwargs)
        except BaseException:  # as a loader that swallows exceptions would
            return real_import(name, *args, **kwargs)
    return real_import(name, *args, **kwargs)
builtins.__import__ = swallowing_import
from eulerfilter.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_sigterm_while_pxr_loads_stops_the_repair(tmp_path):
    source = tmp_path / "lid.usda"
    source.write_text(_usd_text())
    script = tmp_path / "run.py"
    script.write_text(_LOADING.format(src=SRC))
    done = subprocess.run([sys.executable, str(script), "fix", str(source), "-o",
                           str(tmp_path / "out.usda")], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 143, done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "out.usda").exists()


# -- fuzz targets with a bounded number of inputs ------------------------------------------------

def _mutations(seed_text: bytes):
    from hypothesis import strategies as st

    @st.composite
    def mutated(draw):
        data = bytearray(seed_text)
        for _ in range(draw(st.integers(1, 6))):
            where = draw(st.integers(0, max(len(data) - 1, 0)))
            how = draw(st.sampled_from(["replace", "insert", "delete", "duplicate"]))
            byte = draw(st.sampled_from(list(b"{}[]()<>@\"'=:;,.-+0123456789eE \n\t\xe9\x00#")
                                        + [draw(st.integers(0, 255))]))
            if how == "replace" and data:
                data[where] = byte
            elif how == "insert":
                data.insert(where, byte)
            elif how == "delete" and data:
                del data[where]
            else:
                data[where:where] = data[where:where + draw(st.integers(1, 40))]
        return bytes(data)

    return mutated()


USDA_SEED = (b'#usda 1.0\n(\n    doc = "shot"\n    startTimeCode = 0\n)\n'
             b'def Xform "Rig"\n{\n    float3 xformOp:rotateZXY.timeSamples = { 0: (170, 10, 0), '
             b'1: (-175, 10, 0), 2: (-160, 12, 1) }\n'
             b'    half xformOp:rotateX:lid.timeSamples = { 0: 170, 1: -175 }\n'
             b'    uniform token[] xformOpOrder = ["xformOp:rotateZXY", "xformOp:rotateX:lid"]\n'
             b'    def SkelAnimation "Anim"\n    {\n        quatf[] rotations.timeSamples = '
             b'{ 0: [(1, 0, 0, 0)], 1: [(-1, 0, 0, 0)] }\n    }\n}\n')
TOML_SEED = (b'["*UpLeg"]\nXrotation = [-120, 45]\n\n[Knee]\nX = [-10, 170]\nZ = ["-inf", 10]\n'
             b'\n["Spine[12]"]\nY = [-30, 30.5]\n')


@pytest.mark.slow
def test_fuzz_usda_never_an_internal_error(tmp_path):
    from hypothesis import HealthCheck, given, settings

    from eulerfilter.commands.files import FileTask, check_file, fix_file

    path, out = tmp_path / "fuzz.usda", tmp_path / "out.usda"

    @settings(max_examples=120, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(_mutations(USDA_SEED))
    def check(data):
        path.write_bytes(data)
        for result in (check_file(FileTask(str(path))),
                       fix_file(FileTask(str(path), str(out)))):
            assert not getattr(result, "internal", False), result.message
        assert path.read_bytes() == data  # the input is never changed

    check()


@pytest.mark.slow
def test_fuzz_limits_toml_is_a_limits_file_error_or_limits(tmp_path):
    from hypothesis import HealthCheck, given, settings

    from eulerfilter.commands.limits import Limits, LimitsFileError, read_limits

    path = tmp_path / "limits.toml"
    motion = read_bvh_text(WRAPPED)

    @settings(max_examples=300, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(_mutations(TOML_SEED))
    def check(data):
        path.write_bytes(data)
        try:
            limits = read_limits(str(path))
        except LimitsFileError as error:
            assert str(error).startswith(f"{path}: ")
            return
        assert isinstance(limits, Limits)
        limits.for_joints(motion.joints)  # usable as it is

    check()


def read_bvh_text(text: str):
    from eulerfilter.bvh import parse_bvh

    return parse_bvh(text)


@pytest.mark.parametrize("command", ["convert", "plot"])
def test_convert_and_plot_replace_a_planted_link(tmp_path, capsys, command):
    if command == "plot":
        pytest.importorskip("matplotlib")
    victim = tmp_path / "victim.txt"
    victim.write_text("victim")
    out = tmp_path / "out"
    out.mkdir()
    if command == "convert":
        source = tmp_path / "poses.csv"
        source.write_text("time,qx,qy,qz,qw\n0.0,0,0,0,1\n0.1,0,0,1,0\n")
        link = out / "curves.csv"
        argv = ["convert", source, link, "--from", "quat", "--to", "euler:ZXY", "--degrees"]
    else:
        source = tmp_path / "walk.bvh"
        source.write_text(WRAPPED)
        link = out / "walk.png"
        argv = ["plot", source, "--joint", "Hips", "-o", link]
    link.symlink_to("../victim.txt")
    code, _, err = run(capsys, *argv)
    assert code == 0, err
    assert victim.read_text() == "victim" and not link.is_symlink()


@pytest.mark.slow
def test_a_failed_picture_into_a_new_deep_path_leaves_no_folders(tmp_path, capsys, monkeypatch):
    pytest.importorskip("matplotlib")
    from eulerfilter import _atomic

    source = tmp_path / "walk.bvh"
    source.write_text(WRAPPED)

    def full(self, file):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_atomic._Pending, "finish", full)
    code, _, err = run(capsys, "plot", source, "--joint", "Hips", "-o",
                       tmp_path / "a" / "b" / "walk.png")
    assert code == 1 and "No space left on device" in err
    assert sorted(os.listdir(tmp_path)) == ["walk.bvh"]
