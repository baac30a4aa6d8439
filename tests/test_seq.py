"""The sequence string: the 24 valid ones, clear errors for everything else, the lock sign."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import PROPER_SEQS, SEQS, TAIT_BRYAN_SEQS
from strategies import LOCK_SIGNS

import eulerfilter as ef
from eulerfilter._seq import ALL_SEQUENCES, parse_seq

ALL_TRIPLES = ["".join(t) for t in itertools.product("xyzXYZ", repeat=3)]


def test_exactly_24_sequences():
    assert len(SEQS) == 24 == len(set(ALL_SEQUENCES))
    assert set(ALL_SEQUENCES) == set(SEQS)
    assert len(TAIT_BRYAN_SEQS) == len(PROPER_SEQS) == 12


@pytest.mark.parametrize("text", ALL_TRIPLES)
def test_every_three_letter_string(text):
    """All 216 strings over xyzXYZ: valid exactly when single-case with no repeated neighbour."""
    valid = (text.islower() or text.isupper()) and text[0] != text[1] and text[1] != text[2]
    if valid:
        info = parse_seq(text)
        assert info.text == text
        assert info.extrinsic == text.islower()
        assert info.proper == (text[0] == text[2])
    else:
        with pytest.raises(ValueError, match=rf"^seq: .*got (mixed case )?'{text}'"):
            parse_seq(text)


@pytest.mark.parametrize("seq", SEQS)
def test_intrinsic_axes(seq):
    """Extrinsic sequences are the intrinsic ones with the axes reversed."""
    letters = seq.lower()[::-1] if seq.islower() else seq.lower()
    assert parse_seq(seq).axes == tuple("xyz".index(ch) for ch in letters)


@pytest.mark.parametrize("seq", SEQS)
@pytest.mark.parametrize("upper", [False, True], ids=["lower_lock", "upper_lock"])
def test_lock_sign_matches_numeric_check(seq, upper):
    """Sequence.lock_sign against (a + t, b_lock, c - s t) == (a, b_lock, c) built by hand."""
    assert parse_seq(seq).lock_sign(upper) == LOCK_SIGNS[(seq, upper)]


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ("xYz", r"^seq: expected all lowercase \(extrinsic\) or all uppercase \(intrinsic\) "
                r"letters, got mixed case 'xYz'$"),
        ("ZXz", r"got mixed case 'ZXz'"),
        ("xxy", r"^seq: consecutive axes must differ, got 'xxy'"),
        ("XYY", r"^seq: consecutive axes must differ, got 'XYY'"),
        ("xy", r"^seq: expected 3 axis letters such as 'xyz' or 'ZXZ', got 'xy' \(2 characters\)$"),
        ("", r"got '' \(0 characters\)"),
        ("xyzx", r"got 'xyzx' \(4 characters\)"),
        ("abc", r"^seq: expected only the letters x, y, z \(lowercase = extrinsic\) or X, Y, Z "
                r"\(uppercase = intrinsic\), got 'abc'$"),
        ("x y", r"expected only the letters x, y, z"),
        ("sxy", r"got 'sxy' \(transforms3d-style prefixes 's'/'r' are not used"),
    ],
)
def test_bad_seq_messages(bad, message):
    with pytest.raises(ValueError, match=message):
        parse_seq(bad)


@pytest.mark.parametrize(("bad", "equivalent"), [("sxyz", "xyz"), ("rzyx", "ZYX"), ("szxz", "zxz")])
def test_transforms3d_names_get_a_hint(bad, equivalent):
    """transforms3d's 4-letter names are the common mistake: the message must name the tool."""
    with pytest.raises(ValueError, match=rf"^seq: .*'{bad}'.*transforms3d.*'{equivalent}'"):
        parse_seq(bad)


@pytest.mark.parametrize("bad", [None, 123, b"xyz", ["x", "y", "z"], ("x", "y", "z")])
def test_non_str_seq(bad):
    with pytest.raises(TypeError, match=rf"^seq: expected a str such as 'xyz', got "
                                        rf"{type(bad).__name__}$"):
        parse_seq(bad)


@pytest.mark.parametrize(
    "call",
    [
        lambda s: ef.euler_to_quat([0, 0, 0], s),
        lambda s: ef.euler_to_matrix([0, 0, 0], s),
        lambda s: ef.quat_to_euler([0, 0, 0, 1], s),
        lambda s: ef.matrix_to_euler(np.eye(3), s),
        lambda s: ef.closest_euler([0, 0, 0], s, reference=[0, 0, 0]),
        lambda s: ef.reorder([0, 0, 0], s, "xyz"),
        lambda s: ef.reorder([0, 0, 0], "xyz", s),
    ],
    ids=["euler_to_quat", "euler_to_matrix", "quat_to_euler", "matrix_to_euler",
         "closest_euler", "reorder_seq", "reorder_new_seq"],
)
def test_every_public_function_validates_seq(call):
    with pytest.raises(ValueError, match=r"^seq: .*got mixed case 'xYz'"):
        call("xYz")
    with pytest.raises(TypeError, match=r"^seq: expected a str"):
        call(3)
