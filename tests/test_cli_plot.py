"""``eulerfilter plot`` through ``cli.main``, and the plotting module on plain arrays."""

from __future__ import annotations

import numpy as np
import pytest
from pictures import png_size

from eulerfilter.bvh import JointSpec, format_bvh, parse_bvh, repair
from eulerfilter.cli import main
from eulerfilter.commands.plot import joint_curves, most_changed
from eulerfilter.plot import INSTALL_HINT, JointCurves, frame_runs, plot_joints

ROOT = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
SKELETON = [
    JointSpec("Hips", None, (0, 90, 0), ROOT),
    JointSpec("Spine", "Hips", (0, 10, 0), ("Zrotation", "Yrotation", "Xrotation")),
    JointSpec("Elbow", "Spine", (10, 0, 0), ("Zrotation", "Xrotation"), end_site=(5, 0, 0)),
    JointSpec("Prop", "Hips", (0, 0, 5), (), end_site=(0, 0, 1)),
]


@pytest.fixture
def bvh(tmp_path):
    """A 60-frame file: the hips spin (360 wraps), the elbow wraps at 180, the spine is calm."""
    t = np.linspace(0, 1, 60)
    spin = (np.degrees(np.unwrap(np.radians(720 * t))) + 180) % 360 - 180
    values = np.column_stack([
        np.zeros(60), 90 + t, 100 * t, np.zeros(60), 5 * np.sin(6 * t), spin,
        10 * t, 88 * np.sin(3 * t), np.zeros(60),
        (160 + 60 * t + 180) % 360 - 180, np.zeros(60),
    ])
    path = tmp_path / "walk.bvh"
    path.write_text(format_bvh(SKELETON, values, 1 / 30))
    return path


def test_plot_writes_a_png(tmp_path, bvh, capsys):
    out = tmp_path / "hips.png"
    before = bvh.read_bytes()
    assert main(["plot", str(bvh), "--joint", "Hips", "-o", str(out)]) == 0
    width, height = png_size(out)  # a PNG (the signature is checked), one row: wide
    assert width > 2 * height
    assert bvh.read_bytes() == before  # the input is only read
    message = capsys.readouterr().out
    assert f"wrote {out}: Hips (ZXY)" in message
    assert "of 60 frames changed" in message


def test_plot_default_output_in_current_folder(tmp_path, bvh, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["plot", str(bvh), "--joint", "Elbow"]) == 0
    assert png_size(work / "walk-Elbow.png")[0] > 0


def test_joint_curves_match_the_repair(bvh):
    motion = parse_bvh(bvh.read_bytes())
    result = repair(motion)
    curves = joint_curves(result, 0)
    assert curves.labels == ("Zrotation", "Xrotation", "Yrotation")
    assert curves.changed.sum() == len(result.joints[0].changed_frames) > 0
    np.testing.assert_array_equal(curves.before, motion.values[:, 3:6])
    # Two rotation channels: whole-turn unwrapping only, order = the axis letters.
    elbow = joint_curves(result, 2)
    assert elbow.order == "ZX"
    assert np.abs(np.diff(elbow.after, axis=0)).max() < 10


def test_joint_without_rotations(tmp_path, bvh, capsys):
    assert main(["plot", str(bvh), "--joint", "Prop", "-o", str(tmp_path / "p.png")]) == 1
    assert "joint 'Prop' has no rotation channels" in capsys.readouterr().err


def test_missing_file(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "none.bvh"), "--joint", "Hips"]) == 1
    assert "none.bvh: No such file or directory" in capsys.readouterr().err


def test_malformed_bvh_names_file_and_line(tmp_path, bvh, capsys):
    lines = bvh.read_text().splitlines()
    lines[-3] = lines[-3] + " 1.0"
    bvh.write_text("\n".join(lines) + "\n")
    assert main(["plot", str(bvh), "--joint", "Hips", "-o", str(tmp_path / "p.png")]) == 1
    err = capsys.readouterr().err
    assert f"{bvh}:{len(lines) - 2}:" in err
    assert not (tmp_path / "p.png").exists()


@pytest.mark.slow
@pytest.mark.parametrize(("name", "signature"), [("c.png", b"\x89PNG"), ("c.svg", b"<?xml"),
                                               ("c.pdf", b"%PDF-")])
