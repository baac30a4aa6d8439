"""fsspec URLs as inputs and outputs of ``fix``/``check`` (``memory://``): BVH, USD, glTF.

The reference is always the same command on a local copy of the same files: the outputs
through ``memory://`` must be its bytes, and its messages the local ones with the URLs in
place of the paths.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
import uuid
from pathlib import Path

import fsspec
import pytest
from distributed import Client
from fsspec.registry import known_implementations
from gltf_synth import shepperd, simple, spin
from pxr import Gf, Sdf, Usd, UsdGeom

from eulerfilter.cli import main
from eulerfilter.commands import batch, urls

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



# ----------------------------------------------------------------------------------------
# USD and glTF through memory://: the bytes and the messages of the same run done locally
# ----------------------------------------------------------------------------------------

def usd_scene(path: Path, zs=(170.0, -175.0, -160.0, 175.0)) -> None:
    """An Xform whose rotateXYZ z angle wraps between the given samples (time codes 0..)."""
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)  # (kept: the prim lives as long as its stage)
    op = UsdGeom.Xform.Define(stage, "/Arm").AddRotateXYZOp()
    for t, z in enumerate(zs):
        op.Set(Gf.Vec3f(0, 10, z), t)
    path.parent.mkdir(parents=True, exist_ok=True)
    assert layer.Export(str(path))  # .usdc: crate, .usda: text


def mixed_library(folder: Path) -> Path:
    """USD (text, crate, one clean), glTF (.gltf + .bin, .glb), a BVH take, two bad files."""
    usd_scene(folder / "scene.usda")
    usd_scene(folder / "sub" / "shot.usdc")
    usd_scene(folder / "sub" / "calm.usda", zs=(10.0, 20.0, 30.0))
    flips = shepperd(spin(30, 25.0)).astype("<f4")
    simple(folder / "walk.gltf", flips, container="gltf")  # walk.bin beside it
    simple(folder / "sub" / "run.glb", flips)
    (folder / "take.bvh").write_bytes(SOURCES[2].read_bytes())
    (folder / "broken.glb").write_bytes(b"glTF\x02\x00\x00\x00\x10\x00\x00\x00")
    (folder / "sub" / "noise.usda").write_bytes(b"#usda 1.0\n(\n  garbage\n")
    (folder / "notes.txt").write_text("not an input")
    return folder


def upload(fs, local: Path, root: str) -> None:
    for path in sorted(local.rglob("*")):
        if path.is_file():
            fs.pipe(f"{root}/{path.relative_to(local).as_posix()}", path.read_bytes())


def memory_tree(fs, root: str) -> dict[str, bytes]:
    top = root.rstrip("/") + "/"
    return {name[len(top):]: fs.cat(name) for name in sorted(fs.find(root))}


def local_tree(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def leftovers(fs, root: str) -> list[str]:
    """Temporary objects in the memory folder and this process's staging folders."""
    staged = [name for name in os.listdir(tempfile.gettempdir())
              if name.startswith(f"eulerfilter-{os.getpid()}-")]
    return [name for name in fs.find(root) if name.endswith(".eftmp")] + staged


@pytest.fixture
def mixed(memory, tmp_path):
    """The same mixed library at ``memory://ROOT/mix`` and ``tmp_path/mix``; ROOT mapped."""
    fs, root = memory
    upload(fs, mixed_library(tmp_path / "mix"), f"{root}/mix")
    return fs, root, lambda text: text.replace(f"memory://{root}", str(tmp_path))


EXECUTORS = {"jobs 1": [], "jobs 2": ["--jobs", "2"],
             "scheduler local": ["--scheduler", "local", "--jobs", "2"]}


