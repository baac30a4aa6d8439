"""eulerfilter.bvh parsing and writing: channel order -> seq, layouts, byte-identical round trips,
malformed files with their line numbers, and fuzzed text."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import REAL_NAMES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eulerfilter import euler_to_matrix
from eulerfilter.bvh import (
    BvhError,
    JointSpec,
    bvh_bytes,
    channels_to_seq,
    format_bvh,
    parse_bvh,
    read_bvh,
    render_bvh,
    write_bvh,
)

ORDERS = ["".join(p) for p in itertools.permutations("XYZ")]


def elementary(axis: str, degrees: float) -> np.ndarray:
    """The rotation matrix about one coordinate axis, written out by hand."""
    c, s = np.cos(np.deg2rad(degrees)), np.sin(np.deg2rad(degrees))
    return {
        "X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def one_joint(channels: str, rows: list[str], frames: int | None = None) -> str:
    count = len(channels.split())
    return (
        "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
        f"\tCHANNELS {count} {channels}\n\tEnd Site\n\t{{\n\t\tOFFSET 0 1 0\n\t}}\n}}\n"
        f"MOTION\nFrames: {len(rows) if frames is None else frames}\nFrame Time: 0.01\n"
        + "".join(row + "\n" for row in rows)
    )


def test_zxy_channels_match_a_hand_computed_frame():
    motion = parse_bvh(one_joint("Zrotation Xrotation Yrotation", ["30 -40 75"]))
    joint = motion.joints[0]
    assert joint.seq == "ZXY"
    angles = motion.values[0, list(joint.rotation_columns)]
    by_hand = elementary("Z", 30) @ elementary("X", -40) @ elementary("Y", 75)
    np.testing.assert_allclose(euler_to_matrix(angles, joint.seq, degrees=True), by_hand,
                               atol=1e-15)


@pytest.mark.parametrize("order", ORDERS)
def test_each_tait_bryan_order_is_the_channel_product(order):
    channels = " ".join(f"{axis}rotation" for axis in order)
    motion = parse_bvh(one_joint(f"Xposition Yposition Zposition {channels}",
                                 ["1 2 3 12.5 -33.25 160"]))
    joint = motion.joints[0]
    assert joint.seq == order and joint.rotation_columns == (3, 4, 5)
    a, b, c = motion.values[0, 3:]
    by_hand = elementary(order[0], a) @ elementary(order[1], b) @ elementary(order[2], c)
    np.testing.assert_allclose(euler_to_matrix([a, b, c], joint.seq, degrees=True), by_hand,
                               atol=1e-15)


@pytest.mark.parametrize(
    ("channels", "seq"),
    [
        (["Zrotation", "Xrotation", "Yrotation"], "ZXY"),
        (["Xposition", "Yrotation", "Zposition", "Xrotation", "Zrotation"], "YXZ"),
        (["Yrotation", "Xrotation"], None),
        (["Xposition"], None),
    ],
)
def test_channels_to_seq(channels, seq):
    assert channels_to_seq(channels) == seq


MIXED = """HIERARCHY
ROOT Root
{
  OFFSET 0 0 0
  CHANNELS 6 Zrotation Xposition Xrotation Yposition Yrotation Zposition
  JOINT Spine
  {
    OFFSET 0 1 0
    CHANNELS 5 Xposition Yposition Zposition Yrotation Xrotation
    JOINT Head
    {
      OFFSET 0 1 0
      CHANNELS 3 Xrotation Yrotation Zrotation
      End Site
      {
        OFFSET 0 1 0
      }
    }
  }
  JOINT Tail
  {
    OFFSET 0 -1 0
    CHANNELS 1 Zrotation
  }
}
MOTION
Frames: 2
Frame Time: 0.033333
1 2 3 4 5 6 7 8 9 10 11 12 13 14 15
-1 -2 -3 -4 -5 -6 -7 -8 -9 -10 -11 -12 -13 -14 -15
"""


def test_mixed_layout_columns_orders_and_positions_on_non_root_joints():
    motion = parse_bvh(MIXED)
    root, spine, head, tail = motion.joints
    assert (root.seq, spine.seq, head.seq, tail.seq) == ("ZXY", None, "XYZ", None)
    assert root.rotation_columns == (0, 2, 4) and root.position_columns == (1, 3, 5)
    assert spine.position_columns == (6, 7, 8) and spine.rotation_columns == (9, 10)
    assert head.rotation_columns == (11, 12, 13) and tail.rotation_columns == (14,)
    assert (spine.parent, head.parent, tail.parent) == (0, 1, 0)
    assert head.end_site == (0.0, 1.0, 0.0)
    np.testing.assert_array_equal(motion.values[1], -np.arange(1, 16))
    assert motion.frame_time == pytest.approx(0.033333)


@pytest.mark.parametrize(
    ("frames_line", "time_line"),
    [("Frames: 2", "Frame Time: 0.01"), ("Frames:2", "Frame Time:.01"),
     ("Frames:\t\t2  ", "Frame   Time :\t1e-2"), ("  frames :  2", "FRAME TIME: 0.0100")],
)
@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_motion_header_spellings_and_line_endings(frames_line, time_line, newline):
    text = newline.join(["HIERARCHY", "ROOT A", "{", "\tOFFSET 0 0 0",
                         "    CHANNELS 3 Zrotation Yrotation Xrotation", "}", "MOTION",
                         frames_line, time_line, ".5 -.25 5.1072e-06 ", "+1. 2E+1\t-0", ""])
    motion = parse_bvh(text.encode())
    assert motion.frame_count == 2 and motion.frame_time == pytest.approx(0.01)
    np.testing.assert_array_equal(motion.values, [[0.5, -0.25, 5.1072e-06], [1.0, 20.0, 0.0]])
    assert motion.newline == newline
    assert render_bvh(motion) == text


def test_blank_lines_in_the_table_and_no_final_newline():
    motion = parse_bvh(one_joint("Zrotation", ["1", "", "  ", "2"], frames=2).rstrip("\n"))
    np.testing.assert_array_equal(motion.values[:, 0], [1.0, 2.0])
    assert list(motion.frame_lines) == [14, 17]


def test_byte_order_mark_is_accepted_and_kept():
    text = "\ufeff" + one_joint("Zrotation", ["7"])
    motion = parse_bvh(text)
    assert motion.values[0, 0] == 7.0 and bvh_bytes(motion).startswith(b"\xef\xbb\xbf")


def test_zero_frames():
    motion = parse_bvh(one_joint("Zrotation Xrotation Yrotation", []))
    assert motion.values.shape == (0, 3) and motion.frame_count == 0


@pytest.mark.parametrize("name", REAL_NAMES)
def test_real_files_round_trip_byte_for_byte(real_bvh, name, tmp_path):
    original = real_bvh.path(name).read_bytes()
    motion = read_bvh(real_bvh.path(name))
    assert bvh_bytes(motion) == original
    write_bvh(motion, tmp_path / name)
    assert (tmp_path / name).read_bytes() == original
    assert all(j.seq == "ZYX" for j in motion.joints)


def test_real_file_facts_from_the_readme(shared_bvh_dir):
    """The README's counts: joints, frames, frame time spellings, CRLF."""
    cgspeed = read_bvh(shared_bvh_dir / "cmu_cgspeed_01_01.bvh")
    crlf = read_bvh(shared_bvh_dir / "cmu_crlf_02_01.bvh")
    iclone = read_bvh(shared_bvh_dir / "cmu_iclone_002_05.bvh")
    assert (len(cgspeed.joints), cgspeed.frame_count) == (31, 2752)
    assert cgspeed.frame_time == 0.0083333
    assert (len(crlf.joints), crlf.frame_count, crlf.newline) == (31, 343, "\r\n")
    assert (len(iclone.joints), iclone.frame_count, iclone.frame_time) == (100, 927, 0.016667)
    assert sum(j.end_site is not None for j in iclone.joints) == 41
    assert cgspeed.joints[0].position_columns == (0, 1, 2)


