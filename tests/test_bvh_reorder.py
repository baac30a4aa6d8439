"""Other rotation orders for BVH joints (issue 19, item 3): reorder_joints, repair(orders=),
``fix/check/plot --reorder``, the advice ``check`` prints, and wobble in the reports."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import EXCERPT_DIR, REAL_NAMES
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from strategies import forearm, matrix_from_euler

from eulerfilter import recommend_order, reorder, unroll, wobble
from eulerfilter.bvh import (
    JointSpec,
    format_bvh,
    parse_bvh,
    read_bvh,
    reorder_joints,
    repair,
)
from eulerfilter.bvh.repair import WOBBLE_DEG
from eulerfilter.cli import main
from eulerfilter.repair import REAL_JUMP_DEG, advise_order, advises, rotation_change

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
ZXY = ("Zrotation", "Xrotation", "Yrotation")
ZYX = ("Zrotation", "Yrotation", "Xrotation")


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def matrices(motion, joint_index):
    """The joint's rotation matrices from the file's values (independent reference)."""
    joint = motion.joints[joint_index]
    return matrix_from_euler(motion.values[:, list(joint.rotation_columns)],
                             joint.seq, degrees=True)


def upper_arm(frames=200):
    """An arm raised past 80 degrees in ZXY (a chain Hips -> UpperArm_R), with a twist."""
    t = np.linspace(0, 1, frames)
    hips = np.stack([10 * np.sin(3 * t), 5 * t, np.zeros(frames)], -1)
    arm = np.stack([40 * np.sin(5 * t), 88 * np.sin(np.pi * t), 60 * np.cos(4 * t)], -1)
    return hips, arm


def write_arm(path, hips, arm, decimals=6):
    spec = [JointSpec("Hips", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition") + ZXY),
            JointSpec("UpperArm_R", 0, (0, 1, 0), ZXY, end_site=(0, 1, 0))]
    table = np.hstack([np.zeros((len(hips), 3)), hips, arm])
    path.write_text(format_bvh(spec, table, 1 / 30, decimals=decimals))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("name", REAL_NAMES)
def test_reorder_keeps_every_rotation_and_every_other_byte(name, order):
    motion = read_bvh(EXCERPT_DIR / name)
    chosen = [j for j in motion.joints if j.seq is not None][1::7]  # a spread of joints
    moved, done = reorder_joints(motion, {j.name: order for j in chosen})
    assert {d[0] for d in done} == {j.name for j in chosen if j.seq != order}
    assert all(new == order for _, _, new in done)
    for joint in motion.joints:
        after = moved.joints[joint.index]
        if joint.seq is None:
            continue
        error = np.abs(matrices(motion, joint.index) - matrices(moved, joint.index)).max()
        assert error < 1e-9
        assert after.seq == (order if joint in chosen else joint.seq)
    reordered = [c for j in chosen if j.seq != order for c in j.rotation_columns]
    others = [c for c in range(motion.channel_count) if c not in reordered]
    np.testing.assert_array_equal(moved.values[:, others], motion.values[:, others])
    # Every line but the reordered joints' CHANNELS lines and the frames is the same.
    old_lines, new_lines = motion.data.splitlines(), moved.data.splitlines()
    assert len(old_lines) == len(new_lines)
    header = len(old_lines) - motion.frame_count
    differ = [i for i in range(header) if old_lines[i] != new_lines[i]]
    assert len(differ) == len({j.name for j in chosen if j.seq != order})
    assert all(b"CHANNELS" in old_lines[i] for i in differ)
    if b"\r\n" in motion.data:
        assert moved.data.count(b"\r\n") == motion.data.count(b"\r\n")


@settings(max_examples=30, deadline=None)
@given(angles=arrays(np.float64, (6, 3), elements=st.floats(-720, 720, allow_nan=False,
                                                          width=32)),
       old=st.sampled_from(ORDERS), new=st.sampled_from(ORDERS),
       decimals=st.integers(0, 6))
def test_reorder_any_values_and_style(angles, old, new, decimals):
    spec = [JointSpec("J", None, (0, 0, 0), tuple(f"{a}rotation" for a in old))]
    text = format_bvh(spec, angles, 0.1, decimals=decimals)
    motion = parse_bvh(text)
    moved, done = reorder_joints(motion, {"J": new})
    assert moved.joints[0].seq == new
    assert done == ((("J", old, new),) if old != new else ())
    np.testing.assert_allclose(matrices(moved, 0), matrices(motion, 0), atol=1e-9, rtol=0)
    if old != new:  # frame 0 canonical, then each frame nearest the one before
        assert abs(moved.values[0]).max() <= 180 + 1e-9
        # (At exact gimbal lock a - s*c is free: values rounded to the text's decimals may
        # bump it, and unroll evens it out; the rotations are compared above.)
        off_lock = np.abs(np.abs(moved.values[:, 1]) - 90.0) > 1e-7
        np.testing.assert_allclose(moved.values[off_lock],
                                   unroll(moved.values, new, degrees=True)[off_lock],
                                   atol=1e-9)


def test_reorder_errors():
    motion = parse_bvh("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 2 Zrotation Xrotation\n"
                       "}\nMOTION\nFrames: 1\nFrame Time: 1\n0 0\n")
    with pytest.raises(ValueError, match="fewer than three"):
        reorder_joints(motion, {"A": "XYZ"})
    with pytest.raises(ValueError, match="no joint named 'B'"):
        reorder_joints(motion, {"B": "XYZ"})
    with pytest.raises(ValueError, match="three different axes"):
        reorder_joints(motion, {"A": "XYX"})


def test_repair_with_orders_advice_and_idempotence(tmp_path):
    hips, arm = upper_arm()
    motion = read_bvh(write_arm(tmp_path / "arm.bvh", hips, arm))
    plain = repair(motion)
    report = plain.joints[1]
    assert report.lock_clearance == pytest.approx(2.0, abs=0.05)
    assert report.advised and report.advice[0] != "ZXY" and report.advice[1] > 30
    assert not plain.joints[0].advised and plain.joints[0].advice is None  # far from lock
    result = repair(motion, orders={"UpperArm_R": report.advice[0]})
    assert result.needs_fix and result.reordered == (("UpperArm_R", "ZXY", report.advice[0]),)
    assert result.joints[1].reordered_from == "ZXY" and result.source is motion
    assert result.changed[1:, list(motion.joints[1].rotation_columns)].any(axis=1).all()
    assert not result.changed[:, list(motion.joints[0].columns)].any()
    written = parse_bvh(result.data)
    assert written.joints[1].seq == report.advice[0]
    np.testing.assert_allclose(matrices(written, 1), matrices(motion, 1), atol=1e-8, rtol=0)
    again = repair(written, orders={"UpperArm_R": report.advice[0]})
    assert not again.needs_fix and again.reordered == ()
    assert not again.joints[1].advised


def test_reports_measure_wobble_before_and_after():
    text = ("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n"
            "}\nMOTION\nFrames: 4\nFrame Time: 0.01\n170 10 0\n-175 10 0\n-170 10 0\n"
            "-165 10 0\n")
    result = repair(parse_bvh(text))
    joint = result.joints[0]
    expected = wobble(result.original.values, "ZYX", degrees=True).max()
    assert joint.worst_wobble_before == pytest.approx(expected) == pytest.approx(180.0)
    assert joint.worst_wobble_after < 1e-9


def test_check_prints_advice_and_fix_reorder_auto_passes_check(tmp_path, capsys):
    hips, arm = upper_arm()
    source = write_arm(tmp_path / "arm.bvh", hips, arm)
    code, out, _ = run(capsys, "check", source)
    assert code == 0  # a clean curve: the advice is information
    line = next(row for row in out.splitlines() if row.strip().startswith("order"))
    assert "UpperArm_R: ZXY comes within 2.0 deg of lock;" in line
    assert "stays" in line
    code, out, _ = run(capsys, "check", source, "--json")
    data = json.loads(out)[0]
    arm_json = next(j for j in data["joint_details"] if j["name"] == "UpperArm_R")
    assert arm_json["advice"]["advised"] is True and data["advised_joints"] == ["UpperArm_R"]
    assert "worst_wobble_before" in data and "worst_wobble_after" in arm_json
    assert set(data["worst_wobble_per_joint"]) == {"Hips", "UpperArm_R"}
    assert data["worst_wobble_per_joint"]["UpperArm_R"][1] == arm_json["worst_wobble_after"]
    fixed = tmp_path / "fixed.bvh"
    code, out, _ = run(capsys, "fix", source, "-o", fixed, "--reorder", "auto")
    assert code == 0
    assert run(capsys, "check", fixed, "--reorder", "auto")[0] == 0
    assert run(capsys, "check", fixed)[0] == 0
    written = read_bvh(fixed)
    assert written.joints[1].seq == arm_json["advice"]["seq"]
    assert written.joints[0].seq == "ZXY"
    np.testing.assert_allclose(matrices(written, 1), matrices(read_bvh(source), 1), atol=1e-8,
                               rtol=0)
    assert run(capsys, "check", source, "--reorder", "auto")[0] == 1  # it needs the fix


def test_reorder_by_glob_and_unmatched_pattern(tmp_path, capsys):
    hips, arm = upper_arm(60)
    source = write_arm(tmp_path / "arm.bvh", hips, arm)
    fixed = tmp_path / "fixed.bvh"
    code, _, err = run(capsys, "fix", source, "-o", fixed, "--reorder", "*Arm*=yzx",
                       "--reorder", "*leg=XYZ", "--json")
    assert code == 0
    assert "--reorder '*leg' matches no joint" in err
    assert read_bvh(fixed).joints[1].seq == "YZX"
    code, out, _ = run(capsys, "check", fixed, "--reorder", "*Arm*=YZX", "--json")
    assert code == 0 and json.loads(out)[0]["reordered"] == []
    code, _, err = run(capsys, "fix", source, "-o", fixed, "--reorder", "Hips")
    assert code == 2 and "JOINT=ORDER" in err


@pytest.mark.slow
def test_plot_reorder_draws_the_new_order(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    hips, arm = upper_arm(60)
    source = write_arm(tmp_path / "arm.bvh", hips, arm)
    code, out, _ = run(capsys, "plot", source, "--joint", "UpperArm_R", "--reorder",
                       "UpperArm_R=XZY", "-o", tmp_path / "arm.png")
    assert code == 0
    assert "UpperArm_R (was ZXY) (XZY)" in out
    assert (tmp_path / "arm.png").stat().st_size > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", REAL_NAMES)
def test_reorder_auto_on_real_mocap(name):
    """Advised joints reordered: no worse wobble, fewer winding joints, every rotation kept."""
    motion = read_bvh(EXCERPT_DIR / name)
    plain = repair(motion)
    orders = {r.name: r.advice[0] for r in plain.joints if r.advised}
    result = repair(motion, orders=orders)
    assert sum(r.winds for r in result.joints) <= sum(r.winds for r in plain.joints)
    for index, (before, after) in enumerate(zip(plain.joints, result.joints, strict=True)):
        assert after.worst_wobble_after <= max(before.worst_wobble_after, WOBBLE_DEG) + 1e-6
        if after.seq is not None:
            error = np.abs(matrices(motion, index) - matrices(result.motion, index)).max()
            assert error < 1e-8
    assert not any(r.advised for r in repair(result.motion).joints)  # nothing left to advise


def test_usd_check_reports_wobble_and_advice(tmp_path, capsys):
    pytest.importorskip("pxr")
    from pxr import Usd, UsdGeom

    path = tmp_path / "arm.usda"
    stage = Usd.Stage.CreateNew(str(path))
    op = UsdGeom.Xform.Define(stage, "/Rig/Arm").AddRotateZXYOp()
    t = np.linspace(0, 1, 60)
    for i in range(60):  # Vec3 (x, y, z); rotateZXY reads (z, x, y): x is the middle angle
        op.Set((float(88 * np.sin(np.pi * t[i])), float(60 * np.cos(4 * t[i])),
                float(40 * np.sin(5 * t[i]))), i)
    stage.Save()
    code, out, err = run(capsys, "check", path)
    assert code == 0
    assert "/Rig/Arm.xformOp:rotateZXY: zxy comes within 2.0 deg of lock; xzy stays" in out
    assert "fix --reorder auto gives each op the order advised" in out
    code, out, err = run(capsys, "check", path, "--reorder", "auto")  # tests/test_usd_reorder.py
    assert code == 1 and "1 attribute to reorder" in out and err == ""
    code, out, _ = run(capsys, "check", path, "--json")
    detail = json.loads(out)[0]["joint_details"][0]
    assert detail["advice"]["seq"] == "xzy" and detail["advice"]["advised"] is True
    assert detail["worst_wobble_before"] < 1
    assert detail["lock_clearance"] == pytest.approx(2.03, abs=0.01)


def test_check_reorder_says_which_joints_it_would_reorder(tmp_path, capsys):
    hips, arm = upper_arm(60)
    source = write_arm(tmp_path / "arm.bvh", hips, arm)
    code, out, _ = run(capsys, "check", source, "--reorder", "UpperArm_R=XZY")
    assert code == 1
    assert out.splitlines()[0] == f"{source}: NEEDS FIX: 1 joint to reorder"
    assert "  reorder    UpperArm_R: ZXY -> XZY (every rotation kept)" in out


def write_forearm(path):
    arm = forearm()
    spec = [JointSpec("Hips", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition") + ZYX),
            JointSpec("Forearm", 0, (0, 1, 0), ZYX, end_site=(0, 1, 0))]
    table = np.hstack([np.zeros((len(arm), 6)), arm])
    path.write_text(format_bvh(spec, table, 1 / 30, decimals=6))
    return path


def test_auto_takes_the_order_that_shows_least_not_the_one_farthest_from_lock(tmp_path, capsys):
    source = write_forearm(tmp_path / "forearm.bvh")
    motion = read_bvh(source)
    angles = motion.values[:, list(motion.joints[1].rotation_columns)]
    assert recommend_order(angles, "ZYX", degrees=True).seq == "ZYX"  # farthest from lock
    report = repair(motion).joints[1]
    assert report.lock_clearance == pytest.approx(9.0, abs=1e-3)
    assert report.worst_wobble_after == pytest.approx(wobble(angles, "ZYX", degrees=True).max())
    assert report.worst_wobble_after > 6.5  # the file is continuous: the repair keeps it
    assert report.advised and report.advice[0] == "ZXY"
    read = dict(report.advice_wobbles)
    assert set(read) == set(ORDERS) and next(iter(read)) == "ZYX"  # every order was read
    assert read["ZYX"] == pytest.approx(report.worst_wobble_after, abs=1e-5)
    assert read["ZXY"] < 0.5
    _, text, _ = run(capsys, "check", source)
    # check says why: what each order shows between keys, not only its distance from lock
    [line] = [line for line in text.splitlines() if line.lstrip().startswith("order")]
    assert f"ZYX wobbles {read['ZYX']:.1f} deg; ZXY {read['ZXY']:.1f} deg" in line, line
    fixed = tmp_path / "fixed.bvh"
    code, _, _ = run(capsys, "fix", source, "-o", fixed, "--reorder", "auto")
    assert code == 0
    written = read_bvh(fixed)
    assert written.joints[1].seq == "ZXY" and written.joints[0].seq == "ZYX"
    new = written.values[:, list(written.joints[1].rotation_columns)]
    assert wobble(new, "ZXY", degrees=True).max() < 0.5
    # Hand-checked: the spin is ZXY's middle angle alone, (0, 28 k, 81) (the input's six
    # decimals move it by about 1e-6).
    spin = np.stack([np.zeros(7), np.arange(7) * 28.0, np.full(7, 81.0)], -1)
    np.testing.assert_allclose(new[:7], spin, rtol=0, atol=1e-5)
    np.testing.assert_allclose(matrices(written, 1), matrices(motion, 1), atol=1e-8, rtol=0)
    assert run(capsys, "check", fixed, "--reorder", "auto")[0] == 0  # not advised back


def test_advice_reads_other_orders_only_where_needed():
    arm = forearm()
    failing = advise_order(arm, "ZYX", degrees=True)
    assert failing.seq == "ZXY" and set(failing.wobbles) == set(ORDERS)
    assert advises((failing.seq, failing.clearance), failing.current, "ZYX",
                   wobbles=failing.wobbles)
    assert not advises((failing.seq, failing.clearance), failing.current, "ZYX")  # by lock
    # In ZXY the joint shows nothing; ZYX stays 9 degrees farther from lock, but would
    # wobble: read once, it is not advised (so fix --reorder auto is its own fixed point).
    zxy = unroll(reorder(arm, "ZYX", "ZXY", degrees=True), "ZXY", degrees=True)
    kept = advise_order(zxy, "ZXY", degrees=True)
    assert recommend_order(zxy, "ZXY", degrees=True).seq == "ZYX"
    assert kept.seq == "ZXY" and list(kept.wobbles) == ["ZXY", "ZYX"]
    assert kept.wobbles["ZYX"] > WOBBLE_DEG > kept.wobbles["ZXY"]
    assert not advises((kept.seq, kept.clearance), kept.current, "ZXY", wobbles=kept.wobbles)
    # Far from lock and smooth: nothing is read, lock clearance alone (recommend_order).
    hips, _ = upper_arm()
    calm = advise_order(hips, "ZXY", degrees=True)
    assert calm.wobbles is None and calm == recommend_order(hips, "ZXY", degrees=True)


def steps_over_bar(values, seq, threshold=REAL_JUMP_DEG):
    """Wobble of every step where the rotation moves at most ``threshold`` (real jumps aside)."""
    moves = rotation_change(values[:-1], values[1:], seq, degrees=True)
    return wobble(values, seq, degrees=True)[moves <= threshold]


@pytest.mark.slow
@pytest.mark.parametrize("name", REAL_NAMES)
def test_reorder_auto_leaves_no_joint_winding_or_wobbling_on_the_full_takes(shared_bvh_dir,
                                                                           name):
    """Issue 19, item 3: after fix --reorder auto no joint winds, no step wobbles over 5."""
    motion = read_bvh(shared_bvh_dir / name)
    plain = repair(motion)
    orders = {r.name: r.advice[0] for r in plain.joints if r.advised}
    result = repair(motion, orders=orders)
    written = parse_bvh(result.data)
    for joint, report in zip(written.joints, result.joints, strict=True):
        if joint.seq is None:
            continue
        values = written.values[:, list(joint.rotation_columns)]
        assert steps_over_bar(values, joint.seq).max(initial=0.0) <= WOBBLE_DEG, joint.name
        assert not report.winds, joint.name
        error = np.abs(matrices(motion, joint.index) - matrices(written, joint.index)).max()
        assert error < 1e-8
    assert not any(r.advised for r in repair(written).joints)  # nothing left to advise
    if name == "cmu_iclone_005_06.bvh":  # the joint the lock-clearance rule left at 6.3 deg
        index = next(j.index for j in motion.joints if j.name == "CC_Base_R_Upperarm")
        before = plain.joints[index]
        assert before.advice_wobbles[0] == ("ZYX", pytest.approx(6.30, abs=0.01))
        assert written.joints[index].seq == "XZY"
        values = written.values[:, list(written.joints[index].rotation_columns)]
        assert steps_over_bar(values, "XZY").max() == pytest.approx(0.35, abs=0.01)


# --- One advice sentence: check's text, the report page and the CSV (review A) -------------

def write_flagged(path, name, seq_channels, angles):
    """A file of Hips (one flipped frame: the file is flagged, so the page has its section)
    and one joint ``name`` keyed with ``angles`` in ``seq_channels``."""
    hips = np.zeros((len(angles), 3))
    hips[5] = (180.0, 180.0, 180.0)  # ZYX (0, 0, 0) on the other branch: a flip
    spec = [JointSpec("Hips", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition") + ZYX),
            JointSpec(name, 0, (0, 1, 0), seq_channels, end_site=(0, 1, 0))]
    table = np.hstack([np.zeros((len(angles), 3)), hips, angles])
    path.write_text(format_bvh(spec, table, 1 / 30, decimals=6))
    return path


def advice_everywhere(capsys, tmp_path, source, joint):
    """(check's order sentence, the CSV's advice, the page) for ``joint`` of ``source``."""
    import csv
    import html
    import io

    _, text, _ = run(capsys, "check", source)
    [line] = [line for line in text.splitlines() if line.startswith(f"  order      {joint}:")]
    sentence = line.split(f"{joint}: ", 1)[1]
    run(capsys, "check", source, "--report", tmp_path / "r.csv")
    rows = list(csv.DictReader(io.StringIO((tmp_path / "r.csv").read_text(), newline="")))
    [row] = [r for r in rows if r["joint"] == joint]
    run(capsys, "check", source, "--report", tmp_path / "r.html")
    page = (tmp_path / "r.html").read_text()
    return sentence, row, page, html.escape(f"{joint}: {sentence}")


def test_check_page_and_csv_give_the_same_reason_for_a_wobble_ranked_order(tmp_path, capsys):
    source = write_flagged(tmp_path / "forearm.bvh", "Forearm", ZYX, forearm())
    sentence, row, page, item = advice_everywhere(capsys, tmp_path, source, "Forearm")
    assert sentence.startswith("ZYX wobbles ") and "ZXY" in sentence, sentence
    assert "from lock" in sentence and "comes near" not in page
    assert row["advice"] == sentence
    assert f"<li>{item}</li>" in page


def test_check_page_and_csv_give_the_same_reason_for_a_clearance_ranked_order(tmp_path,
                                                                              capsys):
    _, arm = upper_arm()
    source = write_flagged(tmp_path / "arm.bvh", "UpperArm_R", ZXY, arm)
    sentence, row, page, item = advice_everywhere(capsys, tmp_path, source, "UpperArm_R")
    assert sentence.startswith("ZXY comes within ") and sentence.endswith(" deg away"), sentence
    assert row["advice"] == sentence
    assert f"<li>{item}</li>" in page


# --- The rule is a fixed point, the text never contradicts itself (review B) ---------------

def rough_take(seed, frames, joints):
    """ZYX degrees (frames, joints, 3): smooth walks through near-lock stretches, with many
    real jumps (a new random rotation), every frame on a random branch and random turns."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    takes = []
    for _ in range(joints):
        steps = Rotation.from_rotvec(rng.normal(scale=np.radians(6), size=(frames, 3)))
        walk = [Rotation.random(random_state=rng)]
        for f in range(1, frames):
            if rng.random() < 0.25:  # a real jump
                walk.append(Rotation.random(random_state=rng))
            else:
                walk.append(steps[f] * walk[-1])
        zyx = Rotation.concatenate(walk).as_euler("ZYX", degrees=True)
        start = rng.integers(0, frames // 2)
        stretch = slice(start, start + frames // 3)  # near lock: Y within a few degrees of 90
        zyx[stretch, 1] = np.sign(zyx[stretch, 1] + 1e-9) * rng.uniform(84, 89.9,
                                                                       len(zyx[stretch]))
        other = rng.random(frames) < 0.4  # the other branch, then whole turns
        zyx[other] = zyx[other] + [180.0, 0, 180.0]
        zyx[other, 1] = 180.0 - zyx[other, 1]
        zyx += 360.0 * rng.integers(-1, 2, size=(frames, 3))
        takes.append(zyx)
    return np.stack(takes, 1)


def write_rough(path, take):
    frames, joints, _ = take.shape
    spec = [JointSpec(f"J{j}", j - 1 if j else None, (0, 1, 0), ZYX,
                      end_site=(0, 1, 0) if j == joints - 1 else None) for j in range(joints)]
    path.write_text(format_bvh(spec, take.reshape(frames, -1), 1 / 30, decimals=4))
    return path


@settings(max_examples=25)
@given(st.integers(0, 2**32 - 1), st.integers(20, 90), st.integers(1, 3))
def test_reorder_auto_is_a_fixed_point_on_takes_with_many_real_jumps(seed, frames, joints):
    import contextlib
    import io
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder, contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()):
        tmp = Path(folder)
        source = write_rough(tmp / "take.bvh", rough_take(seed, frames, joints))
        assert main(["fix", str(source), "--reorder", "auto", "-o", str(tmp / "a.bvh")]) == 0
        assert main(["check", str(tmp / "a.bvh"), "--reorder", "auto"]) == 0
        assert main(["fix", str(tmp / "a.bvh"), "--reorder", "auto",
                     "-o", str(tmp / "b.bvh")]) == 0
        assert (tmp / "b.bvh").read_bytes() == (tmp / "a.bvh").read_bytes()


_SHOWN = r"([XYZ]{3}) (\d+\.\d) deg( and winds)?"


def claims_hold(sentence):
    """Check what an advice sentence claims against its own numbers; return its kind."""
    import re

    mine = re.match(r"([XYZ]{3}) wobbles (\d+\.\d) deg( and its outer angles wind past 1\.5 "
                    r"turns)?; ", sentence)
    others = [(o, float(w), bool(winds)) for o, w, winds in re.findall(_SHOWN, sentence)]
    if mine:
        own = (bool(mine.group(3)), float(mine.group(2)))
        assert own[0] or own[1] >= WOBBLE_DEG, sentence  # it shows something
        rest = sentence[mine.end():]
        if rest.startswith("no order shows less ("):
            assert others and all((winds, w) >= own for _, w, winds in others), sentence
            return "kept"
        [(_, w, winds)] = [item for item in others if item[0] != mine.group(1)]
        assert (winds, w) <= own, sentence  # the order named better shows no more
        return "advised"
    if "the orders farther from it would show more between keys (" in sentence:
        assert others and all(winds or w >= WOBBLE_DEG for _, w, winds in others), sentence
        return "farther refused"
    assert " comes within " in sentence and " deg of lock" in sentence, sentence
    return "lock"


@settings(max_examples=25)
@given(st.integers(0, 2**32 - 1), st.integers(20, 90), st.integers(1, 3))
def test_the_advice_text_never_contradicts_itself(seed, frames, joints):
    from eulerfilter.commands.report import summarize
    from eulerfilter.commands.text import advice_sentence

    motion = parse_bvh(format_bvh(
        [JointSpec(f"J{j}", j - 1 if j else None, (0, 1, 0), ZYX) for j in range(joints)],
        rough_take(seed, frames, joints).reshape(frames, -1), 1 / 30, decimals=4))
    for joint in summarize(repair(motion), "take.bvh").joint_details:
        sentence = advice_sentence(joint)
        if sentence is not None:
            claims_hold(sentence)


def test_the_reported_contradiction_is_gone():
    # The review's t13 line: "ZYX wobbles 179.7 deg; no order shows less (... ZXY 112.3
    # deg)": ZXY winds there, which the sentence now says.
    from eulerfilter.commands.report import JointSummary
    from eulerfilter.commands.text import advice_sentence

    joint = JointSummary("J2", "ZYX", (), (), (), (), 0, 1.0, 1.0, worst_wobble_before=180.0,
                         worst_wobble_after=179.7, lock_clearance=1.0, advice=("ZYX", 1.0),
                         advised=False, advice_wobbles=(("ZYX", 179.7), ("ZXY", 112.3)),
                         advice_winding=("ZXY",))
    sentence = advice_sentence(joint)
    assert sentence == "ZYX wobbles 179.7 deg; no order shows less (ZXY 112.3 deg and winds)"
    assert claims_hold(sentence) == "kept"