@pytest.mark.parametrize("executor", list(EXECUTORS))
def test_fix_of_usd_and_gltf_through_memory_writes_the_bytes_of_a_local_fix(
        capsys, mixed, tmp_path, executor):
    fs, root, as_local = mixed
    code, out, err = run(capsys, "fix", f"memory://{root}/mix", "--out-dir",
                         f"memory://{root}/out", "--json", *EXECUTORS[executor])
    local_code, local_out, local_err = run(capsys, "fix", tmp_path / "mix", "--out-dir",
                                           tmp_path / "out", "--json")
    assert code == local_code == 1  # the two bad files
    assert as_local(err) == local_err and len(err.splitlines()) == 2
    assert as_local(out) == local_out  # the summaries, the outputs' names included
    written = memory_tree(fs, f"{root}/out")
    assert written == local_tree(tmp_path / "out")
    assert {"walk.gltf", "walk.bin", "sub/run.glb", "sub/shot.usdc", "scene.usda"} <= set(
        written)
    assert memory_tree(fs, f"{root}/mix") == local_tree(tmp_path / "mix")  # inputs as they were
    assert not leftovers(fs, root)


def test_check_of_usd_and_gltf_at_memory_urls_reports_as_locally(capsys, mixed, tmp_path):
    fs, root, as_local = mixed
    code, out, err = run(capsys, "check", f"memory://{root}/mix", "--json",
                         "--report", tmp_path / "m.json")
    local_code, local_out, local_err = run(capsys, "check", tmp_path / "mix", "--json",
                                           "--report", tmp_path / "l.json")
    assert code == local_code == 3
    assert as_local(out) == local_out and as_local(err) == local_err
    formats = {Path(s["file"]).suffix: s.get("format") for s in json.loads(out)}
    assert formats[".usdc"] == "usd" and formats[".gltf"] == "gltf"
    assert as_local((tmp_path / "m.json").read_text()) == (tmp_path / "l.json").read_text()
    assert "memory:///" in err and "eulerfilter-" not in err  # URLs, never the local copies
    assert not leftovers(fs, root)


@pytest.mark.parametrize("options", [["--in-place"], ["--suffix", "_fixed"]],
                         ids=["in place", "suffix"])
def test_outputs_beside_the_inputs_on_memory_as_locally(capsys, mixed, tmp_path, options):
    fs, root, as_local = mixed
    before = memory_tree(fs, f"{root}/mix")
    code, _, err = run(capsys, "fix", f"memory://{root}/mix", *options)
    local_code, _, local_err = run(capsys, "fix", tmp_path / "mix", *options)
    assert code == local_code == 1 and as_local(err) == local_err
    after = memory_tree(fs, f"{root}/mix")
    assert after == local_tree(tmp_path / "mix")
    changed = {name for name in after if before.get(name) != after[name]}
    if options == ["--in-place"]:  # only what needs it; a .gltf keeps its JSON, not its .bin
        assert changed == {"walk.bin", "sub/run.glb", "scene.usda", "sub/shot.usdc", "take.bvh"}
    else:  # the buffer would replace the input's: named for the output
        assert {"walk_fixed.gltf", "walk_fixed.bin", "sub/calm_fixed.usda"} <= changed
        assert not changed & set(before)
    assert not leftovers(fs, root)


def test_one_gltf_url_to_a_local_file_and_back(capsys, mixed, tmp_path):
    fs, root, _ = mixed
    code, _, _ = run(capsys, "fix", f"memory://{root}/mix/walk.gltf", "-o", tmp_path / "w.gltf")
    assert code == 0
    # The buffer goes beside the output under its own name, as from a local input.
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == ["w.gltf", "walk.bin"]
    assert (tmp_path / "walk.bin").read_bytes() != fs.cat(f"{root}/mix/walk.bin")  # repaired
    code, _, _ = run(capsys, "fix", tmp_path / "w.gltf", "-o", f"memory://{root}/back/w.gltf")
    assert code == 0
    assert memory_tree(fs, f"{root}/back") == {
        "walk.bin": (tmp_path / "walk.bin").read_bytes(),
        "w.gltf": (tmp_path / "w.gltf").read_bytes()}


