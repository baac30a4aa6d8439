"""``fix``, ``check`` and ``plot`` against hostile input: one line per failed file, the batch goes
on, no traceback; names that are not UTF-8; links; closed pipes; misleading messages."""

from __future__ import annotations

import json
import os
import re
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import EXCERPT_DIR
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eulerfilter.bvh import JointSpec, format_bvh, read_bvh
from eulerfilter.cli import main
from eulerfilter.commands import files as file_jobs
from eulerfilter.commands.batch import run_batch

SPEC = [JointSpec("Hips", None, (0, 0, 0), ("Zrotation", "Yrotation", "Xrotation"))]
WRAPPED = format_bvh(SPEC, [[170, 10, 0], [-175, 10, 0]], 0.01, decimals=4)
CLEAN = format_bvh(SPEC, [[10, 10, 0], [12, 11, 1]], 0.01, decimals=4)
# A joint named with Latin-1 bytes (\xc9paule), which is not UTF-8; it wraps in frame 1.
LATIN1 = (b"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n"
          b" JOINT \xc9paule\n {\n  OFFSET 0 1 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n"
          b"  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n"
          b"MOTION\nFrames: 2\nFrame Time: 0.01\n0 0 0 170 0 0\n0 0 0 -170 0 0\n")

HOSTILE = {
    "empty": b"",
    "text": b"just some notes\n",
    "binary": bytes(range(256)) * 4,
    "truncated": WRAPPED.encode()[: WRAPPED.rindex("\n-175") + 8],  # ends inside a frame
    "too few values": WRAPPED.replace("-175.0000 10.0000", "-175.0000").encode(),
    "unknown channel": WRAPPED.replace("Xrotation", "Qrotation").encode(),
    "out of range": WRAPPED.replace("-175.0000", "200000000").encode(),
}


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


def batch_folder(tmp_path, bad: bytes) -> Path:
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "a_wrapped.bvh").write_text(WRAPPED)
    (folder / "b_bad.bvh").write_bytes(bad)
    (folder / "c_clean.bvh").write_text(CLEAN)
    return folder


def error_lines(err: str, command: str) -> list[str]:
    lines = err.splitlines()
    assert all(line.startswith(f"eulerfilter {command}: error: ") for line in lines), err
    return lines


@pytest.mark.slow
@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("kind", sorted(HOSTILE))
def test_fix_reports_a_hostile_file_once_and_goes_on(tmp_path, capsys, kind, jobs):
    folder = batch_folder(tmp_path, HOSTILE[kind])
    code, out, err = run(capsys, "fix", folder, "--out-dir", tmp_path / "out", "--jobs", jobs)
    assert code == 1
    [line] = error_lines(err, "fix")
    assert f"{folder / 'b_bad.bvh'}:" in line and "Traceback" not in err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a_wrapped.bvh", "c_clean.bvh"]
    assert [row.split()[0] for row in out.splitlines()[2:]] == [
        str(folder / n) for n in ("a_wrapped.bvh", "b_bad.bvh", "c_clean.bvh")]


@pytest.mark.parametrize("kind", sorted(HOSTILE))
def test_check_cannot_check_exits_3_and_reports_the_rest(tmp_path, capsys, kind):
    folder = batch_folder(tmp_path, HOSTILE[kind])
    code, out, err = run(capsys, "check", folder)
    assert code == 3
    [line] = error_lines(err, "check")
    assert f"{folder / 'b_bad.bvh'}:" in line
    assert out.splitlines()[0].startswith(f"{folder / 'a_wrapped.bvh'}: NEEDS FIX")
    assert out.splitlines()[-1] == f"{folder / 'c_clean.bvh'}: ok"


def test_check_exit_codes_tell_needs_fix_from_not_checked(tmp_path, capsys):
    (tmp_path / "w.bvh").write_text(WRAPPED)
    (tmp_path / "c.bvh").write_text(CLEAN)
    assert run(capsys, "check", tmp_path / "c.bvh")[0] == 0
    assert run(capsys, "check", tmp_path / "w.bvh", tmp_path / "c.bvh")[0] == 1
    assert run(capsys, "check", tmp_path / "w.bvh", tmp_path / "gone.bvh")[0] == 3


