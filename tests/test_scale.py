"""Scale: every conversion is scale-free over quaternion norms 1e-160 .. 1e160 (issue 16, class 3).

The kernel forms products of two squared terms (``outer * inner``), which over- or underflow
long before the squared norm does (at norms of about 1e+-78 .. 1e+-100 the old guard let
them through and ``b`` came out as pi/2). Every decade of the documented range is tested, in
arrays, on the scalar path and in ``EulerFilter``; the truth is the rotation of the unit
quaternion, built by the independent formulas of ``strategies``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import ALL_SEQS, lock_values, matrix_from_euler, matrix_from_quat, rotation_error

import eulerfilter as ef

#: Every decade of the documented range, both ends included (321 scales).
DECADES = list(range(-160, 161))


def sample_quats(seq: str, rng: np.random.Generator, n: int = 24) -> np.ndarray:
    """Unit quaternions: random ones, at exact lock, and 1e-15 .. 1e-6 rad from lock."""
    angles = rng.uniform(-np.pi, np.pi, (n, 3))
    low, high = lock_values(seq)
    angles[:4, 1] = [low, high, low, high]
    angles[4:8, 1] = [low + 1e-15, high - 1e-12, low + 1e-9, high - 1e-6]
    angles[8:12, 1] = [0.0, np.pi / 2, np.pi, -np.pi / 2]
    quat = Rotation.from_euler(seq, angles).as_quat()
    quat[12] = [0.0, 0.0, 0.0, 1.0]  # largest component exactly 1
    quat[13] = [0.5, -0.5, 0.5, -0.5]
    return quat


@pytest.mark.slow
@pytest.mark.parametrize("seq", ALL_SEQS)
def test_every_decade_arrays(seq):
    """Arrays: 1e-12 rad at every decade, and the same angles as the unit quaternion."""
    rng = np.random.default_rng(sum(map(ord, seq)))
    unit = sample_quats(seq, rng)
    truth = matrix_from_quat(unit)
    base = ef.quat_to_euler(unit, seq)
    failing = []
    for exponent in DECADES:
        # Decimal scales (inexact) with a random mantissa and sign per row.
        scale = rng.uniform(1.0, 10.0, (len(unit), 1)) * 10.0**exponent
        scale *= rng.choice([-1.0, 1.0], (len(unit), 1))
        out = ef.quat_to_euler(unit * scale, seq)
        error = rotation_error(matrix_from_euler(out, seq), truth)
        if not error.max() < 1e-12:
            failing.append(exponent)
        # Off lock the angles themselves agree with the unit quaternion's.
        off = slice(14, None)
        np.testing.assert_allclose(out[off], base[off], rtol=0, atol=1e-13)
    assert failing == []


@pytest.mark.parametrize("seq", ["xyz", "ZXZ", "yxy", "XZY"])
def test_mixed_scales_in_one_batch(seq):
    """One batch whose rows span the whole range: each row as if it came alone."""
    unit = Rotation.random(len(DECADES), random_state=3).as_quat()
    scaled = unit * (10.0 ** np.array(DECADES, dtype=float))[:, None]
    out = ef.quat_to_euler(scaled, seq)
    alone = np.array([ef.quat_to_euler(row, seq) for row in scaled])
    np.testing.assert_array_equal(out, alone)  # the scalar path, bit for bit
    assert rotation_error(matrix_from_euler(out, seq), matrix_from_quat(unit)).max() < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("seq", ALL_SEQS)
def test_powers_of_two_are_bit_identical(seq):
    """``q * 2**k`` gives the angles of ``q`` bit for bit (the rescaling is exact)."""
    rng = np.random.default_rng(11)
    unit = sample_quats(seq, rng)
    base = ef.quat_to_euler(unit, seq)
    for k in range(-531, 532, 7):  # 2**-531 .. 2**531 spans 1e-160 .. 1e160
        np.testing.assert_array_equal(ef.quat_to_euler(np.ldexp(unit, k), seq), base)


@pytest.mark.slow
@pytest.mark.parametrize("seq", ["xyz", "ZXZ", "zxy", "YXY"])
@pytest.mark.parametrize("degrees", [False, True])
def test_every_decade_scalar_path(seq, degrees):
    """One quaternion at a time (the scalar fast path): bit-identical to the arrays."""
    rng = np.random.default_rng(5)
    unit = sample_quats(seq, rng, n=16)
    truth = matrix_from_quat(unit)
    for exponent in DECADES:
        scaled = unit * (rng.uniform(1.0, 10.0) * 10.0**exponent)
        batch = ef.quat_to_euler(scaled, seq, degrees=degrees)
        for row, expected, target in zip(scaled, batch, truth, strict=True):
            single = ef.quat_to_euler(tuple(row.tolist()), seq, degrees=degrees)
            np.testing.assert_array_equal(single, expected)
            assert rotation_error(matrix_from_euler(single, seq, degrees), target) < 1e-11


@pytest.mark.parametrize("seq", ["xyz", "ZXZ"])
def test_every_decade_with_reference(seq):
    """``reference=`` picks from the same triplet whatever the norm."""
    rng = np.random.default_rng(9)
    unit = Rotation.random(30, random_state=4).as_quat()
    reference = rng.uniform(-10, 10, (30, 3))
    base = ef.quat_to_euler(unit, seq, reference=reference)
    for exponent in DECADES:
        out = ef.quat_to_euler(unit * 10.0**exponent, seq, reference=reference)
        np.testing.assert_allclose(out, base, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seq", ["xyz", "ZYZ"])
def test_every_decade_euler_filter(seq):
    """EulerFilter: each frame at another decade gives the curve of the unit quaternions."""
    rng = np.random.default_rng(13)
    steps = Rotation.from_rotvec(rng.normal(scale=0.3, size=(len(DECADES), 3)))
    unit = np.empty((len(DECADES), 4))
    r = Rotation.identity()
    for n, step in enumerate(steps):
        r = step * r
        unit[n] = r.as_quat()
    exponents = rng.permutation(DECADES).astype(float)
    scaled = unit * (10.0**exponents)[:, None] * rng.choice([-1.0, 1.0], (len(unit), 1))
    expected = ef.unroll(ef.quat_to_euler(unit, seq), seq)
    one, batch = ef.EulerFilter(seq), ef.EulerFilter(seq)
    out = np.array([one.update(q) for q in scaled])  # the scalar path, frame by frame
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12)
    whole = batch.update(scaled[:, None, :])  # arrays: one frame of many curves
    np.testing.assert_allclose(whole[:, 0], ef.quat_to_euler(unit, seq), rtol=0, atol=1e-13)
    assert rotation_error(matrix_from_euler(out, seq), matrix_from_quat(unit)).max() < 1e-12


def test_every_decade_unflip_quat():
    """unflip_quat reads only signs: the same flips at every decade, values kept as given."""
    rng = np.random.default_rng(17)
    unit = Rotation.from_rotvec(np.cumsum(rng.normal(scale=0.5, size=(40, 3)), axis=0)).as_quat()
    signs = rng.choice([-1.0, 1.0], (40, 1))
    expected = ef.unflip_quat(unit * signs)
    assert not np.array_equal(expected, unit * signs)  # some flips to undo
    for exponent in DECADES:
        scale = 10.0**exponent
        out = ef.unflip_quat(unit * signs * scale)
        np.testing.assert_array_equal(out, expected * scale)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(
    seq=st.sampled_from(ALL_SEQS),
    angles=st.tuples(*[st.floats(-4.0, 4.0)] * 3),
    exponent=st.integers(-160, 160),
    mantissa=st.floats(1.0, 10.0),
    lock=st.sampled_from([None, 0.0, 1e-15, 1e-9]),
)
def test_any_scale_property(seq, angles, exponent, mantissa, lock):
    """Any rotation (at, near or off lock), any norm in the range: 1e-12 rad, both paths."""
    angles = np.array(angles)
    if lock is not None:
        angles[1] = lock_values(seq)[exponent % 2] + lock
    unit = Rotation.from_euler(seq, angles).as_quat()
    quat = unit * mantissa * 10.0**exponent
    out = ef.quat_to_euler(quat, seq)
    assert rotation_error(matrix_from_euler(out, seq), matrix_from_quat(unit)) < 1e-12
    np.testing.assert_array_equal(ef.quat_to_euler(tuple(quat.tolist()), seq), out)


def test_the_reported_example():
    """``q * 1e-100`` of (0.3, 0.7, 0.1) in xyz gave b = 1.5708 (pi/2)."""
    quat = Rotation.from_euler("xyz", [0.3, 0.7, 0.1]).as_quat()
    for scale in (1e-100, 1e-78, 1e78, 1e100):
        np.testing.assert_allclose(ef.quat_to_euler(quat * scale, "xyz"), [0.3, 0.7, 0.1],
                                   rtol=0, atol=1e-15)
        np.testing.assert_allclose(ef.quat_to_euler(list(quat * scale), "xyz"), [0.3, 0.7, 0.1],
                                   rtol=0, atol=1e-15)


def test_scalar_and_array_guards_agree():
    """The scalar path rescales exactly where the arrays do (same band, same power of two)."""
    from eulerfilter import _convert, _scalar

    assert (_scalar.TINY, _scalar.HUGE) == (_convert.NORM2_LOW, _convert.NORM2_HIGH)
    quat = np.array([[3e-150, -7e-151, 1e-300, 5e-324]])
    _, exponent = np.frexp(np.abs(quat).max())
    np.testing.assert_array_equal(_convert.rescaled(quat), np.ldexp(quat, -exponent))
    assert 0.5 <= np.abs(_convert.rescaled(quat)).max() < 1.0


@pytest.mark.parametrize("seq", ["xyz", "ZXZ"])
def test_beyond_the_range_any_finite_non_zero_quaternion(seq):
    """Norms far beyond the range, up to overflow: the power-of-two scaling is exact.

    (Down to where the components themselves turn subnormal and lose digits: below about
    2**-1017 here; a subnormal-only quaternion still converts, from the digits it has.)
    """
    unit = Rotation.from_euler(seq, [0.3, 0.7, 0.1]).as_quat()
    base = ef.quat_to_euler(unit, seq)
    for k in (-1016, -1000, -900, 900, 1000, 1023):
        quat = np.ldexp(unit, k)
        assert np.all(np.isfinite(quat)) and quat.any()
        np.testing.assert_allclose(ef.quat_to_euler(quat, seq), base, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ef.quat_to_euler(tuple(quat.tolist()), seq), base, rtol=0,
                                   atol=1e-12)
    np.testing.assert_array_equal(ef.quat_to_euler([0.0, 0.0, 0.0, 5e-324], seq), [0, 0, 0])
    np.testing.assert_array_equal(ef.quat_to_euler([0.0, 0.0, 0.0, -1.7e308], seq), [0, 0, 0])