@pytest.mark.parametrize("name,content,expected", [
    ("bad.glb", b"glTF\x02\x00\x00\x00\x10\x00\x00\x00", "bad.glb: "),
    ("bad.usdc", b"PXR-USDC" + bytes(40), "bad.usdc: "),
    ("lost.gltf", json.dumps({"asset": {"version": "2.0"}, "buffers": [
        {"byteLength": 4, "uri": "lost.bin"}]}).encode(), "lost.bin: No such file"),
])
def test_a_malformed_file_at_a_url_is_one_line_naming_the_url(capsys, memory, tmp_path, name,
                                                              content, expected):
    fs, root = memory
    fs.pipe(f"{root}/bad/{name}", content)
    (tmp_path / name).write_bytes(content)
    for command, status in (("check", 3), ("fix", 1)):
        where = ["--out-dir", f"memory://{root}/out"] if command == "fix" else []
        code, _, err = run(capsys, command, f"memory://{root}/bad/{name}", *where)
        local_where = ["--out-dir", tmp_path / "out"] if command == "fix" else []
        local_code, _, local_err = run(capsys, command, tmp_path / name, *local_where)
        assert code == local_code == status
        [line] = err.splitlines()
        assert f"error: memory://{root}/bad/{expected}" in line
        assert line.replace(f"memory://{root}/bad", str(tmp_path)) == local_err.strip()
    assert not fs.exists(f"{root}/out") and not leftovers(fs, root)


def test_a_failed_upload_leaves_no_output_and_no_temporary(capsys, mixed, monkeypatch):
    fs, root, _ = mixed

    def broken_move(self, *args, **kwargs):
        raise OSError("the store went away")

    monkeypatch.setattr(type(fs), "mv", broken_move)
    code, _, err = run(capsys, "fix", f"memory://{root}/mix/walk.gltf", "-o",
                       f"memory://{root}/out/walk.gltf")
    assert code == 1
    assert err.strip() == (f"eulerfilter fix: error: memory://{root}/out/walk.gltf: "
                           "cannot write: the store went away")
    assert not fs.exists(f"{root}/out") or not fs.find(f"{root}/out")
    assert not leftovers(fs, root)


def test_a_gltf_and_its_buffer_are_stored_aside_before_either_moves(capsys, mixed,
                                                                    monkeypatch):
    fs, root, _ = mixed
    moves = []
    move = type(fs).mv

    def watched(self, source, destination, *args, **kwargs):
        aside = sorted(name.rsplit("/", 1)[1] for name in fs.find(f"{root}/out")
                       if name.endswith(".eftmp"))
        moves.append((destination.rsplit("/", 1)[1], len(aside)))
        return move(self, source, destination, *args, **kwargs)

    monkeypatch.setattr(type(fs), "mv", watched)
    code, _, _ = run(capsys, "fix", f"memory://{root}/mix/walk.gltf", "-o",
                     f"memory://{root}/out/walk.gltf")
    assert code == 0
    assert moves == [("walk.bin", 2), ("walk.gltf", 1)]  # both aside first; the buffer first


def test_follow_references_is_refused_for_a_usd_url_and_bvh_goes_on(capsys, mixed):
    fs, root, _ = mixed
    code, _, err = run(capsys, "check", f"memory://{root}/mix/scene.usda",
                       f"memory://{root}/mix/take.bvh", "--follow-references")
    assert code == 3
    [line] = err.splitlines()
    assert f"memory://{root}/mix/scene.usda: --follow-references is not available for fsspec " \
           "URLs" in line


def test_a_cluster_in_other_processes_cannot_take_memory_urls(capsys, mixed, monkeypatch):
    fs, root, _ = mixed
    monkeypatch.setattr(batch, "_workers_in_this_process", lambda client: False)
    with Client(processes=False, n_workers=1, threads_per_worker=1,
                dashboard_address=":0") as client:
        code, out, err = run(capsys, "check", f"memory://{root}/mix/take.bvh", "--scheduler",
                             client.scheduler.address)
    assert code == 1 and out == ""
    [line] = err.splitlines()
    assert "memory:// files live in this process" in line and "--scheduler local" in line