def test_an_internal_error_says_so_and_the_batch_goes_on(tmp_path, capsys, monkeypatch):
    real_repair = file_jobs.repair

    def repair(motion, **options):
        if "b_bad" in motion.source:
            raise ZeroDivisionError("division by zero")
        return real_repair(motion, **options)

    monkeypatch.setattr(file_jobs, "repair", repair)
    folder = batch_folder(tmp_path, CLEAN.encode())
    code, _, err = run(capsys, "check", folder, "--json")
    assert code == 3
    assert err == (f"eulerfilter check: error: {folder / 'b_bad.bvh'}: internal error: "
                   "ZeroDivisionError: division by zero (please report it)\n")
    code, out, err = run(capsys, "fix", folder, "--out-dir", tmp_path / "out", "--json")
    assert code == 1 and err.count("internal error") == 1
    summaries = json.loads(out)
    assert [("error" in s) for s in summaries] == [False, True, False]


def _dies_on_odd(number: int) -> int:
    if number % 2:
        os._exit(7)  # a worker process that dies (out of memory, killed...)
    return number


def test_a_worker_that_dies_becomes_failures_not_a_crash():
    results = run_batch(_dies_on_odd, [0, 1, 2, 3], jobs=2,
                        failure=lambda task, error: f"failed {task}: {type(error).__name__}")
    assert results == [0, "failed 1: WorkerDied", 2, "failed 3: WorkerDied"]


# -- names that are not UTF-8 -----------------------------------------------------------------

def test_check_prints_undecodable_names_escaped_on_a_strict_utf8_stdout(tmp_path):
    path = os.path.join(os.fsencode(tmp_path), b"\xe9t\xe9.bvh")  # a file name not in UTF-8
    with open(path, "wb") as file:
        file.write(LATIN1)
    env = dict(os.environ, PYTHONIOENCODING="utf-8:strict")
    done = subprocess.run([sys.executable, "-m", "eulerfilter", "check", tmp_path],
                          capture_output=True, env=env, check=False)
    assert done.returncode == 1 and done.stderr == b""
    assert done.stdout.startswith(os.fsencode(tmp_path) + b"/\\xe9t\\xe9.bvh: NEEDS FIX")
    assert b"  wraps      \\xc9paule (ZYX): frames 1" in done.stdout


def test_fix_keeps_the_name_bytes_and_json_shows_them_escaped(tmp_path, capsys):
    path = tmp_path / "latin1.bvh"
    path.write_bytes(LATIN1)
    code, out, _ = run(capsys, "fix", path, "-o", tmp_path / "out.bvh", "--json")
    assert code == 0
    assert json.loads(out)[0]["joint_details"][0]["name"] == "\\xc9paule"
    fixed = (tmp_path / "out.bvh").read_bytes()
    assert fixed.replace(b"190", b"-170") == LATIN1  # only the value changed


@pytest.mark.slow
@pytest.mark.parametrize("asked", ["\\xc9paule", b"\xc9paule".decode("utf-8", "surrogateescape")],
                         ids=["escaped", "raw bytes"])
def test_plot_finds_and_draws_an_undecodable_name(tmp_path, capsys, asked):
    path = tmp_path / "latin1.bvh"
    path.write_bytes(LATIN1)
    code, out, err = run(capsys, "plot", path, "--joint", asked, "-o", tmp_path / "p.svg")
    assert code == 0, err
    assert out.startswith(f"wrote {tmp_path / 'p.svg'}: \\xc9paule (ZYX), 1 of 2 frames changed")
    assert "\\xc9paule" in (tmp_path / "p.svg").read_text()


# -- links, modes, paths ----------------------------------------------------------------------

def test_fix_in_place_through_a_symlink_repairs_the_target_and_keeps_the_link(tmp_path, capsys):
    target = tmp_path / "data" / "walk.bvh"
    target.parent.mkdir()
    target.write_text(WRAPPED)
    os.chmod(target, 0o640)
    link = tmp_path / "link.bvh"
    link.symlink_to(target)
    assert run(capsys, "fix", link, "--in-place")[0] == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert read_bvh(target).values[1, 0] == 185.0
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert sorted(os.listdir(target.parent)) == ["walk.bvh"]
    assert run(capsys, "check", link)[0] == 0


def test_fix_in_place_refuses_a_file_the_user_cannot_write(tmp_path, capsys, monkeypatch):
    path = tmp_path / "walk.bvh"
    path.write_text(WRAPPED)
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: (
        False if mode == os.W_OK and str(p) == str(path) else real_access(p, mode, **kw)))
    code, _, err = run(capsys, "fix", path, "--in-place")
    assert code == 1
    assert err == f"eulerfilter fix: error: {path}: cannot write: Permission denied\n"
    assert path.read_text() == WRAPPED and os.listdir(tmp_path) == ["walk.bvh"]


