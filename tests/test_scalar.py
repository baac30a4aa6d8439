"""The scalar fast path: one rotation gives the array path's result bit for bit.

A single rotation (a tuple, a list or a 1-D array) takes ``eulerfilter._scalar``; the same
rotation as a batch of one, shape (1, ...), takes the NumPy kernels. Every comparison here is
of the raw bits (``-0.0`` differs from ``0.0``), over all 24 sequences, both units, both
quaternion orders, exact and near gimbal lock, huge angles and extreme quaternion norms.
"""

from __future__ import annotations

import re
from fractions import Fraction

import numpy as np
import pytest
from conftest import SEQS
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import TWO_PI, middles, triplet_and_reference

import eulerfilter as ef
from eulerfilter import _scalar

EXAMPLES = 40


def assert_same_bits(single, batch_of_one):
    """Same shape, dtype float64 and identical bits (signs of zeros included)."""
    expected = batch_of_one[0]
    assert single.shape == expected.shape and single.dtype == np.float64
    assert np.array_equal(single.view(np.uint64), expected.view(np.uint64)), (single, expected)


def as_form(values, form):
    """The same numbers as a tuple, a list or a 1-D array (what users pass)."""
    values = [float(v) for v in values]
    return {"tuple": tuple(values), "list": values, "array": np.array(values)}[form]


FORMS = st.sampled_from(["tuple", "list", "array"])


@st.composite
def rotations(draw, seq):
    """Radian triplets anywhere, at exact lock or 1e-15 .. 1e-6 rad from it."""
    return np.array([draw(st.floats(-4.0, 4.0)), draw(middles(seq)), draw(st.floats(-4.0, 4.0))])


@st.composite
def quats(draw, seq):
    """Quaternions of such triplets (built by scipy), any sign, norms 1e-160 .. 1e160."""
    q = Rotation.from_euler(seq, draw(rotations(seq))).as_quat()
    return q * draw(st.sampled_from([1.0, -1.0, 3.5, 1e-160, -1e160, 1e-3]))


@st.composite
def references(draw, degrees):
    """None, a nearby triplet, a far one, or one of huge angles (up to 1e7)."""
    kind = draw(st.sampled_from(["none", "near", "far", "huge"]))
    if kind == "none":
        return None
    bound = {"near": 4.0, "far": 60.0, "huge": 1e7}[kind]
    ref = np.array([draw(st.floats(-bound, bound)) for _ in range(3)])
    return np.rad2deg(ref) if degrees and kind != "huge" else ref


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=EXAMPLES, deadline=None)
@given(data=st.data())
def test_quat_to_euler_bits(seq, data):
    q = data.draw(quats(seq))
    degrees = data.draw(st.booleans())
    scalar_first = data.draw(st.booleans())
    ref = data.draw(references(degrees))
    lock_tol = data.draw(st.sampled_from([1e-9, 0.0, 1e-6]))
    given_q = np.roll(q, 1) if scalar_first else q
    kwargs = dict(degrees=degrees, scalar_first=scalar_first, lock_tol=lock_tol)
    single = ef.quat_to_euler(as_form(given_q, data.draw(FORMS)), seq,
                              reference=None if ref is None else as_form(ref, "list"), **kwargs)
    batch = ef.quat_to_euler(given_q[None], seq, reference=None if ref is None else ref[None],
                             **kwargs)
    assert_same_bits(single, batch)


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=EXAMPLES, deadline=None)
@given(data=st.data())
def test_matrix_to_euler_bits(seq, data):
    m = Rotation.from_euler(seq, data.draw(rotations(seq))).as_matrix()
    degrees = data.draw(st.booleans())
    ref = data.draw(references(degrees))
    form = data.draw(st.sampled_from(["nested", "array"]))
    given_m = m.tolist() if form == "nested" else m
    single = ef.matrix_to_euler(given_m, seq, degrees=degrees, reference=ref)
    batch = ef.matrix_to_euler(m[None], seq, degrees=degrees,
                               reference=None if ref is None else ref[None])
    assert_same_bits(single, batch)


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=EXAMPLES, deadline=None)
@given(data=st.data())
def test_closest_euler_bits(seq, data):
    angles, ref = data.draw(triplet_and_reference(seq))
    degrees = data.draw(st.booleans())
    if degrees:
        angles, ref = np.rad2deg(angles), np.rad2deg(ref)
    period = 360.0 if degrees else TWO_PI
    # Huge inputs with small references; the largest put the middle angle near 9e7, where
    # only an exact whole-turn reduction tells locked from not.
    turns = data.draw(st.sampled_from([0, 5, -200_000, int(9e7 / period)]))
    angles = angles + turns * period
    lock_tol = data.draw(st.sampled_from([1e-9, 0.0, 1e-6]))
    single = ef.closest_euler(as_form(angles, data.draw(FORMS)), seq,
                              reference=as_form(ref, data.draw(FORMS)), degrees=degrees,
                              lock_tol=lock_tol)
    batch = ef.closest_euler(angles[None], seq, reference=ref[None], degrees=degrees,
                             lock_tol=lock_tol)
    assert_same_bits(single, batch)


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=EXAMPLES, deadline=None)
@given(data=st.data())
def test_euler_to_quat_bits(seq, data):
    angles = data.draw(rotations(seq))
    degrees = data.draw(st.booleans())
    if degrees:
        angles = np.rad2deg(angles)
    angles = angles * data.draw(st.sampled_from([1.0, -1.0, 1e5]))
    scalar_first = data.draw(st.booleans())
    single = ef.euler_to_quat(as_form(angles, data.draw(FORMS)), seq, degrees=degrees,
                              scalar_first=scalar_first)
    batch = ef.euler_to_quat(angles[None], seq, degrees=degrees, scalar_first=scalar_first)
    assert_same_bits(single, batch)


