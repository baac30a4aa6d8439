"""fsspec URLs as inputs and outputs of ``fix``/``check`` (``memory://``; BVH files)."""

from __future__ import annotations

import json
import uuid
from pathlib import Path

import fsspec
import pytest
from distributed import Client

from eulerfilter.cli import main
from eulerfilter.commands import urls

DATA = Path(__file__).parent / "data" / "bvh"
SOURCES = sorted(DATA.glob("*.bvh"))[:3]


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def memory():
    """A fresh folder of the memory file system, with three takes and a broken file."""
    fs = fsspec.filesystem("memory")
    root = f"/t{uuid.uuid4().hex[:8]}"
    for source in SOURCES:
        fs.pipe(f"{root}/lib/sub/{source.name}", source.read_bytes())
    fs.pipe(f"{root}/lib/broken.bvh", b"HIERARCHY\nROOT Hips\n{\n")
    yield fs, root
    fs.rm(root, recursive=True)


@pytest.fixture
def local(tmp_path):
    folder = tmp_path / "lib"
    (folder / "sub").mkdir(parents=True)
    for source in SOURCES:
        (folder / "sub" / source.name).write_bytes(source.read_bytes())
    (folder / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    return folder


def test_fix_from_and_to_memory_writes_the_bytes_of_a_local_fix(capsys, memory, local,
                                                               tmp_path):
    fs, root = memory
    code, _, err = run(capsys, "fix", f"memory://{root}/lib", "--out-dir", f"memory://{root}/out")
    local_code, _, local_err = run(capsys, "fix", local, "--out-dir", tmp_path / "out")
    assert code == local_code == 1
    assert "broken.bvh:3: no MOTION section" in err and "broken.bvh:3" in local_err
    written = sorted(fs.find(f"{root}/out"))
    assert written == [f"{root}/out/sub/{source.name}" for source in SOURCES]  # no .eftmp
    for source in SOURCES:
        assert fs.cat(f"{root}/out/sub/{source.name}") == (
            tmp_path / "out" / "sub" / source.name).read_bytes()


def test_check_of_a_memory_folder_reports_as_a_local_one(capsys, memory, local, tmp_path):
    fs, root = memory
    code, out, _ = run(capsys, "check", f"memory://{root}/lib", "--json",
                       "--report", tmp_path / "m.json")
    local_code, local_out, _ = run(capsys, "check", local, "--json",
                                   "--report", tmp_path / "l.json")
    assert code == local_code == 3
    strip = ("file", "error")
    assert [{k: v for k, v in s.items() if k not in strip} for s in json.loads(out)] == [
        {k: v for k, v in s.items() if k not in strip} for s in json.loads(local_out)]
    memory_summary = json.loads((tmp_path / "m.json").read_text())["summary"]
    local_summary = json.loads((tmp_path / "l.json").read_text())["summary"]
    assert {k: v for k, v in memory_summary.items() if k != "not_checked"} == {
        k: v for k, v in local_summary.items() if k != "not_checked"}
    assert memory_summary["not_checked"][0]["file"] == f"memory:///{root.strip('/')}/lib/broken.bvh"


def test_a_failed_write_leaves_the_destination_and_no_temporary(memory, monkeypatch):
    fs, root = memory
    target = f"memory://{root}/out/a.bvh"
    urls.write_bytes(target, b"old")

    def broken_move(self, *args, **kwargs):
        raise OSError("the store went away")

    monkeypatch.setattr(type(fs), "mv", broken_move)
    with pytest.raises(OSError, match="went away"):
        urls.write_bytes(target, b"new")
    assert fs.cat(f"{root}/out/a.bvh") == b"old"
    assert fs.ls(f"{root}/out", detail=False) == [f"{root}/out/a.bvh"]


def test_a_url_that_is_not_bvh_is_that_files_failure(capsys, memory):
    fs, root = memory
    fs.pipe(f"{root}/x/scene.usda", b"#usda 1.0\n")
    code, _, err = run(capsys, "check", f"memory://{root}/x/scene.usda")
    assert code == 3 and "only BVH files are read from fsspec URLs so far" in err


def test_fix_in_place_on_memory_changes_only_what_needs_it(capsys, memory):
    fs, root = memory
    before = {name: fs.cat(name) for name in fs.find(f"{root}/lib")}
    code, out, _ = run(capsys, "fix", f"memory://{root}/lib", "--in-place", "--json")
    assert code == 1
    changed = {Path(s["file"]).name for s in json.loads(out) if s.get("needs_fix")}
    for name, data in before.items():
        assert (fs.cat(name) != data) == (Path(name).name in changed)
    assert changed and not [name for name in fs.find(root) if name.endswith(".eftmp")]


def test_workers_read_and_write_memory_urls(capsys, memory, local, tmp_path):
    fs, root = memory
    with Client(processes=False, n_workers=2, threads_per_worker=1,
                dashboard_address=":0") as client:
        code, _, err = run(capsys, "fix", f"memory://{root}/lib", "--out-dir",
                           f"memory://{root}/dask", "--scheduler", client.scheduler.address)
    assert code == 1 and "broken.bvh" in err and "warning" not in err  # URLs: not relative
    run(capsys, "fix", local, "--out-dir", tmp_path / "out")
    for source in SOURCES:
        assert fs.cat(f"{root}/dask/sub/{source.name}") == (
            tmp_path / "out" / "sub" / source.name).read_bytes()


@pytest.mark.slow
def test_earlier_outputs_in_a_url_folder_are_not_inputs_again(capsys, memory):
    fs, root = memory
    lib = f"memory://{root}/lib"
    run(capsys, "fix", lib, "--suffix", "_fixed")
    run(capsys, "fix", lib, "--out-dir", f"{lib}/out")
    before = sorted(fs.find(f"{root}/lib"))
    code, _, _ = run(capsys, "fix", lib, "--suffix", "_fixed")
    code2, _, _ = run(capsys, "fix", lib, "--out-dir", f"{lib}/out")
    assert code == code2 == 1  # the broken file only
    assert sorted(fs.find(f"{root}/lib")) == before
    assert not [name for name in before if "_fixed_fixed" in name or "/out/out/" in name]
    assert [name for name in before if name.endswith("_fixed.bvh")]