@pytest.mark.parametrize("how", ["dot-dot", "symlink", "hard link"])
def test_output_that_is_the_input_by_another_name_is_refused(tmp_path, capsys, how):
    (tmp_path / "sub").mkdir()
    source = tmp_path / "walk.bvh"
    source.write_text(WRAPPED)
    other = tmp_path / "other.bvh"
    if how == "dot-dot":
        other = tmp_path / "sub" / ".." / "walk.bvh"
    elif how == "symlink":
        other.symlink_to(source)
    else:
        os.link(source, other)
    code, _, err = run(capsys, "fix", source, "-o", other)
    assert code == 2 and f"the output is the input; instead of -o {other}, " in err
    assert "overwrite the input (--in-place)" in err
    assert source.read_text() == WRAPPED


# -- closed pipes -----------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("argv", [["check", "-v"], ["fix", "--json", "--suffix", ".fixed"]],
                         ids=["check -v", "fix --json"])
def test_a_closed_pipe_ends_quietly(tmp_path, argv):
    for i in range(3):
        (tmp_path / f"w{i}.bvh").write_text(WRAPPED)
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader (think `| head -1`) is gone before anything is written
    try:
        done = subprocess.run([sys.executable, "-m", "eulerfilter", *argv, str(tmp_path)],
                              stdout=write_end, stderr=subprocess.PIPE, check=False)
    finally:
        os.close(write_end)
    assert done.stderr == b""
    assert done.returncode == 141


# -- misleading messages ----------------------------------------------------------------------

