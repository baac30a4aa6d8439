"""Kernels rewritten for speed give, bit for bit, what their plain versions gave.

The plain versions are frozen in ``jumps_reference`` (the full Hamilton product of three axis
quaternions, ``np.linalg.norm``). Samples mix ordinary angles with the values where skipped
terms could show: signed zeros, multiples of pi/2, subnormal and huge angles.
"""

from __future__ import annotations

import itertools

import jumps_reference
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import ALL_SEQS

from eulerfilter._convert import euler_to_quat, quat_multiply
from eulerfilter._jumps import quat_power, rotation_angle
from eulerfilter._seq import parse_seq

SPECIAL = [0.0, -0.0, np.pi, -np.pi, np.pi / 2, -np.pi / 2, 2 * np.pi, 3 * np.pi, 1e-300,
           -1e-300, 5e-324, 1e-160, 1e-20, 1e10, 1e300]


def angles_like(rng: np.random.Generator, rows: int) -> np.ndarray:
    """Angles (rows, 3): ordinary, special, and each column either (zeros of one sign too)."""
    ordinary = rng.uniform(-10, 10, (rows, 3))
    special = rng.choice(SPECIAL, (rows, 3)) * rng.choice([1.0, -1.0], (rows, 3))
    return np.where(rng.random((rows, 3)) < 0.5, special, ordinary)


@settings(max_examples=60, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
       rows=st.sampled_from([0, 1, 7, 1000, 20_000]))
def test_euler_to_quat_skips_zero_terms_without_changing_a_bit(seq, seed, rows):
    rng = np.random.default_rng(seed)
    angles = angles_like(rng, rows)
    parsed = parse_seq(seq)
    got = euler_to_quat(angles, parsed)
    assert got.shape == (rows, 4)
    assert got.tobytes() == jumps_reference.euler_to_quat(angles, parsed).tobytes()
    batch = angles[: 24 * (rows // 24)].reshape(2, -1, 4, 3)
    assert euler_to_quat(batch, parsed).tobytes() == (
        jumps_reference.euler_to_quat(batch, parsed).tobytes())


def test_euler_to_quat_of_zeros_keeps_the_signs_of_its_zeros(seq):
    # ("xyz", (0, 0, -0.0)): the full product gives z = +0.0, its non-zero terms alone -0.0
    # (the reason zero components are redone with the full product).
    parsed = parse_seq(seq)
    signs = np.array(list(itertools.product([0.0, -0.0], repeat=3)))
    got = euler_to_quat(signs, parsed)
    want = jumps_reference.euler_to_quat(signs, parsed)
    assert np.signbit(got).tolist() == np.signbit(want).tolist()
    assert got.tolist() == [[0.0, 0.0, 0.0, 1.0]] * 8


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 40))
def test_quaternion_helpers_keep_their_bits(seed, rows):
    rng = np.random.default_rng(seed)
    p, q = rng.normal(size=(2, rows, 4))
    p /= np.linalg.norm(p, axis=-1, keepdims=True)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    assert quat_multiply(p, q).tobytes() == jumps_reference.quat_multiply(p, q).tobytes()
    assert quat_multiply(p[0], q).tobytes() == jumps_reference.quat_multiply(p[0], q).tobytes()
    assert rotation_angle(p, q).tobytes() == jumps_reference.rotation_angle(p, q).tobytes()
    # One quaternion turned by many powers at once: row for row the bits of one at a time.
    powers = rng.uniform(-3, 12, rows).round(int(rng.integers(0, 3)))
    many = quat_power(p[0], powers)
    for row, power in enumerate(powers.tolist()):
        assert many[row].tobytes() == jumps_reference.quat_power(p[0], power).tobytes()


def test_quat_power_of_the_identity_and_a_half_turn():
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(quat_power(identity, np.array([0.5, 3.0])),
                                  [[0.0, 0.0, 0.0, 1.0]] * 2)
    half_turn = np.array([0.0, 0.0, 1.0, 0.0])  # 180 degrees about z; a quarter of it: 45
    quarter = quat_power(half_turn, 0.25)
    np.testing.assert_allclose(quarter, [0, 0, np.sin(np.pi / 8), np.cos(np.pi / 8)],
                               atol=1e-15)


# -- matrix_to_euler: validated while converting, in blocks ------------------------------------


def old_matrix_to_euler(matrix, seq: str, **options):
    """matrix_to_euler as it was: the full check, then matrix_to_quat and quat_to_euler."""
    from eulerfilter import _checks, conversions
    from eulerfilter import _convert as kernels

    parsed = parse_seq(seq)
    checked = _checks.check_matrix(matrix)
    angles = kernels.quat_to_euler(kernels.matrix_to_quat(checked), parsed)
    return conversions._finish(angles, parsed, options.get("reference"),
                               options.get("degrees", False), 1e-9)