@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
@pytest.mark.parametrize("end", [1e8, -1e8], ids=["high", "low"])
@pytest.mark.parametrize("c", np.linspace(-3.0, 3.0, 7).tolist())
def test_results_folded_back_inside_the_bound_match(degrees, end, c):
    # The closest shift of c to a reference at +-1e8 may lie beyond +-1e8: the kernel moves
    # it back by a turn (fold_into_range); the scalar path hands those to the array path.
    ref = [0.0, 0.1, end]
    single = ef.closest_euler([0.0, 0.1, c], "zyx", reference=ref, degrees=degrees)
    batch = ef.closest_euler(np.array([[0.0, 0.1, c]]), "zyx", reference=[ref], degrees=degrees)
    assert_same_bits(single, batch)
    assert abs(single[2]) <= 1e8


def test_a_result_beyond_the_bound_takes_the_array_path():
    # 3 + k * 2pi nearest to 1e8 is about 1e8 + 2.4, beyond the bound: the scalar kernel
    # declines (None), and the public function returns the array path's folded value.
    assert _scalar.closest_euler([0.0, 0.1, 3.0], "zyx", [0.0, 0.1, 1e8], False, 1e-9) is None
    out = ef.closest_euler([0.0, 0.1, 3.0], "zyx", reference=[0.0, 0.1, 1e8])
    assert 1e8 - TWO_PI < out[2] <= 1e8


def test_turn_constants_split_two_pi_exactly():
    # Cody-Waite: whole turns of the high part are exact; high + low is 2*pi to an ulp of low.
    two_pi = Fraction("6.28318530717958647692528676655900576839433879875021164194988918")
    high, low = Fraction(_scalar.TURN_HIGH), Fraction(_scalar.TURN_LOW)
    assert (high * 2**24).denominator == 1 and high < 2**3
    assert abs(high + low - two_pi) <= Fraction(_scalar.TURN_LOW) * 2**-52
    assert _scalar.TWO_PI == float(two_pi)


def test_unit_constants_are_numpys():
    values = np.linspace(-1e4, 1e4, 10001)
    assert np.array_equal(values * _scalar.RAD_TO_DEG, np.rad2deg(values))
    assert np.array_equal(values * _scalar.DEG_TO_RAD, np.deg2rad(values))


@pytest.mark.parametrize(
    "value",
    [(0, 0, 1, 1), [0.5, np.float64(0.5), 0, 1], np.array([0.1, 0.2, 0.3, 0.9], np.float32)],
    ids=["ints", "numpy-float-items", "float32"],
)
def test_plain_forms_match_the_array_conversion(value):
    single = ef.quat_to_euler(value, "ZXY")
    assert _scalar.quat_to_euler(value, "ZXY", None, False, False, 1e-9) is not None
    assert_same_bits(single, ef.quat_to_euler(np.asarray(value, dtype=float)[None], "ZXY"))