def test_every_url_file_is_staged_alone_and_the_folder_removed(memory):
    fs, root = memory
    fs.pipe(f"{root}/g/a.gltf", json.dumps({"buffers": [{"uri": "a%20b.bin"},
                                                        {"uri": "../up.bin"},
                                                        {"uri": "gone.bin"}]}).encode())
    fs.pipe(f"{root}/g/a b.bin", b"1")
    fs.pipe(f"{root}/up.bin", b"2")
    fs.pipe(f"{root}/g/other.bin", b"3")  # not named: not copied
    with urls.Staging() as staging:
        local = Path(staging.fetch(f"memory://{root}/g/a.gltf"))
        copied = sorted(p.relative_to(staging.root).as_posix() for p in staging.root.rglob("*")
                        if p.is_file())
        top = staging.root
    base = f"memory{root}"
    assert copied == [f"{base}/g/a b.bin", f"{base}/g/a.gltf", f"{base}/up.bin"]
    assert local == top / "memory" / root.strip("/") / "g" / "a.gltf"
    assert not top.exists()


# ----------------------------------------------------------------------------------------
# Results stream back: each arrives when its task ends, not with the batch
# ----------------------------------------------------------------------------------------

def pause(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


@pytest.mark.parametrize("executor", ["jobs 2", "dask"])
def test_results_arrive_as_each_task_ends(executor):
    arrived: list[tuple[int, float]] = []
    seen = []

    class Bar(batch.Progress):
        def update(self, name):
            seen.append(len(arrived))  # the bar moves as the result is handed on
            super().update(name)

    tasks = [1.5, 0.01, 0.01, 0.01]  # the first task ends last
    options = {"jobs": 2}
    started = time.monotonic()
    if executor == "dask":
        with Client(processes=False, n_workers=2, threads_per_worker=1,
                    dashboard_address=":0") as client:
            results = batch.run_batch(pause, tasks, failure=None, scheduler=client,
                                      progress=Bar(4, enabled=False),
                                      on_result=lambda i, r: arrived.append(
                                          (i, time.monotonic() - started)), **options)
    else:
        results = batch.run_batch(pause, tasks, failure=None, progress=Bar(4, enabled=False),
                                  on_result=lambda i, r: arrived.append(
                                      (i, time.monotonic() - started)), **options)
    assert results == tasks  # input order in the list
    order = [index for index, _ in arrived]
    # Taken in input order, the slow first task would come first and hold the others back.
    assert sorted(order) == [0, 1, 2, 3] and order[0] != 0
    assert arrived[0][1] < dict(arrived)[0] - 0.5  # long before the slow one ended
    assert seen == [1, 2, 3, 4]  # the bar moved with each result, not at the end


def test_an_output_url_of_another_format_is_a_usage_error(capsys, mixed):
    fs, root, _ = mixed
    code, _, err = run(capsys, "fix", f"memory://{root}/mix/take.bvh", "-o",
                       f"memory://{root}/out/take.usda")
    assert code == 2 and "the output keeps its format, so name it .bvh" in err
    assert not fs.exists(f"{root}/out")


def test_a_scheme_without_its_backend_is_one_line_per_url_naming_the_package(capsys, memory,
                                                                             monkeypatch):
    fs, root = memory
    monkeypatch.setitem(known_implementations, "nosuchfs", {
        "class": "nosuchfs_module.NoSuchFileSystem", "err": "Install nosuchfs to access it"})
    code, _, err = run(capsys, "check", "nosuchfs://bucket/takes/", f"memory://{root}/lib/sub")
    assert code == 3
    assert err.splitlines() == [
        "eulerfilter check: error: nosuchfs://bucket/takes/: Install nosuchfs to access it"]
    code, _, err = run(capsys, "fix", f"memory://{root}/lib/sub", "--out-dir", "nosuchfs://b/o")
    assert code == 1 and len(err.splitlines()) == len(SOURCES)
    assert [line.split("error: ")[1] for line in err.splitlines()] == [
        f"nosuchfs://b/o/{source.name}: cannot write: Install nosuchfs to access it"
        for source in SOURCES]


@pytest.mark.parametrize("command", ["check", "fix"])
def test_a_url_folder_without_inputs_is_a_warning_as_locally(capsys, memory, tmp_path, command):
    fs, root = memory
    fs.pipe(f"{root}/notes/readme.txt", b"no takes here")
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "readme.txt").write_text("no takes here")
    where = ["--out-dir", f"memory://{root}/out"] if command == "fix" else []
    code, _, err = run(capsys, command, f"memory://{root}/notes", f"memory://{root}/lib/sub",
                       *where)
    local_where = ["--out-dir", tmp_path / "out"] if command == "fix" else []
    (tmp_path / "takes").mkdir()
    (tmp_path / "takes" / SOURCES[0].name).write_bytes(SOURCES[0].read_bytes())
    _, _, local_err = run(capsys, command, tmp_path / "notes", tmp_path / "takes", *local_where)
    warning = [line for line in err.splitlines() if "warning" in line]
    assert warning == [f"eulerfilter {command}: warning: memory://{root}/notes: no .bvh, "
                       ".usd/.usda/.usdc or .gltf/.glb files in this folder"]
    assert [line.replace(str(tmp_path), f"memory://{root}") for line in local_err.splitlines()
            if "warning" in line] == warning


