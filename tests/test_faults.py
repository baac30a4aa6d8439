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


def test_sigterm_to_the_parent_stops_the_batch_and_its_workers(tmp_path):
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
    parent.send_signal(signal.SIGTERM)
    _, err = parent.communicate()
    assert parent.returncode == 143, err
    with pytest.raises(ProcessLookupError):
        os.kill(worker, 0)  # the worker was stopped and reaped
    assert "c.bvh" not in os.listdir(out) and leftovers(out) == []
    assert b"Traceback" not in err
