"""``eulerfilter fix`` and ``check`` on USD files (through ``cli.main``), alone and mixed with BVH.

The files are written here with usd-core: an Xform whose ``rotateZXY`` and ``rotateX`` time
samples come from a naive conversion of a known smooth motion, with whole turns and branch
flips injected at known samples. The repair must give back the smooth motion, keep USD's
own local transform at every time code, and report exactly the injected samples.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

from eulerfilter import euler_to_quat, quat_to_euler
from eulerfilter.bvh import JointSpec, format_bvh
from eulerfilter.cli import main
from eulerfilter.commands.batch import USD_SUFFIXES
from eulerfilter.commands.report import summarize_usd
from eulerfilter.usd import USD_EXTENSIONS
from eulerfilter.usd import check_file as usd_check_file

FRAMES = 40
ARM = "/Rig/Arm"
ZXY = f"{ARM}.xformOp:rotateZXY"
X = f"{ARM}.xformOp:rotateX"
ORDER = [2, 0, 1]  # rotateZXY: seq "zxy", angles (z, x, y) taken from the Vec3 (x, y, z)
WRAPS, FLIPS, X_WRAPS = (5, 17, 29), (9, 10, 23), (3, 4, 31)  # injected samples (never 0)
BVH_KEYS = {"file", "output", "frames", "joints", "needs_fix", "joint_frames_changed", "wraps",
            "flips", "channels_changed", "frames_changed", "worst_step_before",
            "worst_step_after", "near_lock_joints", "real_jumps", "threshold", "lock_margin",
            "joint_details"}
USD_KEYS = {"format", "layers", "layers_changed", "ops_changed", "moved_relative_paths",
            "skipped_assets", "needs_euler_fix", "quaternion_flips"}
SPEC = [JointSpec("Hips", None, (0, 0, 0), ("Zrotation", "Yrotation", "Xrotation"))]
WRAPPED_BVH = format_bvh(SPEC, [[170, 10, 0], [-175, 10, 0]], 0.01, decimals=4)


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


def smooth_motion() -> tuple[np.ndarray, np.ndarray]:
    """(zxy angles in sequence order, rotateX angle) per frame, degrees, inside the canonical
    ranges (so a canonical conversion gives them back), moving a few degrees per frame."""
    t = np.arange(FRAMES, dtype=np.float64)
    zxy = np.stack([140 * np.sin(0.07 * t), 60 * np.sin(0.05 * t + 1), 150 * np.cos(0.06 * t)],
                   axis=1)
    return zxy, 160 * np.sin(0.04 * t + 0.5)


def naive_samples() -> tuple[np.ndarray, np.ndarray]:
    """An exporter's curves: the canonical conversion of the motion's rotations, then whole
    turns (at WRAPS, X_WRAPS) and the other branch (at FLIPS) injected."""
    zxy, x = smooth_motion()
    naive = quat_to_euler(euler_to_quat(zxy, "zxy", degrees=True), "zxy", degrees=True)
    naive[list(WRAPS)] += np.array([360.0, -720.0, 360.0])
    flipped = naive[list(FLIPS)] + np.array([180.0, 0.0, -180.0])
    flipped[:, 1] = 180.0 - naive[list(FLIPS), 1]
    naive[list(FLIPS)] = flipped
    x = x.copy()
    x[list(X_WRAPS)] -= 360.0
    return naive, x


def write_scene(path: Path, *, encoding: str | None = None) -> Path:
    """/Rig (translate) / Arm (rotateZXY float, rotateX double), time-sampled naively."""
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    UsdGeom.Xform.Define(stage, "/Rig").AddTranslateOp().Set(Gf.Vec3d(1, 2, 3))
    arm = UsdGeom.Xform.Define(stage, ARM)
    zxy_op = arm.AddRotateZXYOp()
    x_op = arm.AddRotateXOp(UsdGeom.XformOp.PrecisionDouble)
    zxy, x = naive_samples()
    for t in range(FRAMES):
        vec = np.empty(3)
        vec[ORDER] = zxy[t]
        zxy_op.Set(Gf.Vec3f(*vec.tolist()), t)
        x_op.Set(float(x[t]), t)
    args = {"format": encoding} if encoding else {}
    if path.suffix.lower() in USD_SUFFIXES:
        assert layer.Export(str(path), args=args)
    else:  # a foreign extension: written under a USD name, then renamed
        temp = path.with_name("tmp." + (encoding or "usda"))
        assert layer.Export(str(temp))
        temp.rename(path)
    return path


def local_transforms(path: Path) -> dict[str, np.ndarray]:
    """USD's own local transform of every Xformable prim at every time code."""
    layer = Sdf.Layer.FindOrOpen(str(path)) if path.suffix.lower() in USD_SUFFIXES else None
    if layer is None:  # foreign extension: read through a USD name
        copy = path.with_name("copy." + ("usdc" if path.read_bytes()[:8] == b"PXR-USDC"
                                         else "usda"))
        copy.write_bytes(path.read_bytes())
        layer = Sdf.Layer.OpenAsAnonymous(str(copy))
        copy.unlink()
    else:
        layer = Sdf.Layer.OpenAsAnonymous(str(path))
    stage = Usd.Stage.Open(layer)
    return {str(prim.GetPath()): np.array([
        np.array(UsdGeom.Xformable(prim).GetLocalTransformation(t)) for t in range(FRAMES)])
        for prim in stage.Traverse() if prim.IsA(UsdGeom.Xformable)}