@pytest.mark.parametrize(
    "value",
    [
        np.zeros((1, 4)) + [0, 0, 0, 1],
        [[0, 0, 0, 1]],
        [True, 0, 0, 1],
        [np.float32(0.0), 0.0, 0.0, 1.0],
        [0, 0, 0, 2**60],
        np.array([0, 0, 0, 1]),
        Rotation.identity(),
        "0001",
    ],
    ids=["batch", "nested", "bool", "float32-item", "huge-int", "int-array", "rotation", "str"],
)
def test_other_inputs_take_the_array_path(value):
    assert _scalar.quat_to_euler(value, "xyz", None, False, False, 1e-9) is None


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (lambda: ef.quat_to_euler([np.nan, 0, 0, 1], "xyz"), ValueError,
         "quat: expected finite values, got NaN or inf"),
        (lambda: ef.quat_to_euler((0.0, 0.0, 0.0, np.inf), "xyz"), ValueError,
         "quat: expected finite values, got NaN or inf"),
        (lambda: ef.quat_to_euler([0.0, -0.0, 0.0, 0.0], "xyz"), ValueError,
         "quat: expected a quaternion with norm > 0, got a zero quaternion"),
        (lambda: ef.quat_to_euler([0, 0, 0, 1], "xyz", reference=[0, np.nan, 0]), ValueError,
         "reference: expected finite values, got NaN or inf"),
        (lambda: ef.quat_to_euler([0, 0, 0, 1], "xyz", reference=[0, 2e8, 0]), ValueError,
         "reference: expected angles within +-1e+08 (radians or degrees), got 200000000.0"),
        (lambda: ef.quat_to_euler([0, 0, 0, 1], "xyy"), ValueError,
         "seq: consecutive axes must differ, got 'xyy' (a rotation about the same axis twice "
         "in a row is one rotation)"),
        (lambda: ef.quat_to_euler([0, 0, 0, 1], "xyz", degrees=1), TypeError,
         "degrees: expected True or False, got int"),
        (lambda: ef.quat_to_euler([0, 0, 0, 1], "xyz", lock_tol=1.0), ValueError,
         "lock_tol: expected a value in [0, 1e-3] radians, got 1.0"),
        (lambda: ef.matrix_to_euler(2 * np.eye(3), "xyz"), ValueError,
         "matrix: expected an orthonormal matrix (|R.T @ R - I| <= 1e-06), got a deviation of 3"),
        (lambda: ef.matrix_to_euler([[1, 0, 0], [0, 1, 0], [0, 0, -1]], "xyz"), ValueError,
         "matrix: expected a rotation (determinant > 0), got determinant -1"),
        (lambda: ef.matrix_to_euler([[1, 0, 0], [0, np.nan, 0], [0, 0, 1]], "xyz"), ValueError,
         "matrix: expected finite values, got NaN or inf"),
        (lambda: ef.closest_euler([1e9, 0, 0], "xyz", reference=[0, 0, 0]), ValueError,
         "angles: expected angles within +-1e+08 (radians or degrees), got 1000000000.0"),
        (lambda: ef.closest_euler([0, 0, 0], "xyz", reference=[0, 0]), ValueError,
         "reference: expected shape (..., 3) (three Euler angles in sequence order), "
         "got shape (2,)"),
        (lambda: ef.euler_to_quat((0.0, np.inf, 0.0), "xyz"), ValueError,
         "angles: expected finite values, got NaN or inf"),
        (lambda: ef.euler_to_quat([0, 0, 0], "xyz", scalar_first="yes"), TypeError,
         "scalar_first: expected True or False, got str"),
    ],
    ids=["nan", "inf", "zero", "ref-nan", "ref-huge", "seq", "degrees", "lock_tol", "scaled",
         "reflection", "matrix-nan", "huge-angle", "ref-shape", "e2q-inf", "flag"],
)
def test_single_rotation_errors_are_the_array_messages(call, error, message):
    # One rotation: the message of the array path, with no index (there is no batch).
    with pytest.raises(error, match=re.escape(message) + "$"):
        call()


@pytest.mark.parametrize("deviation", [0.0, 5e-7, 9.5e-7], ids=["exact", "inside", "border"])
def test_matrices_near_the_orthonormality_tolerance(deviation):
    # |R.T @ R - I| = (1 + e)**2 - 1 ~ 2e: inside the tolerance the scalar path decides, near
    # its edge (within 10%) the array path does; both answer as a batch of one would.
    m = Rotation.from_euler("zyx", [0.3, 1.2, -2.0]).as_matrix() * (1.0 + deviation / 2)
    taken = _scalar.matrix_to_euler(m, "zyx", None, False, 1e-9) is not None
    assert taken == (deviation < 9e-7)
    assert_same_bits(ef.matrix_to_euler(m, "zyx"), ef.matrix_to_euler(m[None], "zyx"))