def rotations(rng: np.random.Generator, count: int) -> np.ndarray:
    """Random rotation matrices with a share of half turns and exact locks (entries 0, +-1)."""
    from scipy.spatial.transform import Rotation

    quat = rng.normal(size=(count, 4))
    special = rng.random(count) < 0.2
    quat[special] = rng.choice([0.0, 1.0, -1.0, np.sqrt(0.5)], size=(special.sum(), 4))
    quat[~quat.any(axis=1)] = [0.0, 0.0, 0.0, 1.0]
    return Rotation.from_quat(quat).as_matrix()


@settings(max_examples=40, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
       count=st.sampled_from([2, 17, 5000, 40_000]), degrees=st.booleans())
def test_matrix_to_euler_keeps_every_bit(seq, seed, count, degrees):
    import eulerfilter as ef

    matrix = rotations(np.random.default_rng(seed), count)
    got = ef.matrix_to_euler(matrix, seq, degrees=degrees)
    assert got.tobytes() == old_matrix_to_euler(matrix, seq, degrees=degrees).tobytes()
    shaped = matrix[: 2 * (count // 2)].reshape(2, -1, 3, 3)
    assert ef.matrix_to_euler(shaped, seq).tobytes() == old_matrix_to_euler(shaped,
                                                                             seq).tobytes()


def bad_batch(kind: str, where: int, count: int = 40_000) -> np.ndarray:
    matrix = rotations(np.random.default_rng(7), count)
    if kind == "nan":
        matrix[where, 1, 2] = np.nan
    elif kind == "inf":
        matrix[where, 0, 0] = -np.inf
    elif kind == "reflection":
        matrix[where] = -matrix[where]
    elif kind == "skewed":
        matrix[where, 0, 1] += 1e-3
    elif kind == "zero":
        matrix[where] = 0.0
    return matrix


@pytest.mark.parametrize("kind", ["nan", "inf", "reflection", "skewed", "zero"])
@pytest.mark.parametrize("where", [0, 16_383, 16_384, 39_999])
def test_matrix_to_euler_raises_as_the_full_check_does(kind, where):
    import eulerfilter as ef
    from eulerfilter import _checks

    matrix = bad_batch(kind, where)
    with pytest.raises(ValueError) as expected:
        _checks.check_matrix(matrix)
    with pytest.raises(ValueError) as got:
        ef.matrix_to_euler(matrix, "ZXY")
    assert str(got.value) == str(expected.value)
    assert f"at index {where}" in str(got.value)


@pytest.mark.parametrize("value", [[[1.0, 0, 0], [0, 1, 0]], np.zeros((4, 3)), 5.0, "xyz",
                                   [[True, False, False]] * 3])
def test_matrix_to_euler_refuses_shapes_and_types_as_before(value):
    import eulerfilter as ef
    from eulerfilter import _checks

    with pytest.raises((ValueError, TypeError)) as expected:
        _checks.check_matrix(value)
    with pytest.raises(expected.type) as got:
        ef.matrix_to_euler(value, "xyz")
    assert str(got.value) == str(expected.value)


def test_a_borderline_matrix_is_accepted_past_the_screen():
    # Orthonormal to 9.5e-7: beyond the screen's margin, within the check's tolerance.
    import eulerfilter as ef

    matrix = rotations(np.random.default_rng(3), 20_000)
    matrix[12_345] = np.diag([1.0, 1.0, np.sqrt(1 + 9.5e-7)])
    got = ef.matrix_to_euler(matrix, "xyz")
    assert got.tobytes() == old_matrix_to_euler(matrix, "xyz").tobytes()
    np.testing.assert_allclose(got[12_345], [0.0, 0.0, 0.0], atol=1e-12)


def test_matrix_to_euler_of_no_matrices_and_of_a_rotation_object():
    from scipy.spatial.transform import Rotation

    import eulerfilter as ef

    assert ef.matrix_to_euler(np.zeros((0, 3, 3)), "xyz").shape == (0, 3)
    assert ef.matrix_to_euler(np.zeros((2, 0, 3, 3)), "xyz").shape == (2, 0, 3)
    turns = Rotation.from_euler("ZXY", [[10, 20, 30], [40, 50, 60]], degrees=True)
    np.testing.assert_allclose(ef.matrix_to_euler(turns, "ZXY", degrees=True),
                               [[10, 20, 30], [40, 50, 60]], atol=1e-12)


# -- the scalar path's shortcuts ---------------------------------------------------------------


@settings(max_examples=500, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1), degrees=st.booleans(),
       reach=st.sampled_from([1e-9, 0.1, 0.2, 0.239, 0.24, 0.241, 0.3, 0.49, 0.5, 0.51]),
       offset=st.sampled_from([0.0, 1.0, 1e4, 2e5]))
def test_scalar_closest_keeps_the_bits_of_the_kernel_near_the_reference(seq, seed, degrees,
                                                                      reach, offset):
    # References within a fraction ``reach`` of a turn (summed over the angles), around the
    # 0.24 and 0.49 turn shortcuts, and whole turns away, also at huge angles.
    from eulerfilter import _scalar
    from eulerfilter._equivalents import closest, working_units

    rng = np.random.default_rng(seed)
    period = 360.0 if degrees else 2 * np.pi
    x = rng.uniform(-0.5, 0.5, 3) * period + offset * period
    step = rng.normal(size=3)
    step *= reach * period / np.abs(step).sum()
    turns = rng.integers(-2, 3, 3) * period * rng.integers(0, 2)
    ref = x + step + turns
    parsed = parse_seq(seq)
    got = _scalar.closest_angles(*x.tolist(), *ref.tolist(), parsed, degrees, 1e-9)
    _, tol = working_units(degrees, 1e-9)
    want = closest(x, ref, parsed, period, tol)
    assert got is not None
    assert np.array(got).tobytes() == want.tobytes()


# -- wobble: in blocks of frames ---------------------------------------------------------------


def whole_array_wobble(angles: np.ndarray, seq: str, degrees: bool) -> np.ndarray:
    """wobble as first written: every step of the (frames, ...) array at once."""
    import eulerfilter as ef

    first, second = angles[:-1], angles[1:]
    keys = ef.euler_to_quat(angles, seq, degrees=degrees)
    p, q = keys[:-1], keys[1:]
    shown = ef.euler_to_quat(0.5 * first + 0.5 * second, seq, degrees=degrees)
    q = np.where((np.einsum("...i,...i->...", p, q) < 0)[..., None], -q, q)
    middle = p + q
    middle /= np.linalg.norm(middle, axis=-1, keepdims=True)
    result = jumps_reference.rotation_angle(shown, middle)
    return np.rad2deg(result) if degrees else result


@settings(max_examples=30, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1), degrees=st.booleans(),
       shape=st.sampled_from([(2,), (5, 1), (1200, 31), (40, 3, 2), (20_000,), (3, 0)]))
