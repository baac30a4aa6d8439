"""closest_euler against an independent brute force, hand-checked values and bit-identity.

Brute-force cases per full run (from the settings below): ``24 sequences * 2 units *
BATCH_EXAMPLES * BATCH`` rows in ``test_matches_brute_force``, ``24 * QUAT_EXAMPLES * BATCH``
in ``test_quat_and_matrix_reference``, ``24 * 2 * TOL_EXAMPLES * BATCH`` in
``test_brute_force_other_lock_tol`` and ``24 * SCALAR_EXAMPLES`` single cases in
``test_matches_brute_force_single`` (about 1.4 million).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PROPER_SEQS, SEQS, TAIT_BRYAN_SEQS
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import (
    LOCK_SIGNS,
    TWO_PI,
    batches,
    brute_force,
    l1,
    lock_distance,
    lock_values,
    make_batch,
    matrix_from_euler,
    matrix_from_quat,
    rotation_error,
    second_branch,
    triplet_and_reference,
)

import eulerfilter as ef

BATCH = 2000
BATCH_EXAMPLES = 10
QUAT_EXAMPLES = 5
TOL_EXAMPLES = 3
SCALAR_EXAMPLES = 50


def assert_optimal(out, angles, reference, seq, degrees=False, lock_tol=1e-9, rotation=None):
    """``out`` is the L1-closest triplet to ``reference`` among those equivalent to ``angles``.

    Off lock: same rotation (1e-12 rad; 1e-11 in degrees) and the brute-force distance.
    Within ``lock_tol`` of lock: on the continuum (rotation moved by at most pi * lock_tol) and
    the continuum optimum (up to twice the lock distance, for the middle angle). Within a few ulps of the ``lock_tol`` boundary either answer passes.
    """
    out = np.asarray(out).reshape(-1, 3)
    angles, reference = np.broadcast_arrays(np.asarray(angles, float), np.asarray(reference))
    angles, reference = angles.reshape(-1, 3), reference.reshape(-1, 3)
    discrete, _, continuum, lock_dist = brute_force(angles, reference, seq, degrees)
    period = 360.0 if degrees else TWO_PI
    tol = np.rad2deg(lock_tol) if degrees else lock_tol
    band = 1e-6 * tol + 256 * np.finfo(float).eps * period
    locked = lock_dist < tol - band
    unlocked = lock_dist > tol + band
    dist = l1(out, reference)
    slack = 64 * np.finfo(float).eps * (np.abs(reference).sum(axis=-1) + 3 * period)
    # At lock the library keeps the given branch's middle angle; the mirrored one is 2 * the
    # lock distance away, so the continuum optimum may be missed by at most that much.
    low = np.where(locked, continuum, discrete) - slack
    high = np.where(locked, continuum + 2 * lock_dist, discrete) + slack
    exact = locked | unlocked
    bad = exact & ((dist < low) | (dist > high))
    assert not bad.any(), _worst(bad.astype(float), angles, reference, out)
    near = np.where(unlocked, 0.0, 2 * lock_dist)
    assert np.all(dist <= discrete + near + slack), _worst(dist - discrete - near - slack,
                                                            angles, reference, out)

    target = matrix_from_euler(angles, seq, degrees) if rotation is None else rotation
    err = rotation_error(matrix_from_euler(out, seq, degrees), target.reshape(-1, 3, 3))
    allowed = np.where(unlocked, 1e-11 if degrees else 1e-12, np.pi * lock_tol * 1.01 + 1e-12)
    assert np.all(err <= allowed), _worst(err - allowed, angles, reference, out)


def _worst(excess, angles, reference, out):
    i = int(np.argmax(excess))
    return f"row {i}: angles={angles[i]!r} reference={reference[i]!r} got={out[i]!r}"


# --------------------------------------------------------------------------- brute force


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=BATCH_EXAMPLES, deadline=None)
@given(data=st.data())
def test_matches_brute_force(seq, degrees, data):
    angles, reference = data.draw(batches(seq, BATCH, degrees))
    out = ef.closest_euler(angles, seq, reference=reference, degrees=degrees)
    assert out.shape == angles.shape and out.dtype == np.float64
    assert_optimal(out, angles, reference, seq, degrees)


@pytest.mark.slow
@pytest.mark.parametrize("lock_tol", [0.0, 1e-6])
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=TOL_EXAMPLES, deadline=None)
@given(data=st.data())
def test_brute_force_other_lock_tol(seq, lock_tol, data):
    angles, reference = data.draw(batches(seq, BATCH))
    out = ef.closest_euler(angles, seq, reference=reference, lock_tol=lock_tol)
    assert_optimal(out, angles, reference, seq, lock_tol=lock_tol)


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=SCALAR_EXAMPLES, deadline=None)
@given(data=st.data())
def test_matches_brute_force_single(seq, data):
    angles, reference = data.draw(triplet_and_reference(seq))
    out = ef.closest_euler(angles, seq, reference=reference)
    assert out.shape == (3,)
    assert_optimal(out, angles, reference, seq)


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=QUAT_EXAMPLES, deadline=None)
@given(data=st.data())
def test_quat_and_matrix_reference(seq, data):
    """quat_to_euler / matrix_to_euler with reference= reach the brute-force optimum."""
    angles, reference = data.draw(batches(seq, BATCH))
    quat = Rotation.from_euler(seq, angles).as_quat()
    rotation = matrix_from_quat(quat)
    canonical = ef.quat_to_euler(quat, seq)
    out_q = ef.quat_to_euler(quat, seq, reference=reference)
    assert_optimal(out_q, canonical, reference, seq, rotation=rotation)
    assert np.array_equal(out_q, ef.closest_euler(canonical, seq, reference=reference))
    out_m = ef.matrix_to_euler(rotation, seq, reference=reference)
    assert_optimal(out_m, ef.matrix_to_euler(rotation, seq), reference, seq, rotation=rotation)
    # Same optimum from both inputs, except where rounding puts one canonical middle angle
    # inside lock_tol and the other outside (the lock_tol boundary itself).
    lock_dist = lock_distance(canonical[:, 1], seq)[0]
    clear = np.abs(lock_dist - 1e-9) > 1e-14
    diff = np.abs(l1(out_q, reference) - l1(out_m, reference))
    assert np.all(diff[clear] <= 1e-9 + 2 * lock_dist[clear])


# --------------------------------------------------------------------------- hand-checked


def test_zxy_lock_hand_checked():
    """Extrinsic zxy, degrees: (180, -90, 0) and (0, -90, 180) are one orientation, at lock."""
    m1 = matrix_from_euler([180.0, -90.0, 0.0], "zxy", degrees=True)
    m2 = matrix_from_euler([0.0, -90.0, 180.0], "zxy", degrees=True)
    assert rotation_error(m1, m2) < 1e-15
    # Only first + last (= 180) is fixed: moving along it keeps the rotation.
    m3 = matrix_from_euler([100.0, -90.0, 80.0], "zxy", degrees=True)
    assert rotation_error(m1, m3) < 1e-15
    assert LOCK_SIGNS[("zxy", False)] == 1
    ref = [170.0, -80.0, 10.0]
    for given_angles in ([180.0, -90.0, 0.0], [0.0, -90.0, 180.0]):
        out = ef.closest_euler(given_angles, "zxy", reference=ref, degrees=True)
        assert np.array_equal(out, [170.0, -90.0, 10.0])


@pytest.mark.parametrize("seq", TAIT_BRYAN_SEQS)
def test_tait_bryan_second_branch_hand_checked(seq):
    out = ef.closest_euler([200.0, 120.0, 10.0], seq, reference=[15, 65, -165], degrees=True)
    assert np.array_equal(out, [20.0, 60.0, -170.0])
    same = np.array([200.0, 120.0, 10.0])
    out = ef.closest_euler(same, seq, reference=[190, 110, 20], degrees=True)
    assert np.array_equal(out, same)
    assert rotation_error(
        matrix_from_euler([20.0, 60.0, -170.0], seq, degrees=True),
        matrix_from_euler(same, seq, degrees=True),
    ) < 1e-14


@pytest.mark.parametrize("seq", PROPER_SEQS)
def test_proper_second_branch_negates_middle(seq):
    out = ef.closest_euler([200.0, 120.0, 10.0], seq, reference=[15, -115, -165], degrees=True)
    assert np.array_equal(out, [20.0, -120.0, -170.0])
    assert rotation_error(
        matrix_from_euler([20.0, -120.0, -170.0], seq, degrees=True),
        matrix_from_euler([200.0, 120.0, 10.0], seq, degrees=True),
    ) < 1e-14
    # The Tait-Bryan reflection (180 - b) is *not* a solution of a proper sequence.
    wrong = matrix_from_euler([20.0, 60.0, -170.0], seq, degrees=True)
    assert rotation_error(wrong, matrix_from_euler([200.0, 120.0, 10.0], seq, True)) > 0.1


@pytest.mark.parametrize(
    ("given_angles", "reference", "expected"),
    [
        # On the optimal segment (a' in [170, 180], c' = 180 - a'): kept bit-identically.
        ([175.0, -90.0, 5.0], [170.0, -80.0, 0.0], [175.0, -90.0, 5.0]),
        ([180.0, -90.0, 0.0], [170.0, -80.0, 0.0], [180.0, -90.0, 0.0]),
        ([170.0, -90.0, 10.0], [170.0, -80.0, 0.0], [170.0, -90.0, 10.0]),
        # Off the segment: the residual (10) is split evenly.
        ([185.0, -90.0, -5.0], [170.0, -80.0, 0.0], [175.0, -90.0, 5.0]),
        ([0.0, -90.0, 180.0], [170.0, -80.0, 0.0], [175.0, -90.0, 5.0]),
        # Residual 0 but off the segment: the reference's outer angles exactly.
        ([175.0, -90.0, 5.0], [170.0, -80.0, 10.0], [170.0, -90.0, 10.0]),
        # Needs a whole turn first (540 - 360 = 180), then is on the segment.
        ([540.0, -90.0, 0.0], [170.0, -80.0, 0.0], [180.0, -90.0, 0.0]),
    ],
)
def test_lock_keep_or_split(given_angles, reference, expected):
    out = ef.closest_euler(given_angles, "zxy", reference=reference, degrees=True)
    assert np.array_equal(out, expected)


def test_lock_split_with_minus_sign():
    """Proper "ZXZ" at b = 180 (s = -1): only a - c is fixed; the split keeps a - c."""
    assert LOCK_SIGNS[("ZXZ", True)] == -1
    out = ef.closest_euler([50.0, 180.0, 10.0], "ZXZ", reference=[0.0, 170.0, 0.0], degrees=True)
    # a - c = 40, reference a - c = 0: residual 40, a' = 20, c' = -20.
    assert np.array_equal(out, [20.0, 180.0, -20.0])
    before = matrix_from_euler([50.0, 180.0, 10.0], "ZXZ", degrees=True)
    assert rotation_error(matrix_from_euler(out, "ZXZ", degrees=True), before) < 1e-14


def test_ties_go_to_first_branch():
    # Tait-Bryan: (0, 0, 0) and (180, 180, 180) are both 270 away from (90, 90, 90).
    out = ef.closest_euler([0.0, 0.0, 0.0], "xyz", reference=[90.0, 90.0, 90.0], degrees=True)
    assert np.array_equal(out, [0.0, 0.0, 0.0])
    out = ef.closest_euler([180.0, 180.0, 180.0], "xyz", reference=[90, 90, 90], degrees=True)
    assert np.array_equal(out, [180.0, 180.0, 180.0])
    # Proper: (0, 60, 0) and (180, -60, 180) are both 240 away from (90, 0, 90).
    out = ef.closest_euler([0.0, 60.0, 0.0], "ZXZ", reference=[90.0, 0.0, 90.0], degrees=True)
    assert np.array_equal(out, [0.0, 60.0, 0.0])


@pytest.mark.parametrize("seq", SEQS)
def test_lock_continuum_is_the_same_rotation(seq):
    """Moving along the continuum by the numeric sign keeps the rotation for both locks."""
    for upper in (False, True):
        b = lock_values(seq, 360.0)[int(upper)]
        s = LOCK_SIGNS[(seq, upper)]
        out = ef.closest_euler([40.0, b, 30.0], seq, reference=[0.0, b, 0.0], degrees=True)
        if s == 1:  # u = 40, v = 30 move the same way: already on the optimal segment
            assert np.array_equal(out, [40.0, b, 30.0])
        else:  # u = 40, v = -30: the residual 10 is split evenly
            assert np.array_equal(out, [5.0, b, -5.0])
        assert rotation_error(
            matrix_from_euler(out, seq, True), matrix_from_euler([40.0, b, 30.0], seq, True)
        ) < 1e-14


# --------------------------------------------------------------------------- bit-identity


@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
@pytest.mark.parametrize("seq", SEQS)
def test_closest_to_itself_is_bit_identical(seq, degrees, rng):
    angles, _ = make_batch(seq, int(rng.integers(2**32)), "equal",
                                                     degrees=degrees)
    angles[::7] = np.round(angles[::7])  # also whole numbers, e.g. exact lock values
    out = ef.closest_euler(angles, seq, reference=angles, degrees=degrees)
    assert np.array_equal(out, angles)
    noisy = angles + 1e-3 * rng.normal(size=angles.shape)
    out = ef.closest_euler(angles, seq, reference=noisy, degrees=degrees)
    off_lock = ~np.isclose(np.cos(np.deg2rad(angles[:, 1]) if degrees else angles[:, 1]) ** 2,
                           0.0 if seq[0].lower() != seq[2].lower() else 1.0, atol=1e-6)
    assert np.array_equal(out[off_lock], angles[off_lock])


@pytest.mark.parametrize("seq", SEQS)
def test_negative_zero_survives(seq):
    angles = np.array([[-0.0, 0.25, -0.0], [-0.0, -0.0, -0.0], [-0.0, 0.5, 1.0], [1.0, 0.5, -0.0]])
    out = ef.closest_euler(angles, seq, reference=np.zeros(3) + 1e-3)
    assert np.array_equal(out, angles)
    assert np.array_equal(np.signbit(out), np.signbit(angles))


@pytest.mark.parametrize("seq", SEQS)
def test_degrees_shift_by_exactly_360(seq):
    angles = np.array([0.1, 12.3, -179.9])
    out = ef.closest_euler(angles, seq, reference=[360.0, 12.0, -540.0], degrees=True)
    assert np.array_equal(out, [0.1 + 360.0, 12.3, -179.9 - 360.0])
    out = ef.closest_euler(angles, seq, reference=[0.2, 12.0, -180.0], degrees=True)
    assert np.array_equal(out, angles)


@pytest.mark.parametrize("seq", SEQS)
def test_idempotent(seq, rng):
    angles, reference = make_batch(seq, int(rng.integers(2**32)), "far")
    once = ef.closest_euler(angles, seq, reference=reference)
    twice = ef.closest_euler(once, seq, reference=reference)
    # A middle angle a few ulps from the lock_tol boundary may change sides when shifted by
    # whole turns (rounding of the mod); everywhere else the result is a fixed point.
    clear = np.abs(lock_distance(angles[:, 1], seq)[0] - 1e-9) > 1e-13
    assert clear.sum() > 1500
    assert np.array_equal(once[clear], twice[clear])


# --------------------------------------------------------------------------- lock_tol


@pytest.mark.parametrize("seq", SEQS)
def test_lock_tol_decides_continuum(seq):
    b = lock_values(seq)[1] + 1e-7
    angles = np.array([0.7, b, -0.4])
    s = LOCK_SIGNS[(seq, True)]
    ref_c = 0.9 * s - 0.4  # u = 0.7, v = s * (-0.4 - ref_c) = -0.9: off the optimal segment
    reference = np.array([0.0, b, ref_c])
    exact = ef.closest_euler(angles, seq, reference=reference)  # 1e-7 > lock_tol: discrete
    assert np.array_equal(exact, angles)
    loose = ef.closest_euler(angles, seq, reference=reference, lock_tol=1e-6)
    # The residual u + v = -0.2 is split evenly: -0.1 each, the third through s.
    assert np.allclose(loose, [-0.1, b, ref_c - 0.1 * s], rtol=0, atol=1e-15)
    moved = rotation_error(matrix_from_euler(loose, seq), matrix_from_euler(angles, seq))
    assert 0 < moved <= np.pi * 1e-6


@pytest.mark.parametrize("seq", SEQS)
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_lock_tol_just_inside_on_both_sides(seq, side):
    """A middle angle just inside lock_tol of either lock, on either side, counts as locked."""
    for upper, lock in enumerate(lock_values(seq)):
        b = lock + side * 0.999e-9
        s = LOCK_SIGNS[(seq, bool(upper))]
        ref_c = 0.3 + 0.5 * s  # u = 0.5, v = -0.5: split, residual 0, the reference's outer angles
        out = ef.closest_euler([0.5, b, 0.3], seq, reference=[0.0, b, ref_c])
        assert np.array_equal(out, [0.0, b, ref_c]), (lock, side, out)
        # Just outside: discrete candidates only, the input is already closest.
        b = lock + side * 1.001e-9
        out = ef.closest_euler([0.5, b, 0.3], seq, reference=[0.0, b, ref_c])
        assert np.array_equal(out, [0.5, b, 0.3]), (lock, side, out)


@pytest.mark.parametrize("seq", PROPER_SEQS)
@pytest.mark.parametrize("b", [1e-9, -1e-9])
def test_lock_tol_boundary_is_symmetric(seq, b):
    """Proper lock at 0: b = +lock_tol and b = -lock_tol (both exact floats, both exactly
    lock_tol away) must be treated alike ("within lock_tol" includes the boundary)."""
    s = LOCK_SIGNS[(seq, False)]
    ref_c = 0.3 + 0.5 * s
    out = ef.closest_euler([0.5, b, 0.3], seq, reference=[0.0, b, ref_c])
    assert np.array_equal(out, [0.0, b, ref_c])


# --------------------------------------------------------------------------- shapes


def test_broadcasting_and_empty():
    angles = np.arange(30.0).reshape(2, 5, 3)
    out = ef.closest_euler(angles, "xyz", reference=[400.0, 0.0, 0.0], degrees=True)
    assert out.shape == (2, 5, 3)
    for idx in np.ndindex(2, 5):
        assert np.array_equal(
            out[idx], ef.closest_euler(angles[idx], "xyz", reference=[400, 0, 0], degrees=True)
        )
    out = ef.closest_euler([10.0, 20.0, 30.0], "xyz", reference=np.zeros((4, 1, 3)))
    assert out.shape == (4, 1, 3)
    assert ef.closest_euler(np.zeros((0, 3)), "ZXZ", reference=[1.0, 2.0, 3.0]).shape == (0, 3)
    assert ef.closest_euler(np.zeros((2, 0, 3)), "ZXZ", reference=np.zeros(3)).shape == (2, 0, 3)


def test_float32_and_int_input():
    out = ef.closest_euler(np.array([200, 120, 10], np.float32), "xyz",
                           reference=np.array([15, 65, -165], np.int64), degrees=True)
    assert out.dtype == np.float64
    assert np.array_equal(out, [20.0, 60.0, -170.0])


def test_second_branch_helper_is_a_solution():
    """Guard for the test helper itself: both branches give the same rotation."""
    rng = np.random.default_rng(1)
    for seq in SEQS:
        angles = rng.uniform(-3, 3, (50, 3))
        err = rotation_error(
            matrix_from_euler(angles, seq), matrix_from_euler(second_branch(angles, seq), seq)
        )
        assert err.max() < 1e-14