@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["fix", "IN", "--out-dir", "IN"], "--out-dir IN holds the input folder IN"),
        (["fix", "IN", "--out-dir", "FILE"], "--out-dir: FILE is a file, expected a folder"),
        (["fix", "WALK", "-o", "OUT/"], "-o/--output: OUT/ is a folder; use --out-dir OUT/"),
        (["fix", "WALK", "-o", "IN"], "-o/--output: IN is a folder that holds the input "
         "(--out-dir refuses it too); instead of -o IN, name a new file (-o IN/walk_fixed.bvh), "
         "write beside the input (--suffix _fixed) or overwrite the input (--in-place)"),
        (["check", "WALK", "--lock-margin", "100"],
         "argument --lock-margin: expected degrees above 0 and below 90, got '100'"),
        (["fix", "WALK", "--in-place", "--lock-margin", "0"],
         "argument --lock-margin: expected degrees above 0 and below 90, got '0'"),
        (["check", "WALK", "WALK", "--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_misleading_cases_get_a_message_that_says_what_is_wrong(tmp_path, capsys, argv, message):
    names = {"IN": tmp_path / "in", "FILE": tmp_path / "in" / "walk.bvh",
             "WALK": tmp_path / "in" / "walk.bvh", "OUT/": f"{tmp_path / 'out'}/"}
    (tmp_path / "in").mkdir()
    (tmp_path / "in" / "walk.bvh").write_text(WRAPPED)
    before = sorted(tmp_path.rglob("*"))
    code, out, err = run(capsys, *[names.get(a, a) for a in argv])
    for name, path in names.items():
        message = message.replace(name, str(path))
    assert code == 2 and out == ""
    assert f"eulerfilter {argv[0]}: error: {message}" in err
    assert sorted(tmp_path.rglob("*")) == before


@pytest.mark.parametrize(
    "argv",
    [["in/walk.bvh", "-o", "in"], ["in/walk.bvh", "-o", "in/"], ["in/walk.bvh", "-o", "in/."],
     ["in/walk.bvh", "--out-dir", "in"], ["in/walk.bvh", "-o", "in/walk.bvh"],
     ["in/walk.bvh", "-o", "link.bvh"], ["in", "-o", "in/"], ["in", "-o", "."],
     ["in", "--out-dir", "in"], ["in", "--out-dir", "."]],
)
def test_a_refused_destination_suggests_options_that_are_accepted(tmp_path, capsys,
                                                                  monkeypatch, argv):
    """Issue 23, item 2: each option a refusal suggests, put in place of the refused one,
    is accepted (the folder of the input is no --out-dir for it)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "in").mkdir()
    (tmp_path / "in" / "walk.bvh").write_text(WRAPPED)
    (tmp_path / "link.bvh").symlink_to(tmp_path / "in" / "walk.bvh")
    code, out, err = run(capsys, "fix", *argv)
    assert code == 2 and out == ""
    assert f"; instead of {argv[1]} {argv[2]}, " in err
    suggested = re.findall(r"\((-o \S+|--suffix \S+|--in-place)\)", err)
    assert "--in-place" in suggested and "--suffix _fixed" in suggested, err
    assert ("-o in/walk_fixed.bvh" in suggested) == (argv[0] == "in/walk.bvh")
    for option in suggested:
        (tmp_path / "in" / "walk.bvh").write_text(WRAPPED)
        assert run(capsys, "fix", argv[0], *option.split())[:3:2] == (0, ""), option
    assert (tmp_path / "in" / "walk.bvh").read_text() != WRAPPED  # --in-place came last


@pytest.mark.parametrize("command", ["fix", "check", "plot", "convert", "demo"])
def test_help_shows_no_markup(capsys, command):
    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    assert "``" not in text and ":mod:" not in text and ":func:" not in text


def test_one_joint_is_singular(tmp_path, capsys):
    (tmp_path / "w.bvh").write_text(WRAPPED)
    out = run(capsys, "check", tmp_path / "w.bvh")[1]
    assert out.splitlines()[0].endswith(
        "NEEDS FIX: 1 joint-frame (1 360-degree wrap, 0 180-degree flips) in 1 joint")


# -- --strict and the reader's warnings -------------------------------------------------------

@pytest.fixture
def reader_spy(monkeypatch):
    """Replace the reader behind fix/check: record its keywords, add a warning to the motion."""
    calls = []
    real = file_jobs.read_bvh

    def read_bvh(path, **keywords):
        calls.append(keywords)
        motion = real(path)
        object.__setattr__(motion, "warnings", (f"{path}:8: Frames: says 3, the file has 2",))
        return motion

    monkeypatch.setattr(file_jobs, "read_bvh", read_bvh)
    return calls


@pytest.mark.parametrize("command", ["fix", "check"])
def test_strict_is_passed_to_the_reader(tmp_path, capsys, reader_spy, command):
    (tmp_path / "w.bvh").write_text(WRAPPED)
    extra = ["--suffix", ".fixed"] if command == "fix" else []
    run(capsys, command, tmp_path / "w.bvh", *extra)
    run(capsys, command, tmp_path / "w.bvh", "--strict", *extra)
    assert reader_spy == [{"strict": False}, {"strict": True}]


@pytest.mark.parametrize("command", ["fix", "check"])
def test_a_reader_warning_is_one_line_per_file(tmp_path, capsys, reader_spy, command):
    (tmp_path / "w.bvh").write_text(WRAPPED)
    extra = ["--suffix", ".fixed"] if command == "fix" else []
    code, out, err = run(capsys, command, tmp_path / "w.bvh", "--json", *extra)
    assert code == (0 if command == "fix" else 1)
    assert err == (f"eulerfilter {command}: warning: {tmp_path / 'w.bvh'}:8: Frames: says 3, "
                   "the file has 2\n")
    assert json.loads(out)[0]["warnings"] == [f"{tmp_path / 'w.bvh'}:8: Frames: says 3, "
                                              "the file has 2"]


# -- mutated real files through fix and check (hypothesis) ------------------------------------

def _first_frames(data: bytes, count: int) -> bytes:
    """A real file cut to its first ``count`` frames (bytes kept, ``Frames:`` updated)."""
    header_end = data.index(b"\n", data.index(b"Frame Time")) + 1
    frames = data[header_end:].split(b"\n")[:count]
    head = data[:header_end].replace(b"Frames: 120", b"Frames: %d" % count)
    return head + b"\n".join(frames) + b"\n"


REAL = _first_frames((EXCERPT_DIR / "cmu_crlf_02_01.bvh").read_bytes(), 20)
HOSTILE_BYTES = st.sampled_from([b"0", b"9", b"-", b".", b"e", b" ", b"\n", b"\r", b"\t", b"{",
                                 b"}", b"\x00", b"\xff", b"x", b"99999999", b"1e308", b"nan"])


@st.composite
def mutated(draw) -> bytes:
    data = bytearray(REAL)
    for _ in range(draw(st.integers(1, 6))):
        where = draw(st.integers(0, len(data) - 1))
        action = draw(st.sampled_from(["replace", "insert", "delete"]))
        piece = draw(HOSTILE_BYTES)
        if action == "replace":
            data[where:where + len(piece)] = piece
        elif action == "insert":
            data[where:where] = piece
        else:
            del data[where:where + draw(st.integers(1, 30))]
    return bytes(data)


@pytest.mark.slow
@settings(max_examples=int(os.environ.get("EULERFILTER_FUZZ_EXAMPLES", "40")), deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=mutated())
def test_mutated_real_files_never_stop_the_batch(tmp_path_factory, capsys, data):
    root = tmp_path_factory.mktemp("mutated")
    (root / "in").mkdir()
    (root / "in" / "a.bvh").write_bytes(data)
    (root / "in" / "b.bvh").write_bytes(REAL)
    for command, codes in (("check", (0, 1, 3)), ("fix", (0, 1))):
        extra = ["--out-dir", root / "out"] if command == "fix" else []
        code, out, err = run(capsys, command, root / "in", *extra)
        assert code in codes
        errors = [line for line in err.splitlines() if ": error: " in line]
        assert all(line.startswith(f"eulerfilter {command}: ") for line in err.splitlines())
        assert len(errors) <= 1 and all(f"{root / 'in' / 'a.bvh'}" in line for line in errors)
        assert "Traceback" not in err
    assert (root / "out" / "b.bvh").read_bytes() == REAL  # the clean file went on
    if (root / "out" / "a.bvh").exists():
        read_bvh(root / "out" / "a.bvh")  # what fix writes, the reader reads


# -- signals and interrupts at the command line -----------------------------------------------

@pytest.mark.parametrize(("signum", "expected"), [("SIGTERM", 143), ("SIGINT", 130)])
def test_a_signal_mid_batch_exits_with_its_code_and_leaves_no_file(tmp_path, capsys, monkeypatch,
                                                                  signum, expected):
    import signal

    (tmp_path / "in").mkdir()
    for name in ("a.bvh", "b.bvh"):
        (tmp_path / "in" / name).write_text(WRAPPED)
    before = signal.getsignal(signal.SIGTERM)
    real_write = file_jobs.write_bvh

    def write_bvh(result, target, **options):
        if target.endswith("b.bvh"):  # the signal arrives as the second file is written
            os.kill(os.getpid(), getattr(signal, signum))
        real_write(result, target, **options)

    monkeypatch.setattr(file_jobs, "write_bvh", write_bvh)
    code, out, err = run(capsys, "fix", tmp_path / "in", "--out-dir", tmp_path / "out")
    assert code == expected and err == ""
    assert os.listdir(tmp_path / "out") == ["a.bvh"]
    assert signal.getsignal(signal.SIGTERM) == before  # the handler is put back


@pytest.mark.parametrize(("command", "strict_code"), [("fix", 1), ("check", 3)])
def test_frames_off_by_one_warns_and_strict_refuses_end_to_end(tmp_path, capsys, command,
                                                                strict_code):
    # The real reader: 'Frames:' claims one frame more than the file holds.
    path = tmp_path / "short.bvh"
    path.write_text(WRAPPED.replace("Frames: 2", "Frames: 3"))
    extra = ["--suffix", ".fixed"] if command == "fix" else []
    code, _, err = run(capsys, command, path, *extra)
    assert code == (1 if command == "check" else 0)  # check: the wrap still needs fixing
    [warning] = err.splitlines()
    assert warning.startswith(f"eulerfilter {command}: warning: {path}:") and "3" in warning
    if command == "fix":
        fixed = tmp_path / "short.fixed.bvh"
        assert read_bvh(fixed).frame_count == 2 and b"Frames: 3" in fixed.read_bytes()
        fixed.unlink()
    code, _, err = run(capsys, command, path, "--strict", *extra)
    assert code == strict_code
    [line] = error_lines(err, command)
    assert f"{path}:" in line
    assert not (tmp_path / "short.fixed.bvh").exists()


@pytest.mark.parametrize("command", [
    ["fix", "{src}", "-o", "{src}/x.bvh"],
    ["plot", "{src}", "--joint", "Hips", "-o", "{src}/p.png"],
    ["demo", "--out", "{src}/demo"],
])
def test_a_file_where_a_folder_must_be_is_named(tmp_path, capsys, command):
    source = tmp_path / "walk.bvh"
    source.write_text(WRAPPED)
    code, _, err = run(capsys, *[part.format(src=source) for part in command])
    assert code == 1
    [line] = err.splitlines()
    assert line.endswith(f"{os.path.relpath(source)} is a file, not a folder"), line
    assert source.read_text() == WRAPPED


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_output_is_not_an_internal_error(tmp_path):
    path = tmp_path / "w.bvh"
    path.write_text(WRAPPED)
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "eulerfilter", "check", "-v", str(path)],
                              stdout=full, stderr=subprocess.PIPE, text=True, check=False)
    assert done.returncode == 3
    assert done.stderr == ("eulerfilter check: error: cannot write the output: "
                           "No space left on device\n")
