"""Atomic output (``eulerfilter._atomic``): nothing partial, nothing left behind, links kept."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap

import pytest

from eulerfilter import _atomic
from eulerfilter._atomic import atomic_output, remove_stale_temporaries


@pytest.fixture(params=["unnamed", "named"])
def way(request, monkeypatch):
    """Both ways of writing: the unnamed O_TMPFILE file (Linux) and the named temporary."""
    if request.param == "named":
        monkeypatch.setattr(_atomic, "_unnamed_file", lambda folder, mode: None)
    return request.param


def test_leaves_nothing_on_failure(tmp_path, way):
    target = tmp_path / "out.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_output(target) as file:
        file.write("partial")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["out.csv"]


def test_gives_normal_permissions_and_keeps_old_ones(tmp_path, way):
    new, old = tmp_path / "new.csv", tmp_path / "old.csv"
    old.write_text("x")
    os.chmod(old, 0o604)
    for path in (new, old):
        with atomic_output(path) as file:
            file.write("y")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(new.stat().st_mode) == 0o666 & ~umask
    assert stat.S_IMODE(old.stat().st_mode) == 0o604


def test_missing_folder_names_the_target(tmp_path, way):
    target = tmp_path / "missing" / "out.csv"
    with pytest.raises(FileNotFoundError) as info, atomic_output(target):
        pass
    assert info.value.filename == str(target)


def test_a_folder_as_destination_names_it(tmp_path, way):
    with pytest.raises(IsADirectoryError) as info, atomic_output(tmp_path):
        pass
    assert info.value.filename == str(tmp_path)


def test_follow_links_writes_through_a_symlink(tmp_path, way):
    target = tmp_path / "real.txt"
    target.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to("real.txt")
    with atomic_output(link, follow_links=True) as file:
        file.write("new")
    assert link.is_symlink() and os.readlink(link) == "real.txt"
    assert target.read_text() == "new"


@pytest.mark.parametrize("points_to", ["../victim.txt", "../missing/new.txt", "/dev/null",
                                       "../victim_dir"])
def test_a_link_at_the_destination_is_replaced_never_written_through(tmp_path, way, points_to):
    out = tmp_path / "out"
    out.mkdir()
    (tmp_path / "victim.txt").write_text("victim")
    (tmp_path / "victim_dir").mkdir()
    link = out / "walk.bvh"
    link.symlink_to(points_to)
    with atomic_output(link) as file:
        file.write("new")
    assert not link.is_symlink() and link.read_text() == "new"
    assert (tmp_path / "victim.txt").read_text() == "victim"
    assert os.listdir(tmp_path / "victim_dir") == [] and not (tmp_path / "missing").exists()
    assert sorted(os.listdir(out)) == ["walk.bvh"]


@pytest.mark.parametrize("length", [200, 240, 255])
def test_a_name_as_long_as_the_file_system_allows_can_be_written(tmp_path, way, length):
    target = tmp_path / ("n" * (length - 4) + ".bvh")
    for text in ("first", "second"):  # created, then replaced
        with atomic_output(target) as file:
            file.write(text)
    assert target.read_text() == "second" and os.listdir(tmp_path) == [target.name]


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0,
                    reason="needs root to give a file to another user")
def test_the_owner_and_group_of_a_replaced_file_are_kept(tmp_path, way):
    import pwd

    nobody = pwd.getpwnam("nobody")
    target = tmp_path / "walk.bvh"
    target.write_text("old")
    os.chown(target, nobody.pw_uid, nobody.pw_gid)
    os.chmod(target, 0o640)
    with atomic_output(target) as file:
        file.write("new")
    status = target.stat()
    assert (status.st_uid, status.st_gid) == (nobody.pw_uid, nobody.pw_gid)
    assert stat.S_IMODE(status.st_mode) == 0o640 and target.read_text() == "new"


def test_an_owner_that_cannot_be_kept_is_a_warning(tmp_path, way, monkeypatch):
    target = tmp_path / "walk.bvh"
    target.write_text("old")

    def refuse(fd, uid, gid):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "fchown", refuse)
    monkeypatch.setattr(os, "geteuid", lambda: target.stat().st_uid + 1)
    with pytest.warns(_atomic.OutputWarning, match="may not keep its owner and group"):
        with atomic_output(target) as file:
            file.write("new")
    assert target.read_text() == "new"


def test_other_hard_links_are_a_warning(tmp_path, way):
    target = tmp_path / "walk.bvh"
    target.write_text("old")
    os.link(target, tmp_path / "other.bvh")
    with pytest.warns(_atomic.OutputWarning, match="1 other hard link"):
        with atomic_output(target) as file:
            file.write("new")
    assert (tmp_path / "other.bvh").read_text() == "old" and target.read_text() == "new"


def test_a_write_error_without_a_name_names_the_destination(tmp_path, way):
    target = tmp_path / "out.usdc"
    with pytest.raises(OSError) as info, atomic_output(target, "wb"):
        raise OSError(28, "No space left on device")  # as a full disk reports it
    assert info.value.filename == str(target) and os.listdir(tmp_path) == []


def test_a_group_renames_nothing_until_every_file_is_ready(tmp_path, way):
    (tmp_path / "a.txt").write_text("old a")
    blocked = tmp_path / "ro"
    blocked.mkdir()
    (blocked / "b.txt").mkdir()  # refused as a destination, by root too
    with pytest.raises(IsADirectoryError) as info, _atomic.OutputGroup() as group:
        for path in (tmp_path / "a.txt", blocked / "b.txt"):
            with group.open(path) as file:
                file.write("new")
    assert info.value.filename == str(blocked / "b.txt")
    assert (tmp_path / "a.txt").read_text() == "old a"
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "ro"] and os.listdir(blocked / "b.txt") == []


def test_unnamed_while_writing_on_linux(tmp_path):
    with atomic_output(tmp_path / "a.txt") as file:
        file.write("half")
        listing = os.listdir(tmp_path)
    assert listing == [] if sys.platform.startswith("linux") else len(listing) == 1


def test_stale_temporaries_of_dead_processes_go_live_ones_stay(tmp_path):
    dead = tmp_path / ".a.bvh.999999999.0123abcd.eftmp"
    live = tmp_path / f".b.bvh.{os.getpid()}.89abcdef.eftmp"
    other = tmp_path / ".c.bvh.1.tmp"  # not ours: never touched
    for path in (dead, live, other):
        path.write_text("x")
    assert remove_stale_temporaries(tmp_path) == [dead.name]
    assert sorted(os.listdir(tmp_path)) == sorted([live.name, other.name])


CHILD = textwrap.dedent("""
    import signal, sys, time
    from eulerfilter import _atomic
    from eulerfilter.commands.batch import raise_terminated
    if sys.argv[2] == "named":
        _atomic._unnamed_file = lambda folder, mode: None
    signal.signal(signal.SIGTERM, raise_terminated)  # what the command line installs
    with _atomic.atomic_output(sys.argv[1], "wb") as file:
        file.write(b"x" * 100000)
        file.flush()
        print("writing", flush=True)
        time.sleep(60)