def curves(path: Path) -> tuple[np.ndarray, np.ndarray]:
    layer = Sdf.Layer.OpenAsAnonymous(str(path))
    zxy = np.array([list(layer.QueryTimeSample(ZXY, t)) for t in range(FRAMES)])[:, ORDER]
    x = np.array([layer.QueryTimeSample(X, t) for t in range(FRAMES)])
    return zxy, x


def hidden(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if p.name.startswith("."))


# ----------------------------------------------------------------------------------------
# check flags, fix repairs, check passes; the transforms stay
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("name,encoding", [("scene.usda", None), ("scene.usdc", None),
                                           ("scene.usd", "usda"), ("scene.usd", "usdc")])
def test_check_fix_check(tmp_path, capsys, name, encoding):
    source = write_scene(tmp_path / name, encoding=encoding)
    data = source.read_bytes()
    code, out, err = run(capsys, "check", source)
    assert (code, err) == (1, "")
    assert out.startswith(f"{source}: NEEDS FIX: 9 samples (6 360-degree wraps, 3 180-degree "
                          "flips) in 2 attributes")
    assert "/Rig/Arm.xformOp:rotateX (rotateX): time codes 3-4, 31" in out
    assert "/Rig/Arm.xformOp:rotateZXY (zxy): time codes 9-10, 23" in out  # the flips

    target = tmp_path / "out" / ("fixed" + source.suffix)
    code, out, err = run(capsys, "fix", source, "-o", target)
    assert (code, err) == (0, "")
    assert str(target) in out and source.read_bytes() == data
    assert target.read_bytes().startswith(b"PXR-USDC" if (encoding or name).endswith("c")
                                          else b"#usda")
    assert run(capsys, "check", target)[:2] == (0, f"{target}: ok\n")

    zxy, x = curves(target)
    smooth_zxy, smooth_x = smooth_motion()
    np.testing.assert_allclose(zxy, smooth_zxy.astype(np.float32), atol=2e-4)  # float3
    np.testing.assert_allclose(x, smooth_x, atol=1e-9)  # double
    before, after = local_transforms(source), local_transforms(target)
    assert before.keys() == after.keys() == {"/Rig", ARM}
    for prim in before:
        np.testing.assert_allclose(after[prim], before[prim], atol=3e-6)
    assert hidden(tmp_path) == []


def test_json_report(tmp_path, capsys):
    source = write_scene(tmp_path / "scene.usdc")
    code, out, _ = run(capsys, "check", source, "--json")
    [summary] = json.loads(out)
    assert code == 1 and set(summary) == BVH_KEYS | USD_KEYS
    # Exactly the injected samples, as the library reports them.
    assert (summary["wraps"], summary["flips"], summary["joint_frames_changed"]) == (6, 3, 9)
    assert (summary["joints"], summary["ops_changed"], summary["frames"]) == (2, 2, FRAMES)
    assert summary["frames_changed"] == len(set(WRAPS + FLIPS + X_WRAPS))
    assert summary["format"] == "usd" and summary["layers"] == [str(source)]
    details = {d["name"]: d for d in summary["joint_details"]}
    assert details[ZXY]["wrap_frames"] == list(WRAPS)
    assert details[ZXY]["flip_frames"] == list(FLIPS)
    assert details[X]["wrap_frames"] == list(X_WRAPS) and details[X]["op"] == "rotateX"
    assert details[ZXY]["value_type"] == "float3" and details[X]["value_type"] == "double"
    report = usd_check_file(source)
    assert summary == json.loads(json.dumps(summarize_usd(report, str(source)).to_json()))

    target = tmp_path / "fixed.usdc"
    code, out, _ = run(capsys, "fix", source, "-o", target, "--json")
    [fixed] = json.loads(out)
    assert code == 0 and fixed["output"] == str(target)
    assert fixed["layers_changed"] == [str(source)] and fixed["worst_step_after"] < 10