# --- review fixes: buffers stay on the store, one file per spelling, refusals as locally ---


def gltf_with_uri(fs, name: str, uri: str, tmp_path: Path) -> bytes:
    """A .gltf at memory ``name`` whose buffer URI is ``uri``; returns its buffer's bytes."""
    (tmp_path / "src").mkdir(exist_ok=True)
    simple(tmp_path / "src" / "walk.gltf", shepperd(spin(30, 25.0)).astype("<f4"),
           container="gltf")
    document = json.loads((tmp_path / "src" / "walk.gltf").read_text())
    document["buffers"][0]["uri"] = uri
    fs.pipe(name, json.dumps(document).encode())
    return (tmp_path / "src" / "walk.bin").read_bytes()


@pytest.mark.parametrize("where", [["--in-place"], ["-o", "OUT"]])
def test_a_buffer_uri_leaving_the_store_reads_and_writes_nothing_local(capsys, memory,
                                                                       tmp_path, where):
    fs, root = memory
    victim = tmp_path / "victim.bin"
    uri = "../" * 40 + victim.as_posix().lstrip("/")
    data = gltf_with_uri(fs, f"{root}/g/walk.gltf", uri, tmp_path)
    victim.write_bytes(data)
    where = [f"memory://{root}/out/walk.gltf" if w == "OUT" else w for w in where]
    code, _, err = run(capsys, "fix", f"memory://{root}/g/walk.gltf", *where)
    assert code == 1
    assert err.startswith(f"eulerfilter fix: error: memory://{root}/g/walk.gltf: buffer uri "
                          f"{uri!r} is not read: it leaves the root of the store")
    assert victim.read_bytes() == data
    assert sorted(fs.find(f"{root}/g")) == [f"{root}/g/walk.gltf"]
    assert not fs.exists(f"{root}/out")
    assert leftovers(fs, root) == []


def test_a_buffer_uri_through_a_folder_and_back_reads_the_store_file(capsys, memory,
                                                                     tmp_path):
    fs, root = memory
    data = gltf_with_uri(fs, f"{root}/g/walk.gltf", "sub/../walk.bin", tmp_path)
    fs.pipe(f"{root}/g/walk.bin", data)
    code, _, err = run(capsys, "fix", f"memory://{root}/g/walk.gltf", "--in-place")
    assert code == 0, err
    assert fs.cat(f"{root}/g/walk.bin") != data  # the keys were negated where they live
    assert sorted(fs.find(f"{root}/g")) == [f"{root}/g/walk.bin", f"{root}/g/walk.gltf"]
    code, out, _ = run(capsys, "check", f"memory://{root}/g/walk.gltf")
    assert code == 0 and out.strip().endswith("ok")


@pytest.mark.parametrize("spelling", ["memory:///{root}/lib/sub/{name}",
                                      "memory://{root}/lib//sub/{name}",
                                      "memory://{root}/lib/./sub/{name}",
                                      "memory://{root}/lib/sub/../sub/{name}"])
