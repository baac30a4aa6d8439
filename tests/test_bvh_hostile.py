"""Hostile BVH input: each class gets a clean BvhError naming file and line, or a correct result.

Deep hierarchies, counts with thousands of digits, non-ASCII numbers, files that are not BVH,
`Frames:` off by one, non-UTF-8 joint names, values at the 1e8 bound.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eulerfilter import euler_to_quat
from eulerfilter.bvh import BvhError, JointSpec, format_bvh, parse_bvh, read_bvh, repair, write_bvh

HEAD = "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Yrotation Xrotation\n"
# Lines: 1 HIERARCHY, 4 OFFSET, 5 CHANNELS, 6 End Site, 8 its OFFSET, 11 MOTION, 12 Frames,
# 13 Frame Time, 14.. frames.
GOOD = (HEAD + "\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\nMOTION\nFrames: 2\n"
        "Frame Time: 0.01\n10 20 30\n11 21 31\n")


def refused(text, line: int, words: str, source: str = "hostile.bvh") -> BvhError:
    with pytest.raises(BvhError) as info:
        parse_bvh(text, source=source)
    error = info.value
    assert (error.path, error.line) == (source, line), str(error)
    assert str(error).startswith(f"{source}:{line}: ")
    assert words in str(error)
    return error


# -- depth -------------------------------------------------------------------------------------
def nested(depth: int, close: bool = True) -> str:
    opening = "".join(f"JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n"
                      for i in range(depth))
    closing = "}\n" * depth if close else ""
    return (HEAD + opening + closing + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n"
            + " ".join(["0"] * (3 + depth)) + "\n")


@pytest.mark.slow
@pytest.mark.parametrize("depth", [1_000, 100_000])
def test_deep_hierarchies_parse_without_recursion(depth):
    motion = parse_bvh(nested(depth))
    assert len(motion.joints) == depth + 1
    parents = np.array([j.parent if j.parent is not None else -1 for j in motion.joints])
    np.testing.assert_array_equal(parents, np.arange(-1, depth))
    assert motion.joints[-1].columns == (depth + 2,)
    assert motion.joints[-1].line == 6 + 4 * (depth - 1)


@pytest.mark.slow
@pytest.mark.parametrize("depth", [1_000, 100_000])
def test_an_unclosed_deep_hierarchy_is_a_clean_error(depth):
    text = nested(depth, close=False)
    motion_line = text.split("\n").index("MOTION") + 1
    refused(text, motion_line, "'}' is missing")


def test_a_deep_skeleton_writes_and_reads_back():
    specs = [JointSpec("J0", None, (0, 0, 0), ("Zrotation",))]
    specs += [JointSpec(f"J{i}", i - 1, (0, 1, 0), ("Xrotation",)) for i in range(1, 2_000)]
    motion = parse_bvh(format_bvh(specs, np.zeros((1, 2_000)), 0.1, decimals=0, indent=" "))
    assert [j.parent for j in motion.joints[1:]] == list(range(1_999))


# -- counts ------------------------------------------------------------------------------------
@pytest.mark.parametrize("digits", [19, 4_301, 100_000])
def test_a_frames_count_with_thousands_of_digits_is_a_clean_error(digits):
    error = refused(GOOD.replace("Frames: 2", "Frames: " + "7" * digits), 12, "frames")
    assert len(str(error)) < 200


@pytest.mark.parametrize("digits", [19, 4_301, 100_000])
def test_a_channels_count_with_thousands_of_digits_is_a_clean_error(digits):
    error = refused(GOOD.replace("CHANNELS 3", "CHANNELS " + "9" * digits), 5, "channels")
    assert len(str(error)) < 200


@pytest.mark.parametrize("count", [7, 12, 10**17])
def test_a_channels_count_above_six_is_a_clean_error(count):
    refused(GOOD.replace("CHANNELS 3", f"CHANNELS {count}"), 5, "declares")


def test_leading_zeros_do_not_make_a_count_large():
    text = GOOD.replace("Frames: 2", "Frames: " + "0" * 5_000 + "2")
    text = text.replace("CHANNELS 3", "CHANNELS " + "0" * 5_000 + "3")
    motion = parse_bvh(text)
    assert motion.frame_count == 2 and motion.joints[0].seq == "ZYX"


# -- numbers are ASCII -------------------------------------------------------------------------
# (what to replace in GOOD, its line): every place where the reader takes a number.
NUMBER_PLACES = {
    "frame value": ("11 21 31", "11 {} 31", 15),
    "offset": ("\tOFFSET 0 0 0", "\tOFFSET 0 {} 0", 4),
    "end site offset": ("\t\tOFFSET 0 1 0", "\t\tOFFSET 0 {} 0", 8),
    "frame time": ("Frame Time: 0.01", "Frame Time: {}", 13),
    "frames count": ("Frames: 2", "Frames: {}", 12),
    "channels count": ("CHANNELS 3", "CHANNELS {}", 5),
}
NON_ASCII_DIGITS = st.characters(categories=["Nd"]).filter(lambda c: not "0" <= c <= "9")


def with_number(place: str, token: str) -> tuple[str, int]:
    old, new, line = NUMBER_PLACES[place]
    assert old in GOOD
    return GOOD.replace(old, new.format(token), 1), line


@pytest.mark.parametrize("place", sorted(NUMBER_PLACES))
@settings(max_examples=25, deadline=None)
@given(digits=st.lists(NON_ASCII_DIGITS, min_size=1, max_size=3), ascii_tail=st.booleans())
def test_digits_of_other_scripts_are_refused_everywhere(place, digits, ascii_tail):
    token = "".join(digits) + ("2" if ascii_tail else "")
    float(token)  # Python's float reads them: the reader must be stricter
    text, line = with_number(place, token)
    refused(text, line, "expected")


@pytest.mark.parametrize("place", sorted(NUMBER_PLACES))
@pytest.mark.parametrize("token", ["1_0", "3_", "\u0661\u0662", "\uff13", "\u0663"])
def test_underscores_and_arabic_indic_digits_are_refused(place, token):
    text, line = with_number(place, token)
    refused(text, line, "expected")


@pytest.mark.parametrize("place", sorted(NUMBER_PLACES))
def test_the_same_places_accept_plain_ascii(place):
    text, _ = with_number(place, "3")
    assert parse_bvh(text).frame_count in (2, 3)


# -- not a BVH file ----------------------------------------------------------------------------
NOT_HIERARCHY = st.binary(max_size=300).filter(
    lambda b: not b.split() or b.split()[0].upper().lstrip(b"\xef\xbb\xbf") != b"HIERARCHY"
)


@settings(max_examples=200, deadline=None)
@given(NOT_HIERARCHY)
def test_text_empty_or_binary_input_is_not_a_bvh_file(data):
    with pytest.raises(BvhError) as info:
        parse_bvh(data, source="x.bvh")
    assert "not a BVH file (no HIERARCHY)" in str(info.value)
    assert info.value.path == "x.bvh" and 1 <= info.value.line <= data.count(b"\n") + 1


@pytest.mark.parametrize("data", [b"", b"\n\n", b"%PDF-1.4\n\x00\xff", b"Frames: 2\nMOTION\n",
                                  b"\x89PNG\r\n\x1a\n\x00\x00"])
def test_known_non_bvh_files_say_so(data, tmp_path):
    path = tmp_path / "in.bvh"
    path.write_bytes(data)
    with pytest.raises(BvhError, match=r"in\.bvh:\d+: not a BVH file \(no HIERARCHY\)"):
        read_bvh(path)


# -- Frames: off by one ------------------------------------------------------------------------
ROWS = ["170 10 0", "-175 10 0", "-170 10 5"]


def declared(count: int, rows=ROWS) -> str:
    return (HEAD + "}\nMOTION\n" + f"Frames: {count}\nFrame Time: 0.01\n"
            + "".join(r + "\n" for r in rows))


@pytest.mark.parametrize("count", [2, 4])
def test_frames_off_by_one_reads_the_rows_present_and_warns(count):
    motion = parse_bvh(declared(count), source="off.bvh")
    assert motion.frame_count == 3
    assert motion.warnings == (f"off.bvh:8: 'Frames:' declares {count} frames but the file "
                               "has 3; the 3 present are read",)
    result = repair(motion)
    text = declared(count)
    assert result.data.decode() == text.replace("-175 10 0", "185 10 0").replace(
        "-170 10 5", "190 10 5")
    assert result.motion.warnings == motion.warnings
    assert parse_bvh(result.data, source="off.bvh").warnings == motion.warnings


@pytest.mark.parametrize(("count", "line", "words"),
                         [(2, 12, "more frames than the 2"), (4, 13, "ends after 3 of the 4")])
def test_strict_makes_frames_off_by_one_an_error(count, line, words, tmp_path):
    refused_text = declared(count)
    with pytest.raises(BvhError, match=words) as info:
        parse_bvh(refused_text, source="off.bvh", strict=True)
    assert info.value.line == line
    path = tmp_path / "off.bvh"
    path.write_text(refused_text)
    with pytest.raises(BvhError, match=words):
        read_bvh(path, strict=True)
    assert read_bvh(path).warnings


@pytest.mark.parametrize(("count", "words"), [(1, "more frames"), (5, "ends after 3 of the 5"),
                                              (0, "more frames")])
def test_frames_off_by_more_than_one_is_always_an_error(count, words):
    with pytest.raises(BvhError, match=words):
        parse_bvh(declared(count))


def test_a_matching_count_has_no_warning():
    assert parse_bvh(declared(3)).warnings == ()
    assert parse_bvh(declared(3), strict=True).warnings == ()


def test_strict_must_be_a_bool():
    with pytest.raises(TypeError, match="strict"):
        parse_bvh(declared(3), strict="yes")


# -- non-UTF-8 joint names ---------------------------------------------------------------------
LATIN1 = (b"HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Yrotation Xrotation\n"
          b"\tJOINT \xc9paule gauche\n\t{\n\t\tOFFSET 0 1 0\n"
          b"\t\tCHANNELS 3 Zrotation Yrotation Xrotation\n\t}\n}\nMOTION\nFrames: 3\n"
          b"Frame Time: 0.01\n0 0 0 170 10 0\n0 0 0 -175 10 0\n0 0 0 -170 10 5\n")


def test_latin1_names_are_surrogate_escaped_and_found():
    motion = parse_bvh(LATIN1)
    assert motion.joints[1].name == "\udcc9paule gauche"
    assert motion.joint("\udcc9paule gauche").index == 1
    assert motion.joints[1].name.encode("utf-8", "surrogateescape") == b"\xc9paule gauche"


def test_fix_round_trip_keeps_the_name_bytes(tmp_path):
    source = tmp_path / "in.bvh"
    source.write_bytes(LATIN1)
    result = repair(read_bvh(source))
    assert result.needs_fix
    write_bvh(result, tmp_path / "out.bvh")
    out = (tmp_path / "out.bvh").read_bytes()
    assert out == LATIN1.replace(b"-175 10 0\n", b"185 10 0\n").replace(b"-170 10 5\n",
                                                                        b"190 10 5\n")
    again = read_bvh(tmp_path / "out.bvh")
    assert [j.name for j in again.joints] == [j.name for j in result.motion.joints]
    assert not repair(again).needs_fix


def test_format_bvh_writes_surrogate_escaped_names_back_as_their_bytes():
    motion = parse_bvh(LATIN1)
    text = format_bvh(motion.joints, motion.values, motion.frame_time, decimals=0)
    data = text.encode("utf-8", "surrogateescape")
    assert b"JOINT \xc9paule gauche" in data
    assert parse_bvh(data).joints[1].name == motion.joints[1].name


# -- the 1e8 bound -----------------------------------------------------------------------------
def one_joint(rows, channels="Zrotation Yrotation Xrotation") -> str:
    count = len(channels.split())
    return ("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n" f" CHANNELS {count} {channels}\n}}\n"
            f"MOTION\nFrames: {len(rows)}\nFrame Time: 0.1\n" + "".join(r + "\n" for r in rows))


@pytest.mark.parametrize(("rows", "channels"), [
    (["99999999 0 0", "90 0 0"], "Zrotation Yrotation Xrotation"),
    (["0 0 -99999999", "0 0 -90"], "Zrotation Yrotation Xrotation"),
    (["99999999", "90"], "Zrotation"),
    (["99999999.5 0 0", "99999999.5 0 0", "90 0 0"], "Zrotation Yrotation Xrotation"),
])
def test_a_repair_next_to_the_bound_stays_inside_it(rows, channels):
    # The nearest whole turn of 90 next to 99999999 lies beyond 1e8; the library moves such an
    # output back by a whole turn, so the repair is written in range and reads back as itself.
    motion = parse_bvh(one_joint(rows, channels), source="big.bvh")
    result = repair(motion)
    output = parse_bvh(result.data, source="fixed big.bvh")
    assert np.abs(output.values).max() <= 1e8
    turns = (output.values - motion.values) / 360.0
    np.testing.assert_array_equal(turns, np.round(turns))  # only whole turns: same rotation
    assert repair(output).data == result.data


@pytest.mark.parametrize("value", ["100000000.5", "-1e9", "1e300"])
def test_values_beyond_the_bound_are_refused_with_their_line(value):
    refused(one_joint(["0 0 0", f"0 {value} 0"]), 11, "outside +-1e+08 degrees")


@settings(max_examples=60, deadline=None)
@given(big=st.floats(1e8 - 2_000, 1e8), sign=st.sampled_from([1, -1]),
       rest=st.lists(st.integers(-180, 180), min_size=3, max_size=3),
       column=st.integers(0, 2))
def test_near_the_bound_repair_errs_cleanly_or_stays_in_range(big, sign, rest, column):
    first = [0.0, 0.0, 0.0]
    first[column] = sign * big
    text = one_joint([" ".join(f"{v:.3f}" for v in first), " ".join(map(str, rest))])
    motion = parse_bvh(text, source="big.bvh")
    try:
        result = repair(motion)
    except BvhError as error:
        assert (error.path, error.line) == ("big.bvh", 11)
        return
    values = result.motion.values
    assert np.abs(values).max() <= 1e8
    euler_to_quat(values, "ZYX", degrees=True)  # the library accepts its own output
    again = repair(parse_bvh(result.data))
    assert not again.needs_fix and again.data == result.data