# ----------------------------------------------------------------------------------------
# Batches: BVH and USD together, one report; a bad file does not stop the others
# ----------------------------------------------------------------------------------------

def test_mixed_batch_one_report(tmp_path, capsys):
    folder = tmp_path / "in"
    (folder / "sub").mkdir(parents=True)
    (folder / "walk.bvh").write_text(WRAPPED_BVH)
    write_scene(folder / "sub" / "scene.usda")
    write_scene(folder / "shot.USDC")
    (folder / "notes.txt").write_text("#usda 1.0\n")  # folders collect by extension only
    code, out, err = run(capsys, "check", folder, "--json")
    assert code == 1 and err == ""
    summaries = json.loads(out)
    assert [(Path(s["file"]).name, s["format"]) for s in summaries] == [
        ("shot.USDC", "usd"), ("scene.usda", "usd"), ("walk.bvh", "bvh")]
    assert all(s["needs_fix"] for s in summaries)

    code, out, err = run(capsys, "fix", folder, "--out-dir", tmp_path / "out", "--jobs", "2")
    assert (code, err) == (0, "")
    assert [line.split()[0] for line in out.splitlines()[2:]] == [
        str(folder / "shot.USDC"), str(folder / "sub" / "scene.usda"), str(folder / "walk.bvh")]
    assert sorted(str(p.relative_to(tmp_path / "out")) for p in (tmp_path / "out").rglob("*.*")
                  ) == ["shot.USDC", "sub/scene.usda", "walk.bvh"]
    assert run(capsys, "check", tmp_path / "out")[0] == 0