def test_values_are_read_only():
    motion = parse_bvh(one_joint("Zrotation", ["1"]))
    with pytest.raises(ValueError):
        motion.values[0, 0] = 2.0


GOOD = one_joint("Xposition Yposition Zposition Zrotation Xrotation Yrotation",
                 ["0 0 0 10 20 30", "0 0 0 11 21 31", "0 0 0 12 22 32"])


def _replace_line(text: str, line: int, new: str | None) -> str:
    lines = text.split("\n")
    if new is None:
        del lines[line - 1]
    else:
        lines[line - 1] = new
    return "\n".join(lines)


MALFORMED = {
    # name: (text, line, words in the message); lines: 5 CHANNELS, 11 MOTION, 14-16 frames
    "truncated": ("\n".join(GOOD.split("\n")[:-3]) + "\n", 15, "ends after 1 of the 3"),
    "cut mid-line": (GOOD[: GOOD.rindex("22")], 16, "expected 6 values"),
    "too few values": (_replace_line(GOOD, 15, "0 0 0 11 21"), 15, "got 5"),
    "too many values": (_replace_line(GOOD, 16, "0 0 0 12 22 32 1"), 16, "got 7"),
    "unknown channel": (GOOD.replace("Xrotation", "Wrotation"), 5, "unknown channel"),
    "missing Frame Time": (_replace_line(GOOD, 13, None), 13, "Frame Time"),
    "non-number": (_replace_line(GOOD, 14, "0 0 0 10 abc 30"), 14, "'abc'"),
    "two dots": (_replace_line(GOOD, 15, "0 0 0 1.1.1 21 31"), 15, "'1.1.1'"),
    "nan": (_replace_line(GOOD, 14, "0 0 0 nan 20 30"), 14, "'nan'"),
    "huge": (_replace_line(GOOD, 14, "0 0 0 1e999 20 30"), 14, "finite"),
    "two extra frames": (GOOD + "0 0 0 1 2 3\n" * 2, 18, "more frames"),
    "missing brace": (GOOD.replace("}\nMOTION", "MOTION"), 10, "'}' is missing"),
    "channel count": (GOOD.replace("CHANNELS 6", "CHANNELS 7"), 5, "declares 7"),
    "duplicate channel": (GOOD.replace("Xposition", "Zrotation"), 5, "twice"),
    "bad frame count": (GOOD.replace("Frames: 3", "Frames: three"), 12, "whole number"),
    "no MOTION": (GOOD[: GOOD.index("MOTION")], 10, "no MOTION"),
    "not BVH": ("hello\nworld\nMOTION\n", 1, "not a BVH file (no HIERARCHY)"),
    "empty": ("", 1, "not a BVH file (no HIERARCHY)"),
    "blank": ("\n\r\n  \n", 1, "not a BVH file (no HIERARCHY)"),
    "binary": (bytes(range(256)) * 4, 1, "not a BVH file (no HIERARCHY)"),
    "text": ("Dear reader,\nthis is a letter.\n", 1, "not a BVH file (no HIERARCHY)"),
    "motion first": ("MOTION\nFrames: 0\nFrame Time: 1\n", 1, "not a BVH file (no HIERARCHY)"),
    "bad offset": (GOOD.replace("OFFSET 0 0 0", "OFFSET 0 x 0"), 4, "in the OFFSET"),
    "stray keyword": (GOOD.replace("\tEnd Site", "\tScale 2\n\tEnd Site"), 6, "'Scale'"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_files_name_file_and_line(case):
    text, line, words = MALFORMED[case]
    with pytest.raises(BvhError) as info:
        parse_bvh(text, source="bad.bvh")
    assert info.value.line == line, str(info.value)
    assert info.value.path == "bad.bvh"
    assert str(info.value).startswith(f"bad.bvh:{line}: ")
    assert words in str(info.value)
    assert isinstance(info.value, ValueError)


def test_read_bvh_error_names_the_path(tmp_path):
    path = tmp_path / "cut.bvh"
    path.write_text(MALFORMED["truncated"][0])
    with pytest.raises(BvhError, match=r"cut\.bvh:15: "):
        read_bvh(path)


def test_format_bvh_writes_a_file_that_reads_back(tmp_path):
    skeleton = [
        JointSpec("Hips", None, (0, 90, 0), ("Xposition", "Yposition", "Zposition",
                                             "Zrotation", "Xrotation", "Yrotation")),
        JointSpec("Chest", "Hips", (0, 10, 0), ("Yrotation", "Xrotation", "Zrotation")),
        JointSpec("Neck", 1, (0, 5, 0), ("Xrotation",), end_site=(0, 3, 0)),
        JointSpec("Leg", 0, (5, -10, 0), ("Xposition", "Xrotation", "Zrotation", "Yrotation"),
                  end_site=(0, -40, 0)),
    ]
    rng = np.random.default_rng(4)
    values = np.round(rng.uniform(-180, 180, size=(5, 14)), 4)
    text = format_bvh(skeleton, values, 1 / 120, decimals=4, indent="  ", newline="\r\n")
    motion = parse_bvh(text)
    assert [j.name for j in motion.joints] == ["Hips", "Chest", "Neck", "Leg"]
    assert [j.seq for j in motion.joints] == ["ZXY", "YXZ", None, "XZY"]
    assert [j.parent for j in motion.joints] == [None, 0, 1, 0]
    np.testing.assert_array_equal(motion.values, values)
    assert motion.newline == "\r\n" and motion.frame_time == pytest.approx(1 / 120)
    # A parsed motion's joints are valid specs too.
    again = parse_bvh(format_bvh(motion.joints, motion.values, motion.frame_time, decimals=4))
    np.testing.assert_array_equal(again.values, values)


def test_format_bvh_reorders_columns_when_joints_are_not_depth_first():
    skeleton = [
        JointSpec("A", None, channels=("Zrotation",)),
        JointSpec("B", "A", channels=("Xrotation",)),
        JointSpec("C", "A", channels=("Yrotation",)),
        JointSpec("D", "B", channels=("Zrotation",)),
    ]
    motion = parse_bvh(format_bvh(skeleton, [[1, 2, 3, 4]], 0.1, decimals=0))
    values = {j.name: motion.values[0, j.columns[0]] for j in motion.joints}
    assert values == {"A": 1.0, "B": 2.0, "C": 3.0, "D": 4.0}


@pytest.mark.parametrize(
    ("joints", "values", "words"),
    [
        ([JointSpec("A", channels=("Wrotation",))], [[0]], "unknown channel"),
        ([JointSpec("A", "B", channels=("Zrotation",))], [[0]], "not an earlier joint"),
        ([JointSpec("A", channels=("Zrotation",))], [[0, 1]], "expected shape"),
        ([JointSpec("A", channels=("Zrotation",))], [[np.nan]], "finite"),
        ([JointSpec("A\nB", channels=("Zrotation",))], [[0]], "one-line name"),
    ],
)
def test_format_bvh_rejects_bad_input(joints, values, words):
    with pytest.raises(BvhError, match=words):
        format_bvh(joints, values, 0.1)


# -- fuzzing ---------------------------------------------------------------------------------
SEED_TEXT = MIXED
PIECES = st.sampled_from(
    ["0", "1.5", "-", ".", "e", " ", "\t", "\n", "\r\n", "{", "}", "JOINT X", "End Site",
     "OFFSET", "CHANNELS", "3", "Xrotation", "Frames:", "Frame Time:", "MOTION", "nan", "\x00",
     "\xe9", "1e400"]
)


@st.composite
def mutated(draw):
    text = SEED_TEXT
    for _ in range(draw(st.integers(1, 4))):
        start = draw(st.integers(0, len(text)))
        stop = draw(st.integers(start, min(len(text), start + 12)))
        insert = "".join(draw(st.lists(PIECES, max_size=3)))
        text = text[:start] + insert + text[stop:]
    return text


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_fuzzed_text_parses_or_raises_bvh_error_with_a_line(text):
    try:
        motion = parse_bvh(text, source="fuzz.bvh")
    except BvhError as error:
        assert error.path == "fuzz.bvh"
        assert isinstance(error.line, int)
        assert 0 <= error.line <= text.count("\n") + 2
        return
    # Whatever parses must also round-trip and agree with the line-by-line grammar.
    assert bvh_bytes(motion) == text.encode("utf-8", "surrogateescape")
    assert motion.values.shape == (motion.frame_count, sum(len(j.channels) for j in motion.joints))
    assert np.isfinite(motion.values).all()
    for frame, (start, end) in enumerate(motion.frame_spans):
        tokens = bvh_bytes(motion)[start:end].split()
        assert [float(t) for t in tokens] == motion.values[frame].tolist()


# -- the plain-layout fast path of the hierarchy ----------------------------------------------
def _fields(joints):
    return [(j.name, j.index, j.parent, j.offset, j.channels, j.columns, j.rotation_columns,
             j.seq, j.end_site, j.line) for j in joints]


@pytest.mark.parametrize("name", REAL_NAMES)
def test_real_hierarchies_take_the_fast_path_and_agree_with_the_token_grammar(real_bvh, name):
    from eulerfilter.bvh.parse import _fast_hierarchy, _Header

    data = real_bvh.path(name).read_bytes()
    reference = _Header(data, name, fast=False)
    joints, columns = reference.hierarchy()
    start = data.index(b"HIERARCHY")
    fast = _fast_hierarchy(data, start, data.index(b"MOTION"), 1)
    assert fast is not None
    assert fast[1] == columns and _fields(fast[0]) == _fields(joints)


@pytest.mark.parametrize("text", [
    MIXED,
    MIXED.replace("JOINT Spine\n  {", "JOINT Spine {"),  # brace on the name line
    MIXED.replace("OFFSET 0 1 0\n    CHANNELS 5", "OFFSET 0 1\n 0\n    CHANNELS 5"),
    MIXED.replace("JOINT Head", "JOINT  Head\x0bof  state"),
    MIXED.replace("End Site", "end   site"),
    MIXED.replace("Xrotation Yrotation Zrotation", "XROTATION yrotation Zrotation"),
])
def test_fast_and_token_grammar_read_the_same_hierarchy(text):
    from eulerfilter.bvh.parse import _Header

    data = text.encode()
    reference = _Header(data, "x", fast=False)
    joints, columns = reference.hierarchy()
    motion = parse_bvh(data)
    assert _fields(motion.joints) == _fields(joints) and motion.channel_count == columns