""")


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL],
                         ids=["SIGTERM", "SIGINT", "SIGKILL"])
def test_a_signal_during_a_write_leaves_no_temporary_file(tmp_path, signum, way):
    target = tmp_path / "out.bvh"
    target.write_bytes(b"old")
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(target), way],
                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    assert child.stdout.readline() == b"writing\n"
    child.send_signal(signum)
    child.wait(timeout=30)
    child.stdout.close()
    assert target.read_bytes() == b"old"
    left = sorted(set(os.listdir(tmp_path)) - {"out.bvh"})
    if signum == signal.SIGKILL and way == "named":
        assert len(left) == 1  # nothing could run; the next write here sweeps it
        with atomic_output(tmp_path / "next.bvh") as file:
            file.write("y")
        assert sorted(os.listdir(tmp_path)) == ["next.bvh", "out.bvh"]
    else:
        assert left == []


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes on this system")
def test_a_destination_that_is_not_a_regular_file_is_refused_and_kept(tmp_path):
    # Renaming over a FIFO (or /dev/null, as root) would replace it with a plain file.
    fifo = tmp_path / "pipe.bvh"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match="not a regular file") as info:
        with atomic_output(fifo) as file:
            file.write("data")
    assert info.value.filename == str(fifo)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert sorted(os.listdir(tmp_path)) == ["pipe.bvh"]
