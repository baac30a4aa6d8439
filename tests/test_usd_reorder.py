"""``fix/check --reorder`` for USD rotate ops: another order, every transform kept.

The independent check: each prim's local transform at every time code (and the default),
computed by USD itself (``UsdGeom.Xformable.GetLocalTransformation``; this usd-core has no
``ComputeLocalTransformMatrix``) before and after, must be the same.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("pxr")
from pxr import Gf, Sdf, Usd, UsdGeom, Vt  # noqa: E402
from strategies import forearm  # noqa: E402

from eulerfilter.cli import main  # noqa: E402
from eulerfilter.usd import check_file, reorder_layer, repair_file  # noqa: E402

TIMES = list(range(60))
TOL = {"float": 1e-6, "double": 1e-12}


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def make_stage(path, kind="float"):
    """An arm raised to 88 degrees in rotateZXY over 60 time codes, and a box that needs nothing."""
    precision = (UsdGeom.XformOp.PrecisionFloat if kind == "float"
                 else UsdGeom.XformOp.PrecisionDouble)
    vec = Gf.Vec3f if kind == "float" else Gf.Vec3d
    stage = Usd.Stage.CreateNew(str(path))
    arm = UsdGeom.Xform.Define(stage, "/Rig/Arm")
    arm.AddTranslateOp().Set(Gf.Vec3d(1, 2, 3))
    op = arm.AddRotateZXYOp(precision=precision)
    t = np.linspace(0, 1, len(TIMES))
    for i in TIMES:  # Vec3 (x, y, z); rotateZXY reads (z, x, y): x is the middle angle
        op.Set(vec(float(88 * np.sin(np.pi * t[i])), float(60 * np.cos(4 * t[i])),
                   float(40 * np.sin(5 * t[i]))), i)
    op.Set(vec(5.0, 6.0, 7.0))  # a default value too
    box = UsdGeom.Xform.Define(stage, "/Rig/Box").AddRotateXYZOp(precision=precision)
    for i in TIMES:
        box.Set(vec(0.5 * i, 10.0, 0.0), i)
    stage.Save()
    return path


def transforms(path):
    """(prim path, time code) -> local transform, from a freshly opened stage."""
    stage = Usd.Stage.Open(str(path), load=Usd.Stage.LoadAll)
    found = {}
    for prim in stage.Traverse():
        xformable = UsdGeom.Xformable(prim)
        for time in [Usd.TimeCode.Default()] + TIMES:
            found[str(prim.GetPath()), str(time)] = np.array(
                xformable.GetLocalTransformation(time))
    return found


def op_order(path, prim):
    stage = Usd.Stage.Open(str(path))
    return list(UsdGeom.Xformable(stage.GetPrimAtPath(prim)).GetXformOpOrderAttr().Get())


@pytest.mark.parametrize("kind", ["float", "double"])
def test_fix_reorder_auto_gives_the_advised_order_and_keeps_every_transform(tmp_path, capsys,
                                                                         kind):
    source = make_stage(tmp_path / "arm.usda", kind)
    code, out, _ = run(capsys, "check", source, "--json")
    advice = json.loads(out)[0]["joint_details"][0]["advice"]
    assert advice["advised"] and advice["seq"] == "xzy"  # farthest from lock
    target = tmp_path / "out.usda"
    code, out, err = run(capsys, "fix", source, "-o", target, "--reorder", "auto")
    assert code == 0, err
    assert op_order(target, "/Rig/Arm") == ["xformOp:translate", "xformOp:rotateXZY"]
    assert op_order(target, "/Rig/Box") == ["xformOp:rotateXYZ"]
    layer = Sdf.Layer.FindOrOpen(str(target))
    assert layer.GetAttributeAtPath("/Rig/Arm.xformOp:rotateZXY") is None
    new = layer.GetAttributeAtPath("/Rig/Arm.xformOp:rotateXZY")
    assert str(new.typeName) == f"{kind}3" and new.HasInfo("default")
    assert sorted(new.GetInfo("timeSamples")) == [float(t) for t in TIMES]
    before, after = transforms(source), transforms(target)
    assert before.keys() == after.keys()
    worst = max(np.abs(before[k] - after[k]).max() for k in before)
    assert worst <= TOL[kind]
    layer_in = Sdf.Layer.FindOrOpen(str(source))
    box_in = layer_in.GetAttributeAtPath("/Rig/Box.xformOp:rotateXYZ")
    box_out = layer.GetAttributeAtPath("/Rig/Box.xformOp:rotateXYZ")
    assert box_in.GetInfo("timeSamples") == box_out.GetInfo("timeSamples")  # bit-identical
    # The new curve is continuous and far from lock: the output passes check --reorder auto.
    code, out, _ = run(capsys, "check", target, "--reorder", "auto")
    assert code == 0, out
    code, out, _ = run(capsys, "check", target, "--json")
    detail = json.loads(out)[0]["joint_details"]
    assert all(d["advice"] is None or not d["advice"]["advised"] for d in detail)


def test_without_reorder_no_op_changes_order(tmp_path, capsys):
    source = make_stage(tmp_path / "arm.usda")
    target = tmp_path / "out.usda"
    assert run(capsys, "fix", source, "-o", target)[0] == 0
    assert op_order(target, "/Rig/Arm") == ["xformOp:translate", "xformOp:rotateZXY"]
    plain = tmp_path / "plain.usda"
    repair_file(source, plain)
    assert target.read_bytes() == plain.read_bytes()
    code, out, _ = run(capsys, "check", source)
    assert code == 0
    assert "(fix --reorder auto gives each op the order advised" in out


def test_check_reorder_names_the_ops_it_would_reorder(tmp_path, capsys):
    source = make_stage(tmp_path / "arm.usda")
    code, out, err = run(capsys, "check", source, "--reorder", "auto")
    assert code == 1
    assert out.splitlines()[0] == f"{source}: NEEDS FIX: 1 attribute to reorder"
    assert "  reorder    /Rig/Arm.xformOp:rotateXZY: zxy -> xzy (every rotation kept)" in out
    assert err == ""
    assert op_order(source, "/Rig/Arm") == ["xformOp:translate", "xformOp:rotateZXY"]


def test_reorder_pattern_matches_prim_names_and_paths_by_glob(tmp_path, capsys):
    source = make_stage(tmp_path / "arm.usda", "double")
    target = tmp_path / "out.usda"
    code, out, err = run(capsys, "fix", source, "-o", target, "--reorder", "B?x=yzx",
                         "--reorder", "/Rig/Arm=ZYX", "--reorder", "*Leg*=XZY", "--json")
    assert code == 0
    data = json.loads(out)[0]
    assert sorted(map(tuple, data["reordered"])) == [
        ("/Rig/Arm.xformOp:rotateZXY", "rotateZXY", "rotateZYX"),
        ("/Rig/Box.xformOp:rotateXYZ", "rotateXYZ", "rotateYZX")]
    assert data["unmatched_reorder"] == ["*Leg*"]
    assert "'*Leg*' matches no prim with a three-axis rotate op" in err
    assert op_order(target, "/Rig/Box") == ["xformOp:rotateYZX"]
    before, after = transforms(source), transforms(target)
    assert max(np.abs(before[k] - after[k]).max() for k in before) <= 1e-12


def test_inverted_and_composed_ops_keep_their_order_with_a_note(tmp_path):
    stage = Usd.Stage.CreateInMemory()
    xform = UsdGeom.Xform.Define(stage, "/Pivot")
    op = xform.AddRotateZXYOp()
    op.Set(Gf.Vec3f(80.0, 10.0, 20.0), 0)
    xform.GetXformOpOrderAttr().Set(Vt.TokenArray(["xformOp:rotateZXY",
                                                   "!invert!xformOp:rotateZXY"]))
    referencing = stage.DefinePrim("/Other")
    referencing.GetReferences().AddInternalReference("/Shared")
    shared = UsdGeom.Xform.Define(stage, "/Shared").AddRotateZXYOp()
    shared.Set(Gf.Vec3f(80.0, 10.0, 20.0), 0)
    layer = stage.GetRootLayer()
    before = layer.ExportToString()
    done, notes = reorder_layer(layer, {"/Pivot.xformOp:rotateZXY": "XZY",
                                        "/Shared.xformOp:rotateZXY": "XZY"})
    assert done == ()
    assert "/Pivot.xformOp:rotateZXY: kept as rotateZXY: xformOpOrder inverts it" in notes[0]
    assert "/Shared.xformOp:rotateZXY: kept as rotateZXY: other prims" in notes[1]
    assert layer.ExportToString() == before


def test_check_file_reorders_in_memory_only(tmp_path):
    source = make_stage(tmp_path / "arm.usda")
    data = source.read_bytes()
    report = check_file(source, orders={"/Rig/Arm.xformOp:rotateZXY": "XZY"})
    assert report.needs_fix and report.reordered == (
        ("/Rig/Arm.xformOp:rotateZXY", "rotateZXY", "rotateXZY"),)
    [arm] = [op for op in report.ops if op.reordered_from]
    assert arm.attribute == "/Rig/Arm.xformOp:rotateXZY" and arm.reordered_from == "rotateZXY"
    assert source.read_bytes() == data
    with pytest.raises(ValueError, match="not a three-axis rotate op"):
        check_file(source, orders={"/Rig/Arm.xformOp:translate": "XZY"})


def test_in_place_reorder_then_nothing_more(tmp_path, capsys):
    source = make_stage(tmp_path / "arm.usda", "double")
    before = transforms(source)
    assert run(capsys, "fix", source, "--in-place", "--reorder", "auto")[0] == 0
    assert op_order(source, "/Rig/Arm") == ["xformOp:translate", "xformOp:rotateXZY"]
    after = transforms(source)
    assert max(np.abs(before[k] - after[k]).max() for k in before) <= 1e-12
    data = source.read_bytes()
    code, out, _ = run(capsys, "fix", source, "--in-place", "--reorder", "auto", "--json")
    assert code == 0 and "reordered" not in json.loads(out)[0]
    assert source.read_bytes() == data


def test_follow_references_keeps_the_order_with_a_warning(tmp_path, capsys):
    source = make_stage(tmp_path / "arm.usda")
    code, _, err = run(capsys, "check", source, "--follow-references", "--reorder", "auto")
    assert code == 0
    assert "--reorder is not applied with --follow-references" in err
    with pytest.raises(ValueError, match="not with follow_references"):
        check_file(source, follow_references=True,
                   orders={"/Rig/Arm.xformOp:rotateZXY": "XZY"})


def test_reorder_auto_takes_the_order_that_shows_least(tmp_path, capsys):
    """The forearm of test_bvh_reorder as a rotateXYZ op: farthest from lock, yet wobbling."""
    # Intrinsic ZYX (a, b, c) is extrinsic xyz (c, b, a): rotateXYZ reads Vec3 (x, y, z).
    angles = forearm()[:, ::-1]
    path = tmp_path / "forearm.usda"
    stage = Usd.Stage.CreateNew(str(path))
    op = UsdGeom.Xform.Define(stage, "/Rig/Forearm").AddRotateXYZOp(
        precision=UsdGeom.XformOp.PrecisionDouble)
    for time, value in enumerate(angles):
        op.Set(Gf.Vec3d(*map(float, value)), time)
    stage.Save()
    code, out, _ = run(capsys, "check", path, "--json")
    detail = json.loads(out)[0]["joint_details"][0]
    assert detail["lock_clearance"] == pytest.approx(9.0, abs=1e-6)  # the farthest order
    assert detail["worst_wobble_after"] > 6.5
    assert detail["advice"]["seq"] == "yxz" and detail["advice"]["advised"]  # ZXY intrinsic
    target = tmp_path / "out.usda"
    code, _, err = run(capsys, "fix", path, "-o", target, "--reorder", "auto")
    assert code == 0, err
    assert op_order(target, "/Rig/Forearm") == ["xformOp:rotateYXZ"]
    code, out, _ = run(capsys, "check", target, "--json")
    assert json.loads(out)[0]["joint_details"][0]["worst_wobble_after"] < 0.5
    assert run(capsys, "check", target, "--reorder", "auto")[0] == 0
    stage_in, stage_out = Usd.Stage.Open(str(path)), Usd.Stage.Open(str(target))
    for time in range(len(angles)):
        before = UsdGeom.Xformable(stage_in.GetPrimAtPath("/Rig/Forearm"))
        after = UsdGeom.Xformable(stage_out.GetPrimAtPath("/Rig/Forearm"))
        np.testing.assert_allclose(np.array(after.GetLocalTransformation(time)),
                                   np.array(before.GetLocalTransformation(time)), atol=1e-12)