def test_any_matplotlib_format_into_new_folders(tmp_path, bvh, capsys, name, signature):
    out = tmp_path / "new" / "deeper" / name
    assert main(["plot", str(bvh), "--joint", "Hips", "-o", str(out)]) == 0
    assert out.read_bytes().startswith(signature)
    assert sorted(p.name for p in out.parent.iterdir()) == [name]  # no temporary file left


@pytest.mark.parametrize("name", ["curves.txt", "curves", "folder/"])
def test_output_that_is_no_picture_is_a_usage_error(tmp_path, bvh, capsys, name):
    assert main(["plot", str(bvh), "--joint", "Hips", "-o", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("eulerfilter plot: error: -o: ") and (".svg" in err or "folder" in err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.bvh"]


@pytest.mark.parametrize(("asked", "hint"), [("hips", "did you mean 'Hips'?"),
                                             ("Elbw", "did you mean 'Elbow'?"),
                                             ("Knee", "joints: Hips, Spine, Elbow, Prop")])
def test_wrong_joint_suggests_the_nearest_name(bvh, capsys, asked, hint):
    assert main(["plot", str(bvh), "--joint", asked, "-o", "x.png"]) == 1
    assert capsys.readouterr().err == (
        f"eulerfilter plot: error: {bvh}: no joint named {asked!r}; {hint}\n")


def test_two_inputs_show_the_plot_usage(bvh, capsys):
    assert main(["plot", str(bvh), str(bvh), "--joint", "Hips"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: eulerfilter plot ")
    assert f"eulerfilter plot: error: unrecognized arguments: {bvh}" in err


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


def test_without_a_joint_the_joints_fix_changes_most(tmp_path, bvh, capsys, drawn,
                                                      monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["plot", str(bvh)]) == 0
    assert png_size(tmp_path / "walk-rotations.png")[0] > 0
    assert capsys.readouterr().out.splitlines() == [
        "wrote walk-rotations.png: 3 curves",
        "  Hips (ZXY), 45 of 60 frames changed, 0 near gimbal lock",
        "  Spine (ZYX), 0 of 60 frames changed, 17 near gimbal lock",
        "  Elbow (ZX), 40 of 60 frames changed, 0 near gimbal lock"]
    assert [row.name for row in drawn[0]] == ["Hips", "Spine", "Elbow"]  # Prop: no rotations


def test_most_changed_keeps_the_few_that_change_most_in_file_order():
    def row(name, shift):
        before = np.zeros((4, 1))
        after = before.copy()
        after[4 - len(shift):, 0] = shift
        return JointCurves(name, "Z", before, after)

    rows = [row("A", [360]), row("B", []), row("C", [360, 360]), row("D", [720]),
            row("E", [360, 360, 360]), row("F", [-360])]
    assert [r.name for r in most_changed(rows, 3)] == ["C", "D", "E"]
    assert [r.name for r in most_changed(rows[:2], 4)] == ["A", "B"]


@pytest.mark.slow
def test_joint_globs_and_repeats(tmp_path, bvh, capsys, drawn):
    out = tmp_path / "p.png"
    assert main(["plot", str(bvh), "--joint", "E*", "--joint", "Hips", "-o", str(out)]) == 0
    assert [row.name for row in drawn[0]] == ["Hips", "Elbow"]  # file order, each once
    assert main(["plot", str(bvh), "--joint", "*", "-o", str(out)]) == 0
    assert [row.name for row in drawn[1]] == ["Hips", "Spine", "Elbow"]


@pytest.mark.slow
def test_plot_shows_what_fix_writes_with_limits(tmp_path, capsys, drawn):
    from test_limits_cli import KNEE_LIMITS, knee_beside_lock, write_motion

    from eulerfilter.bvh import read_bvh

    source = write_motion(tmp_path / "knee.bvh", ["LeftKnee"], knee_beside_lock()[:, None])
    (tmp_path / "limits.toml").write_text(KNEE_LIMITS)
    for options in ([], ["--limits", str(tmp_path / "limits.toml")], ["--range", "-180:180"]):
        fixed = tmp_path / "fixed.bvh"
        assert main(["fix", str(source), "-o", str(fixed), *options]) == 0
        assert main(["plot", str(source), "-o", str(tmp_path / "p.png"), *options]) == 0
        np.testing.assert_array_equal(drawn[-1][0].after, read_bvh(fixed).values)
    free, limited = drawn[0][0].after, drawn[1][0].after
    assert not np.array_equal(free, limited)  # the limits changed the answer, and it shows


def test_bad_limits_file_is_a_usage_error(tmp_path, bvh, capsys):
    (tmp_path / "limits.toml").write_text("[Knee]\nX = [170, -10]\n")
    code = main(["plot", str(bvh), "--limits", str(tmp_path / "limits.toml"), "-o",
                 str(tmp_path / "p.png")])
    assert code == 2
    assert "expected low <= high" in capsys.readouterr().err


def test_usd_file_is_not_read_as_bvh(tmp_path, capsys):
    pytest.importorskip("pxr")
    (tmp_path / "empty.usda").write_text("#usda 1.0\n")
    assert main(["plot", str(tmp_path / "empty.usda"), "-o", str(tmp_path / "p.png")]) == 1
    err = capsys.readouterr().err
    assert "no time-sampled rotate op" in err and "HIERARCHY" not in err


def test_without_matplotlib(tmp_path, bvh, capsys, monkeypatch):
    for name in ("matplotlib", "matplotlib.figure", "matplotlib.backends.backend_agg"):
        monkeypatch.setitem(__import__("sys").modules, name, None)  # import now fails
    assert main(["plot", str(bvh), "--joint", "Hips", "-o", str(tmp_path / "p.png")]) == 1
    err = capsys.readouterr().err
    assert INSTALL_HINT in err
    assert "pip install 'eulerfilter[plot]'" in err
    assert not (tmp_path / "p.png").exists()


def test_plot_joints_rows_and_markings(tmp_path):
    before = np.array([[170.0, 80, 0], [-175, 89, 0], [-160, 95, 0], [-150, 80, 0]])
    after = before.copy()
    after[1:, 0] += 360
    curves = JointCurves("J", "ZXY", before, after, near_lock=np.array([0, 1, 1, 0], bool))
    assert curves.changed.tolist() == [False, True, True, True]
    one, two = tmp_path / "one.png", tmp_path / "two.png"
    plot_joints([curves], one, title="one joint")
    plot_joints([curves, curves], two, title="two joints")
    assert png_size(two)[0] == png_size(one)[0]  # rows stack: same width, taller
    assert png_size(two)[1] > 1.5 * png_size(one)[1]


def test_plot_joints_needs_a_joint(tmp_path):
    with pytest.raises(ValueError, match="at least one joint"):
        plot_joints([], tmp_path / "x.png", title="none")


def test_frame_runs():
    assert frame_runs([True, True, False, True]) == [(0, 1), (3, 3)]
    assert frame_runs([]) == []


RED, GREEN, BLUE = "#d62728", "#2ca02c", "#1f77b4"  # X, Y, Z as in every animation package


@pytest.mark.slow
@pytest.mark.parametrize(("order", "colors"), [("ZXY", [BLUE, RED, GREEN]),
                                               ("XYZ", [RED, GREEN, BLUE]),
                                               ("YZX", [GREEN, BLUE, RED]),
                                               ("ZX", [BLUE, RED])])
def test_curves_take_their_axis_colour_whatever_their_place(tmp_path, order, colors):
    from matplotlib.colors import to_hex

    k = len(order)
    before = np.column_stack([np.linspace(170, 200, 5)] + [np.zeros(5)] * (k - 1))
    after = before.copy()
    before[3:, 0] -= 360  # a wrap: frames 3 and 4 change
    figure = plot_joints([JointCurves("J", order, before, after)], tmp_path / "c.png", title="t")
    left, right = figure.axes[:2]
    for ax in (left, right):
        assert [to_hex(line.get_color()) for line in ax.lines] == colors
        changed = [c for c in ax.collections if c.get_label() == "changed frames"]
        assert len(changed) == 1
        mark = to_hex(changed[0].get_facecolor()[0])
        assert mark not in (RED, GREEN, BLUE)
    assert left.get_ylim() == right.get_ylim()  # one y-range for both panels
    low, high = left.get_ylim()
    assert low < before.min() and high > after.max()  # both curves fit in it
    assert "(2 frames fix will change)" in left.get_title()
    assert "(2 of 5 frames changed)" in right.get_title()