def test_o_naming_the_input_in_another_spelling_is_refused(capsys, memory, spelling):
    fs, root = memory
    name = SOURCES[0].name
    before = fs.cat(f"{root}/lib/sub/{name}")
    output = spelling.format(root=root.lstrip("/"), name=name)
    code, _, err = run(capsys, "fix", f"memory://{root.lstrip('/')}/lib/sub/{name}", "-o",
                       output)
    assert code == 2 and "the output is the input" in err, err
    assert fs.cat(f"{root}/lib/sub/{name}") == before


def test_two_inputs_to_one_output_name_are_refused_for_urls_as_locally(capsys, memory):
    fs, root = memory
    name = SOURCES[0].name
    fs.pipe(f"{root}/other/{name}", SOURCES[0].read_bytes())
    code, _, err = run(capsys, "fix", f"memory://{root}/lib/sub/{name}",
                       f"memory://{root}/other/{name}", "--out-dir", f"memory://{root}/out")
    assert code == 2
    assert err == (f"eulerfilter fix: error: memory://{root}/lib/sub/{name} and memory://"
                   f"{root}/other/{name} would both be written to memory://{root}/out/{name}\n")


def test_two_gltf_urls_sharing_a_buffer_name_into_one_folder_are_refused(capsys, memory,
                                                                         tmp_path):
    fs, root = memory
    for sub in "ab":
        data = gltf_with_uri(fs, f"{root}/{sub}/{sub}.gltf", "data.bin", tmp_path)
        fs.pipe(f"{root}/{sub}/data.bin", data)
    code, _, err = run(capsys, "fix", f"memory://{root}/a/a.gltf", f"memory://{root}/b/b.gltf",
                       "--out-dir", f"memory://{root}/out")
    assert code == 2
    assert (f"memory://{root}/a/a.gltf and memory://{root}/b/b.gltf would both write the "
            f"buffer file memory://{root}/out/data.bin") in err
    assert not fs.exists(f"{root}/out")


def test_o_url_naming_a_folder_is_a_usage_error_and_no_move_lands_in_one(capsys, memory,
                                                                         monkeypatch):
    fs, root = memory
    name = SOURCES[0].name
    fs.pipe(f"{root}/shelf/keep.txt", b"x")
    code, _, err = run(capsys, "fix", f"memory://{root}/lib/sub/{name}", "-o",
                       f"memory://{root}/shelf")
    assert code == 2 and f"memory://{root}/shelf is a folder; use --out-dir" in err
    assert sorted(fs.find(f"{root}/shelf")) == [f"{root}/shelf/keep.txt"]
    with pytest.raises(IsADirectoryError, match="shelf"):
        urls.write_bytes(f"memory://{root}/shelf", b"data")
    assert sorted(fs.find(f"{root}/shelf")) == [f"{root}/shelf/keep.txt"]


def test_url_out_dir_holding_the_input_or_a_file_is_a_usage_error(capsys, memory):
    fs, root = memory
    for spelling in (f"memory://{root}/lib", f"memory:///{root.lstrip('/')}/lib/",
                     f"memory://{root}"):
        code, _, err = run(capsys, "fix", f"memory://{root}/lib", "--out-dir", spelling)
        assert code == 2 and f"--out-dir {spelling} holds the input folder" in err, err
    fs.pipe(f"{root}/afile", b"x")
    code, _, err = run(capsys, "fix", f"memory://{root}/lib", "--out-dir",
                       f"memory://{root}/afile")
    assert code == 2 and f"--out-dir: memory://{root}/afile is a file, expected a folder" in err
    assert fs.cat(f"{root}/afile") == b"x"


@pytest.mark.parametrize("url", ["s4://b/takes/", "MEMORY://lib", "zip://a.bvh::/nonexist.zip"])
def test_a_broken_url_is_one_line_naming_it_and_the_others_go_on(capsys, memory, url):
    fs, root = memory
    name = SOURCES[0].name
    code, out, err = run(capsys, "check", url, f"memory://{root}/lib/sub/{name}",
                         "--no-progress")
    assert code == 3  # as for a file that is not there
    [line] = err.splitlines()
    assert line.startswith(f"eulerfilter check: error: {url}: ") and "internal" not in line
    assert f"memory://{root}/lib/sub/{name}" in out