def _truncated(path: Path) -> None:
    write_scene(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _float_rotate_xyz(path: Path) -> None:
    stage = Usd.Stage.CreateNew(str(path))
    attr = UsdGeom.Xform.Define(stage, "/P").GetPrim().CreateAttribute(
        "xformOp:rotateXYZ", Sdf.ValueTypeNames.Float)
    attr.Set(1.0, 0)
    attr.Set(2.0, 1)
    stage.GetRootLayer().Save()


def _nan(path: Path) -> None:
    stage = Usd.Stage.CreateNew(str(path))
    op = UsdGeom.Xform.Define(stage, "/P").AddRotateYXZOp()
    op.Set(Gf.Vec3f(0, 0, 0), 0)
    op.Set(Gf.Vec3f(0, float("nan"), 0), 7)
    stage.GetRootLayer().Save()


BAD = {
    "not USD": ("bad.usda", lambda p: p.write_text(WRAPPED_BVH), "not a USD layer"),
    "fails to open": ("bad.usdc", _truncated, "crate file corrupt"),
    "non-vector rotate op": ("bad.usda", _float_rotate_xyz,
                             "/P.xformOp:rotateXYZ: a rotateXYZ op must be float3"),
    "NaN sample": ("bad.usd", _nan, "/P.xformOp:rotateYXZ: time code 7: the sample is not"),
}


@pytest.mark.parametrize("jobs", ["1", "2"])
@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_file_in_a_batch(tmp_path, capsys, case, jobs):
    name, make, words = BAD[case]
    folder = tmp_path / "in"
    folder.mkdir()
    good = write_scene(folder / "good.usda")
    bad = folder / name
    make(bad)
    data = bad.read_bytes()
    code, out, err = run(capsys, "check", good, bad, "--jobs", jobs)
    assert code == 3
    assert err.splitlines() == [err.strip()]  # one line
    assert err.startswith(f"eulerfilter check: error: {bad}: ") and words in err
    assert out.startswith(f"{good}: NEEDS FIX")

    code, out, err = run(capsys, "fix", good, bad, "--out-dir", tmp_path / "out", "--jobs", jobs)
    assert code == 1
    assert err.startswith(f"eulerfilter fix: error: {bad}: ") and len(err.splitlines()) == 1
    rows = {line.split()[0]: line.split(None, 1)[1] for line in out.splitlines()[2:]}
    assert rows[str(bad)] == "failed (see the error above)"
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["good.usda"]
    assert bad.read_bytes() == data and hidden(tmp_path) == []
    code, _, err = run(capsys, "fix", bad, "--in-place")
    assert code == 1 and words in err and bad.read_bytes() == data and hidden(tmp_path) == []


def test_real_jump_is_reported_and_stays(tmp_path, capsys):
    path = tmp_path / "door.usda"
    stage = Usd.Stage.CreateNew(str(path))
    op = UsdGeom.Xform.Define(stage, "/Door").AddRotateYOp()
    for t, y in enumerate([0.0, 5.0, 95.0, 100.0]):  # 90 degrees between time codes 1 and 2
        op.Set(y, t)
    stage.GetRootLayer().Save()
    code, out, _ = run(capsys, "check", path)
    assert code == 0
    assert out.splitlines() == [
        f"{path}: ok",
        "  real jumps (rotation moves > 30 deg from one sample to the next; the jump stays, no "
        "filter removes it):",
        "    /Door.xformOp:rotateY time code 2: 90.0 deg"]


def test_failed_file_leaves_no_output_folder(tmp_path, capsys):
    bad = tmp_path / "bad.usda"
    _nan(bad)
    assert run(capsys, "fix", bad, "-o", tmp_path / "new" / "deeper" / "out.usda")[0] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.usda"]


def test_in_place_through_a_symbolic_link(tmp_path, capsys):
    (tmp_path / "real").mkdir()
    real = write_scene(tmp_path / "real" / "scene.usdc")
    (tmp_path / "links").mkdir()
    link = tmp_path / "links" / "scene.usdc"
    link.symlink_to(real)
    assert run(capsys, "fix", link, "--in-place")[0] == 0
    assert link.is_symlink() and link.resolve() == real
    assert run(capsys, "check", real)[0] == 0 and hidden(tmp_path) == []


@pytest.mark.parametrize("in_place", [True, False])
def test_missing_usd_file(tmp_path, capsys, in_place):
    gone = tmp_path / "gone.usda"
    where = ["--in-place"] if in_place else ["-o", tmp_path / "out.usda"]
    code, _, err = run(capsys, "fix", gone, *where)
    assert (code, err) == (1, f"eulerfilter fix: error: {gone}: No such file or directory\n")
    assert run(capsys, "check", gone)[:3:2] == (3, err.replace(" fix:", " check:"))


def test_destination_through_a_file(tmp_path, capsys):
    source = write_scene(tmp_path / "scene.usda")
    (tmp_path / "plain").write_text("x")
    target = tmp_path / "plain" / "sub" / "out.usda"
    code, _, err = run(capsys, "fix", source, "-o", target)
    assert code == 1
    assert err.startswith(f"eulerfilter fix: error: {target}: cannot write: ")
    assert len(err.splitlines()) == 1 and hidden(tmp_path) == []


# ----------------------------------------------------------------------------------------
# Destinations and formats
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("name,magic", [("scene.usda", b"#usda"), ("scene.usdc", b"PXR-USDC"),
                                        ("scene.usd", b"PXR-USDC")])
def test_suffix_and_out_dir_keep_the_extension(tmp_path, capsys, name, magic):
    folder = tmp_path / "in"
    folder.mkdir()
    write_scene(folder / name, encoding="usdc" if name == "scene.usd" else None)
    assert run(capsys, "fix", folder, "--suffix", ".fixed")[0] == 0
    assert run(capsys, "fix", folder, "--out-dir", tmp_path / "out")[0] == 0
    stem, ext = os.path.splitext(name)
    beside, away = folder / f"{stem}.fixed{ext}", tmp_path / "out" / name
    for path in (beside, away):
        assert path.read_bytes().startswith(magic)
        assert run(capsys, "check", path)[0] == 0
    assert sorted(p.name for p in folder.iterdir()) == sorted([name, beside.name])


@pytest.mark.parametrize("name,encoding", [("scene.layer", "usda"), ("scene.bin", "usdc")])
def test_content_decides_for_another_extension(tmp_path, capsys, name, encoding):
    source = write_scene(tmp_path / name, encoding=encoding)
    magic = source.read_bytes()[:8]
    assert run(capsys, "check", source)[0] == 1
    code, _, err = run(capsys, "fix", source, "--suffix", ".fixed")
    assert (code, err) == (0, "")
    target = source.with_name(source.stem + ".fixed" + source.suffix)
    assert target.read_bytes()[:8] == magic  # same encoding under the same extension
    assert run(capsys, "check", target)[:2] == (0, f"{target}: ok\n")
    before, after = local_transforms(source), local_transforms(target)
    for prim in before:
        np.testing.assert_allclose(after[prim], before[prim], atol=3e-6)
    assert run(capsys, "fix", source, "--in-place")[0] == 0
    assert source.read_bytes()[:8] == magic and run(capsys, "check", source)[0] == 0


def test_bvh_content_under_another_extension(tmp_path, capsys):
    source = tmp_path / "walk.mocap"
    source.write_text(WRAPPED_BVH)
    code, out, _ = run(capsys, "check", source, "--json")
    [summary] = json.loads(out)
    assert code == 1 and summary["format"] == "bvh" and summary["wraps"] == 1


def test_output_of_the_other_format_is_a_usage_error(tmp_path, capsys):
    source = write_scene(tmp_path / "scene.usda")
    code, out, err = run(capsys, "fix", source, "-o", tmp_path / "scene.bvh")
    assert code == 2 and ".usd, .usda or .usdc" in err and out == ""
    (tmp_path / "walk.bvh").write_text(WRAPPED_BVH)
    assert run(capsys, "fix", tmp_path / "walk.bvh", "-o", tmp_path / "walk.usda")[0] == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.usda", "walk.bvh"]


def test_folder_extensions_match_the_library():
    assert USD_SUFFIXES == USD_EXTENSIONS


# ----------------------------------------------------------------------------------------
# --follow-references and moved relative paths
# ----------------------------------------------------------------------------------------

def write_shot(folder: Path) -> tuple[Path, Path]:
    """shot.usda references asset.usda (./asset.usda), whose rotateXYZ wraps at time 1."""
    folder.mkdir(parents=True, exist_ok=True)
    asset = folder / "asset.usda"
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    op = UsdGeom.Xform.Define(stage, "/Asset").AddRotateXYZOp()
    for t, z in enumerate([170.0, -175.0, -160.0]):
        op.Set(Gf.Vec3f(0, 0, z), t)
    stage.SetDefaultPrim(stage.GetPrimAtPath("/Asset"))
    assert layer.Export(str(asset))
    shot_layer = Sdf.Layer.CreateAnonymous(".usda")  # Sdf only: nothing composed here
    prim = Sdf.CreatePrimInLayer(shot_layer, "/Shot")
    prim.specifier = Sdf.SpecifierDef
    prim.referenceList.Prepend(Sdf.Reference("./asset.usda"))
    shot = folder / "shot.usda"
    assert shot_layer.Export(str(shot))
    return shot, asset


@pytest.mark.parametrize("where", [["-o", "x.usda"], ["--suffix", ".f"], ["--out-dir", "o"]])
def test_follow_references_needs_in_place(tmp_path, capsys, where):
    shot, asset = write_shot(tmp_path / "shot")
    before = sorted(tmp_path.rglob("*"))
    code, out, err = run(capsys, "fix", shot, "--follow-references", *where)
    assert code == 2 and out == ""
    assert "--follow-references" in err and "--in-place" in err
    assert sorted(tmp_path.rglob("*")) == before


def test_follow_references(tmp_path, capsys):
    shot, asset = write_shot(tmp_path / "shot")
    shot_bytes = shot.read_bytes()
    assert run(capsys, "check", shot)[:2] == (0, f"{shot}: ok\n")  # its own layer is clean
    code, out, _ = run(capsys, "check", shot, "--follow-references", "--json")
    [summary] = json.loads(out)
    assert code == 1 and summary["layers_changed"] == [str(asset)]
    assert summary["layers"] == [str(shot), str(asset)]
    code, out, err = run(capsys, "fix", shot, "--in-place", "--follow-references")
    assert (code, err) == (0, "") and "(+1 referenced layer)" in out
    assert shot.read_bytes() == shot_bytes  # nothing to change there: not rewritten
    fixed = Sdf.Layer.OpenAsAnonymous(str(asset))
    assert [fixed.QueryTimeSample("/Asset.xformOp:rotateXYZ", t)[2] for t in range(3)] == [
        170.0, 185.0, 200.0]
    assert run(capsys, "check", shot, "--follow-references")[0] == 0
    assert hidden(tmp_path) == []


@pytest.mark.parametrize("command", [["check"], ["fix", "--in-place"]])
def test_follow_references_to_a_missing_layer(tmp_path, capfd, command):
    shot, asset = write_shot(tmp_path / "shot")
    asset.unlink()
    data = shot.read_bytes()
    code = main([*command, str(shot), "--follow-references"])
    out, err = capfd.readouterr()  # the file descriptors: USD's own warnings would show here
    assert code == (3 if command == ["check"] else 1)
    assert err.splitlines() == [
        f"eulerfilter {command[0]}: error: {shot}: a layer it brings in cannot be used: Could "
        f"not open asset @{asset}@ for reference introduced by @{shot}@</Shot>."]
    assert shot.read_bytes() == data and sorted(p.name for p in shot.parent.iterdir()) == [
        "shot.usda"]


def write_bishop(folder: Path, *, materials=("Bishop_mat.mtlx",)) -> Path:
    """bishop.usda: a wrapping rotateXYZ, and a Materials prim referencing each material file
    (MaterialX, which usd-core without the usdMtlx plugin cannot open as a layer)."""
    folder.mkdir(parents=True, exist_ok=True)
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    op = UsdGeom.Xform.Define(stage, "/Bishop").AddRotateXYZOp()
    for t, z in enumerate([170.0, -175.0, -160.0]):
        op.Set(Gf.Vec3f(0, 0, z), t)
    for i, name in enumerate(materials):
        if name.endswith(".mtlx"):
            (folder / name).write_text('<?xml version="1.0"?>\n<materialx version="1.38">\n'
                                       '</materialx>\n')
        stage.DefinePrim(f"/Bishop/Material{i}").GetReferences().AddReference(f"./{name}")
    path = folder / "bishop.usda"
    assert layer.Export(str(path))
    return path


@pytest.mark.skipif(Sdf.FileFormat.FindByExtension("mtlx") is not None,
                    reason="this USD opens .mtlx files as layers (the usdMtlx plugin)")
@pytest.mark.parametrize("materials", [("Bishop_mat.mtlx",), ("a.mtlx", "b.mtlx", "c.mtlx")])
def test_follow_references_notes_material_files_and_goes_on(tmp_path, capfd, materials):
    """Issue 23, item 7: a .mtlx reference is no reason to fail the whole file."""
    bishop = write_bishop(tmp_path / "bishop", materials=materials)
    capfd.readouterr()  # USD's own warnings while the test wrote the file
    assets = ", ".join(str(tmp_path / "bishop" / name) for name in materials)
    n = len(materials)
    note = (f"{bishop}: {n} asset{'s' * (n > 1)} it brings in "
            f"{'are not USD layers' if n > 1 else 'is not a USD layer'} here (no layer format "
            f"for .mtlx), so {'they were' if n > 1 else 'it was'} not checked: {assets}")
    code = main(["check", str(bishop), "--follow-references"])
    out, err = capfd.readouterr()
    assert code == 1  # the rotation is checked all the same: it needs a fix
    assert "/Bishop.xformOp:rotateXYZ (xyz): time codes 1-2" in out
    assert err == f"eulerfilter check: warning: {note}\n"
    code = main(["check", str(bishop), "--follow-references", "--json"])
    [summary] = json.loads(capfd.readouterr().out)
    assert summary["skipped_assets"] == assets.split(", ")
    assert main(["fix", str(bishop), "--follow-references", "--in-place"]) == 0
    out, err = capfd.readouterr()
    assert err == f"eulerfilter fix: warning: {note}\n"
    assert main(["check", str(bishop), "--follow-references"]) == 0
    assert (tmp_path / "bishop" / materials[0]).read_text().startswith("<?xml")  # untouched


def test_follow_references_still_fails_for_a_missing_layer_beside_a_material(tmp_path, capfd):
    bishop = write_bishop(tmp_path / "bishop", materials=("Bishop_mat.mtlx", "gone.usda"))
    capfd.readouterr()
    assert main(["check", str(bishop), "--follow-references"]) == 3
    err = capfd.readouterr().err
    assert "a layer it brings in cannot be used: Could not open asset" in err
    assert "gone.usda" in err and "(and" not in err  # the material is not counted


def test_follow_references_is_ignored_for_bvh(tmp_path, capsys):
    (tmp_path / "walk.bvh").write_text(WRAPPED_BVH)
    assert run(capsys, "check", tmp_path / "walk.bvh", "--follow-references")[0] == 1


def test_moved_relative_paths_warn_once_per_file(tmp_path, capsys):
    shot, _ = write_shot(tmp_path / "shot")
    code, _, err = run(capsys, "fix", shot, "--out-dir", tmp_path / "out")
    assert code == 0
    assert err.splitlines() == [
        f"eulerfilter fix: warning: {tmp_path / 'out' / 'shot.usda'}: 1 relative asset path "
        "kept as authored now resolves from the output's folder: ./asset.usda"]
    code, _, err = run(capsys, "fix", shot, "--suffix", ".f")  # same folder: still resolves
    assert (code, err) == (0, "")


# ----------------------------------------------------------------------------------------
# Without usd-core: one line per USD file with the install command; BVH goes on
# ----------------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("command,expected", [("check", 3), ("fix", 1)])
def test_without_usd_core(tmp_path, command, expected):
    walk = tmp_path / "walk.bvh"
    walk.write_text(WRAPPED_BVH)
    scene = write_scene(tmp_path / "scene.usda")
    where = ["--out-dir", str(tmp_path / "out")] if command == "fix" else []
    code = ("import sys; sys.modules['pxr'] = None\n"  # `import pxr` now fails
            "from eulerfilter.cli import main\n"
            f"sys.exit(main({[command, str(walk), str(scene), *where]!r}))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == expected
    assert done.stderr.splitlines() == [
        f"eulerfilter {command}: error: {scene}: eulerfilter.usd needs Pixar's USD Python "
        "package (usd-core): pip install 'eulerfilter[usd]'"]
    assert str(walk) in done.stdout
    if command == "fix":
        assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["walk.bvh"]


# ----------------------------------------------------------------------------------------
# plot: the curves of a USD file, as fix would repair them (issue 23, item 1)
# ----------------------------------------------------------------------------------------

@pytest.fixture
def drawn(monkeypatch):
    """The rows each ``plot`` call draws (the picture is still written)."""
    from eulerfilter import plot

    calls = []
    original = plot.plot_joints

    def record(rows, path, **kwargs):
        calls.append(list(rows))
        return original(rows, path, **kwargs)

    monkeypatch.setattr(plot, "plot_joints", record)
    return calls


@pytest.mark.slow
def test_plot_usd_without_a_joint_draws_what_fix_changes(tmp_path, capsys, drawn, monkeypatch):
    scene = write_scene(tmp_path / "scene.usda")
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "plot", scene)
    assert (code, err) == (0, "")
    assert (tmp_path / "scene-rotations.png").read_bytes()[:4] == b"\x89PNG"
    assert out.splitlines() == [
        "wrote scene-rotations.png: 2 curves",
        f"  {X} (x), 3 of 40 samples changed, 0 near gimbal lock",
        f"  {ZXY} (zxy), 6 of 40 samples changed, 0 near gimbal lock"]
    # The right panels show exactly what fix writes, against the time codes.
    assert run(capsys, "fix", scene, "-o", tmp_path / "fixed.usda")[0] == 0
    zxy, x = curves(tmp_path / "fixed.usda")
    rows = {row.name: row for row in drawn[0]}
    np.testing.assert_array_equal(rows[ZXY].after, zxy)
    np.testing.assert_array_equal(rows[X].after[:, 0], x)
    np.testing.assert_array_equal(rows[ZXY].before, curves(scene)[0])
    assert rows[ZXY].positions().tolist() == list(range(FRAMES))
    assert rows[ZXY].time_label == "time code"


@pytest.mark.slow
@pytest.mark.parametrize("joint,expected", [
    ("Arm", [X, ZXY]), ("/Rig/Arm", [X, ZXY]), (ZXY, [ZXY]), ("*rotateX", [X]),
    ("*:rotate[XYZ]", [X]), ("/Rig/*", [X, ZXY])])
def test_plot_usd_by_prim_attribute_or_glob(tmp_path, capsys, drawn, joint, expected):
    scene = write_scene(tmp_path / "scene.usda")
    code, out, err = run(capsys, "plot", scene, "--joint", joint, "-o", tmp_path / "p.svg")
    assert (code, err) == (0, "")
    assert [row.name for row in drawn[0]] == expected
    assert (tmp_path / "p.svg").read_bytes().startswith(b"<?xml")


def test_plot_usd_default_name_and_samples_at_their_time_codes(tmp_path, capsys, drawn,
                                                               monkeypatch):
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    op = UsdGeom.Xform.Define(stage, "/Wheel").AddRotateYOp()
    times = [0.5, 1.25, 2.0, 4.0]
    for t, y in zip(times, [170.0, -175.0, -160.0, -150.0], strict=True):
        op.Set(y, t)
    assert layer.Export(str(tmp_path / "wheel.usda"))
    monkeypatch.chdir(tmp_path)
    code, out, _ = run(capsys, "plot", "wheel.usda", "--joint", "Wheel")
    assert code == 0
    assert out == ("wrote wheel-Wheel.png: /Wheel.xformOp:rotateY (y), 3 of 4 samples "
                   "changed, 0 near gimbal lock\n")
    [row] = drawn[0]
    assert row.positions().tolist() == times
    assert row.after[:, 0].tolist() == [170.0, 185.0, 200.0, 210.0]


def test_plot_usd_wrong_name_suggests(tmp_path, capsys):
    scene = write_scene(tmp_path / "scene.usda")
    code, out, err = run(capsys, "plot", scene, "--joint", "arm", "-o", tmp_path / "p.png")
    assert (code, out) == (1, "")
    assert err == (f"eulerfilter plot: error: {scene}: no rotate op of a prim named 'arm'; "
                   "did you mean 'Arm'?\n")
    assert not (tmp_path / "p.png").exists()


@pytest.mark.slow
def test_plot_usd_limits_are_ignored_as_fix_ignores_them(tmp_path, capsys, drawn):
    scene = write_scene(tmp_path / "scene.usda")
    code, _, err = run(capsys, "plot", scene, "--range", "0:10", "-o", tmp_path / "p.png")
    assert code == 0
    assert err == (f"eulerfilter plot: warning: {scene}: --limits and --range apply to BVH "
                   "joints; fix does not apply them to USD files, so neither does this "
                   "picture\n")
    assert run(capsys, "fix", scene, "--range", "0:10", "-o", tmp_path / "f.usda")[0] == 0
    np.testing.assert_array_equal(drawn[0][1].after, curves(tmp_path / "f.usda")[0])


def test_plot_usd_without_rotate_ops(tmp_path, capsys):
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    UsdGeom.Xform.Define(stage, "/Still").AddRotateXOp().Set(5.0)
    assert layer.Export(str(tmp_path / "still.usda"))
    code, _, err = run(capsys, "plot", tmp_path / "still.usda", "-o", tmp_path / "p.png")
    assert code == 1
    assert err == (f"eulerfilter plot: error: {tmp_path / 'still.usda'}: no time-sampled "
                   "rotate op (xformOp:rotate*) to plot; pass --follow-references to look in "
                   "the layers it brings in\n")


@pytest.mark.slow
def test_plot_usd_follow_references(tmp_path, capsys, drawn):
    shot, asset = write_shot(tmp_path / "shot")
    code, out, _ = run(capsys, "plot", shot, "--follow-references", "-o", tmp_path / "p.png")
    assert code == 0
    assert out == ("wrote " + str(tmp_path / "p.png") + ": asset.usda "
                   "/Asset.xformOp:rotateXYZ (xyz), 2 of 3 samples changed, 0 near gimbal "
                   "lock\n")
    assert drawn[0][0].after[:, 2].tolist() == [170.0, 185.0, 200.0]


def test_plot_content_decides_for_another_extension(tmp_path, capsys):
    scene = write_scene(tmp_path / "scene.layer", encoding="usdc")
    assert run(capsys, "plot", scene, "--joint", ZXY, "-o", tmp_path / "p.png")[0] == 0


# ----------------------------------------------------------------------------------------
# check: time codes as a converter writes them (issue 23, item 3)
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("step,expected", [
    (1.0000000521, "time codes 3-5, 9, 20-21"),  # float noise on whole frames
    (0.5, "time codes 1.5-2.5, 4.5, 10-10.5"),   # samples every half time code
    (1 / 24, "time codes 0.125-0.20834, 0.375, 0.83334-0.875"),  # seconds at 24 fps
])
def test_check_groups_samples_by_their_own_spacing(tmp_path, capsys, step, expected):
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    op = UsdGeom.Xform.Define(stage, "/Lid").AddRotateXOp()
    angles = 100 + 2.0 * np.arange(30)
    wrapped = [3, 4, 5, 9, 20, 21]
    angles[wrapped] -= 360
    times = 2e-6 + step * np.arange(30)
    for t, x in zip(times.tolist(), angles.tolist(), strict=True):
        op.Set(x, t)
    path = tmp_path / "lid.usda"
    assert layer.Export(str(path))
    code, out, _ = run(capsys, "check", path)
    assert code == 1
    assert f"  wraps      /Lid.xformOp:rotateX (rotateX): {expected}\n" in out
    code, out, _ = run(capsys, "check", path, "--json")
    [detail] = json.loads(out)[0]["joint_details"]
    assert detail["wrap_frames"] == [times[i] for i in wrapped]  # programs get them exact
    assert detail["time_step"] == pytest.approx(step)


def test_plot_usd_skel_animation_says_why_nothing_is_drawn(tmp_path, capsys):
    path = tmp_path / "skel.usda"
    stage = Usd.Stage.CreateNew(str(path))
    rotations = UsdSkel.Animation.Define(stage, "/Anim").CreateRotationsAttr()
    rotations.Set(Vt.QuatfArray([Gf.Quatf(1, 0, 0, 0)]), 0)
    rotations.Set(Vt.QuatfArray([Gf.Quatf(-1, 0, 0, 0)]), 1)
    stage.GetRootLayer().Save()
    code, _, err = run(capsys, "plot", path, "-o", tmp_path / "p.png")
    assert code == 1
    assert err == (f"eulerfilter plot: error: {path}: no time-sampled rotate op "
                   "(xformOp:rotate*) to plot; its rotations are UsdSkel quaternions, which "
                   "plot does not draw (check and fix repair them)\n")


@pytest.mark.parametrize("command", ["fix", "check"])
def test_limits_on_a_usd_file_are_named_as_not_applied(tmp_path, capsys, command):
    source = write_scene(tmp_path / "scene.usda")
    out = ["-o", tmp_path / "out.usda"] if command == "fix" else []
    plain = run(capsys, command, source, *out)
    limited = run(capsys, command, source, *out, "--range", "-180:180")
    assert limited[0] == plain[0] and limited[1] == plain[1]  # same answer, same table
    assert (f"warning: {source}: --limits and --range apply to BVH joints; not applied to "
            "this USD file") in limited[2]
    assert "--limits" not in plain[2]