def test_wobble_in_blocks_keeps_every_bit(seq, seed, degrees, shape):
    import eulerfilter as ef

    rng = np.random.default_rng(seed)
    angles = np.cumsum(rng.normal(0, 40 if degrees else 0.7, shape + (3,)), axis=0)
    angles[rng.random(shape) < 0.05] = 0.0
    got = ef.wobble(angles, seq, degrees=degrees)
    want = whole_array_wobble(angles, seq, degrees)
    assert got.shape == want.shape
    assert got.tobytes() == want.tobytes()
    if len(shape) > 1:  # another time axis: the same steps, moved
        moved = ef.wobble(np.moveaxis(angles, 0, 1), seq, degrees=degrees, axis=1)
        assert moved.tobytes() == np.moveaxis(want, 0, 1).copy().tobytes() or moved.size == 0


@settings(max_examples=200, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
       kind=st.sampled_from(["random", "lock", "tiny", "huge"]))
def test_quat_to_angles_with_a_scratch_gives_the_same_angles(seq, seed, kind):
    from eulerfilter import _scalar

    rng = np.random.default_rng(seed)
    quat = rng.normal(size=4)
    if kind == "lock":  # a quarter turn about the middle axis (Tait-Bryan lock), or none
        quat = np.zeros(4)
        quat[parse_seq(seq).axes[1]], quat[3] = np.sqrt(0.5), np.sqrt(0.5) * rng.choice([1, -1])
    quat *= {"random": 1.0, "lock": 1.0, "tiny": 1e-170, "huge": 1e170}[kind]
    parsed = parse_seq(seq)
    buffers = _scalar.scratch()
    for _ in range(2):  # a used scratch too
        got = _scalar.quat_to_angles(*quat.tolist(), parsed, buffers)
        assert got == _scalar.quat_to_angles(*quat.tolist(), parsed)
        assert np.array(got).tobytes() == np.array(
            _scalar.quat_to_angles(*quat.tolist(), parsed)).tobytes()