def test_report_at_a_url_is_uploaded(capsys, memory, tmp_path):
    fs, root = memory
    code, _, err = run(capsys, "check", f"memory://{root}/lib/sub", "--report",
                       f"memory://{root}/rep/r.json")
    assert code == 1, err
    facts = json.loads(fs.cat(f"{root}/rep/r.json"))
    assert len(json.dumps(facts)) > 10 and f"memory://{root}/lib/sub" in json.dumps(facts)
    assert leftovers(fs, root) == []


def test_file_urls_are_local_paths(capsys, local, tmp_path):
    source = local / "sub" / SOURCES[0].name
    out = tmp_path / "out dir" / "a.bvh"
    code, _, err = run(capsys, "fix", source.as_uri(), "-o", out.as_uri())
    assert code == 0, err
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "ref.bvh")
    assert out.read_bytes() == (tmp_path / "ref.bvh").read_bytes()
    code, out_text, _ = run(capsys, "check", (local / "sub").as_uri())
    assert code == 1 and str(source) in out_text


def test_a_broken_destination_url_is_a_usage_error(capsys, memory):
    fs, root = memory
    code, _, err = run(capsys, "fix", f"memory://{root}/lib", "--out-dir", "MEMORY://x")
    assert (code, err) == (2, "eulerfilter fix: error: --out-dir: MEMORY://x: unknown URL "
                           "scheme 'MEMORY'\n")


def test_a_buffer_through_a_folder_and_back_goes_to_a_new_url_as_locally(capsys, memory,
                                                                        tmp_path):
    fs, root = memory
    data = gltf_with_uri(fs, f"{root}/g/walk.gltf", "sub/../walk.bin", tmp_path)
    fs.pipe(f"{root}/g/walk.bin", data)
    local = tmp_path / "g"
    local.mkdir()
    (local / "walk.gltf").write_bytes(fs.cat(f"{root}/g/walk.gltf"))
    (local / "sub").mkdir()
    (local / "walk.bin").write_bytes(data)
    code, _, err = run(capsys, "fix", f"memory://{root}/g/walk.gltf", "-o",
                       f"memory://{root}/out/walk.gltf")
    assert code == 0, err
    code, _, err = run(capsys, "fix", local / "walk.gltf", "-o", tmp_path / "out" / "walk.gltf")
    assert code == 0, err
    assert memory_tree(fs, f"{root}/out") == local_tree(tmp_path / "out")


@pytest.mark.parametrize("command", ["check", "fix"])
def test_a_report_url_that_cannot_be_written_is_refused_before_the_batch(capsys, memory,
                                                                         command):
    fs, root = memory
    fs.pipe(f"{root}/rep.html/keep.txt", b"x")
    extra = ["--out-dir", f"memory://{root}/out"] if command == "fix" else []
    for report, said in ((f"memory://{root}/rep.html", "is a folder"),
                         ("MEMORY://r.html", "unknown URL scheme 'MEMORY'")):
        code, out, err = run(capsys, command, f"memory://{root}/lib/sub", "--report", report,
                             *extra)
        assert code == 2 and f"--report: {report}" in err and said in err, err
        assert out == ""
    assert not fs.exists(f"{root}/out")


def test_earlier_outputs_are_skipped_whatever_the_spelling_of_the_out_dir(capsys, memory):
    fs, root = memory
    out = f"memory:///{root.lstrip('/')}//lib/./out"
    for _ in range(2):
        code, _, err = run(capsys, "fix", f"memory://{root}/lib/sub", "--out-dir", out, "--json")
    code, text, err = run(capsys, "fix", f"memory://{root}/lib", "--out-dir", out, "--json")
    sources = [summary["file"] for summary in json.loads(text)]
    assert sources and not any("/out/" in source for source in sources), sources
