"""Conversions for all 24 sequences: against hand-built matrices and scipy, accuracy at every
distance from gimbal lock, canonical ranges, shapes and dtypes, and the tool mappings."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import PROPER_SEQS, SEQS, TAIT_BRYAN_SEQS
from hypothesis import given, settings
from scipy.spatial.transform import Rotation
from strategies import (
    LOCK_DISTANCES,
    elementary,
    is_proper,
    lock_values,
    matrix_from_euler,
    matrix_from_quat,
    rotation_error,
    unit_quats,
)

import eulerfilter as ef

#: transforms3d-style grid: multiples of pi/2 mixed with random values (singular on purpose).
GRID = np.array(np.meshgrid(*[np.arange(-4, 5) * np.pi / 2] * 3)).reshape(3, -1).T


def random_angles(rng, n=500):
    return np.concatenate([rng.uniform(-2 * np.pi, 2 * np.pi, (n, 3)), GRID])


def random_quats(rng, n=2000):
    q = rng.normal(size=(n, 4))
    return q * rng.choice([-1.0, 1.0], (n, 1))


def assert_in_canonical_range(angles, seq, degrees=False):
    half = 180.0 if degrees else np.pi
    assert np.all(np.abs(angles[..., 0]) <= half) and np.all(np.abs(angles[..., 2]) <= half)
    if is_proper(seq):
        assert np.all((angles[..., 1] >= 0) & (angles[..., 1] <= half))
    else:
        assert np.all(np.abs(angles[..., 1]) <= half / 2)


# --------------------------------------------------------------------------- euler -> quat/matrix


def test_euler_to_matrix_matches_hand_built(seq, rng):
    angles = random_angles(rng)
    assert np.abs(ef.euler_to_matrix(angles, seq) - matrix_from_euler(angles, seq)).max() < 1e-14


def test_euler_to_matrix_matches_scipy(seq, rng):
    angles = random_angles(rng)
    expected = Rotation.from_euler(seq, angles).as_matrix()
    assert np.abs(ef.euler_to_matrix(angles, seq) - expected).max() < 1e-14


def test_euler_to_quat_matches_scipy(seq, rng):
    angles = random_angles(rng)
    quat = ef.euler_to_quat(angles, seq)
    expected = Rotation.from_euler(seq, angles).as_quat()
    sign = np.sign(np.sum(quat * expected, axis=-1, keepdims=True))
    assert np.abs(quat - sign * expected).max() < 1e-15 * 4
    assert np.allclose(np.linalg.norm(quat, axis=-1), 1.0, rtol=0, atol=1e-15)


def test_euler_to_quat_scalar_first_and_degrees(seq, rng):
    angles = rng.uniform(-400, 400, (100, 3))
    quat = ef.euler_to_quat(np.deg2rad(angles), seq)
    assert np.array_equal(ef.euler_to_quat(angles, seq, degrees=True), quat)
    assert np.array_equal(ef.euler_to_quat(angles, seq, degrees=True, scalar_first=True),
                          quat[:, [3, 0, 1, 2]])
    assert np.array_equal(ef.euler_to_matrix(angles, seq, degrees=True),
                          ef.euler_to_matrix(np.deg2rad(angles), seq))


def test_huge_angles(seq):
    angles = np.array([[1e6, -3e5, 7.5e5], [1e6 + 0.5, 2.0, -1e6]])
    assert np.abs(ef.euler_to_matrix(angles, seq) - matrix_from_euler(angles, seq)).max() < 1e-9
    back = ef.quat_to_euler(ef.euler_to_quat(angles, seq), seq)
    assert rotation_error(matrix_from_euler(back, seq), matrix_from_euler(angles, seq)).max() < 1e-9


# --------------------------------------------------------------------------- quat/matrix -> euler


def test_quat_to_euler_accuracy_and_range(seq, rng):
    quat = random_quats(rng)
    angles = ef.quat_to_euler(quat, seq)
    assert_in_canonical_range(angles, seq)
    assert rotation_error(matrix_from_euler(angles, seq), matrix_from_quat(quat)).max() < 1e-12
    deg = ef.quat_to_euler(quat, seq, degrees=True)
    assert_in_canonical_range(deg, seq, degrees=True)
    assert rotation_error(matrix_from_euler(deg, seq, True), matrix_from_quat(quat)).max() < 1e-11


def test_matrix_to_euler_accuracy_and_range(seq, rng):
    matrix = matrix_from_quat(random_quats(rng))
    angles = ef.matrix_to_euler(matrix, seq)
    assert_in_canonical_range(angles, seq)
    assert rotation_error(matrix_from_euler(angles, seq), matrix).max() < 1e-12


def test_matrix_to_euler_half_turns(seq, rng):
    """Rotations by (nearly) pi: trace near -1, where a trace-based formula loses everything."""
    axes = rng.normal(size=(300, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    angle = np.pi - np.concatenate([np.zeros(100), 10.0 ** rng.uniform(-15, -3, 200)])
    matrix = Rotation.from_rotvec(axes * angle[:, None]).as_matrix()
    out = ef.matrix_to_euler(matrix, seq)
    assert rotation_error(matrix_from_euler(out, seq), matrix).max() < 1e-12


def test_canonical_agrees_with_scipy_off_lock(seq, rng):
    quat = random_quats(rng)
    ours = ef.quat_to_euler(quat, seq)
    theirs = Rotation.from_quat(quat).as_euler(seq)
    far = np.abs(ours[:, 1] - np.array(lock_values(seq))[:, None]).min(axis=0) > 1e-3
    diff = np.abs((ours - theirs + np.pi) % (2 * np.pi) - np.pi)
    assert far.sum() > 1500
    assert diff[far].max() < 1e-12


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(quat=unit_quats())
@pytest.mark.parametrize("seq", SEQS)
def test_quat_to_euler_any_norm_and_sign(seq, quat):
    angles = ef.quat_to_euler(quat, seq)
    assert_in_canonical_range(angles, seq)
    assert rotation_error(matrix_from_euler(angles, seq), matrix_from_quat(quat)) < 1e-12
    assert np.allclose(ef.quat_to_euler(-quat, seq), angles, rtol=0, atol=1e-15) or (
        rotation_error(matrix_from_euler(ef.quat_to_euler(-quat, seq), seq),
                       matrix_from_quat(quat)) < 1e-12
    )


@pytest.mark.parametrize("scale", [1e-300, 1e-150, 1e150, 1e300])
def test_extreme_quaternion_norms(seq, rng, scale):
    quat = random_quats(rng, 200)
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    out = ef.quat_to_euler(quat * scale, seq)
    assert np.all(np.isfinite(out))
    assert np.allclose(out, ef.quat_to_euler(quat, seq), rtol=0, atol=1e-14)


@pytest.mark.parametrize("distance", LOCK_DISTANCES)
@pytest.mark.parametrize("upper", [False, True], ids=["lower", "upper"])
@pytest.mark.parametrize("side", [1.0, -1.0], ids=["plus", "minus"])
def test_accuracy_near_lock(seq, distance, upper, side, rng):
    """1e-12 rad (1e-11 rad in degrees) at 0, 1e-15, ..., 1e-6 from both locks, both sides."""
    n = 200
    angles = rng.uniform(-np.pi, np.pi, (n, 3))
    angles[:, 1] = lock_values(seq)[int(upper)] + side * distance
    quat = Rotation.from_euler(seq, angles).as_quat()
    target = matrix_from_quat(quat)
    for out, degrees, tol in [
        (ef.quat_to_euler(quat, seq), False, 1e-12),
        (ef.matrix_to_euler(target, seq), False, 1e-12),
        (ef.quat_to_euler(quat, seq, degrees=True), True, 1e-11),
        (ef.matrix_to_euler(target, seq, degrees=True), True, 1e-11),
        (ef.quat_to_euler(quat[:, [3, 0, 1, 2]], seq, scalar_first=True), False, 1e-12),
    ]:
        assert_in_canonical_range(out, seq, degrees)
        assert rotation_error(matrix_from_euler(out, seq, degrees), target).max() < tol


@pytest.mark.parametrize("distance", [1e-12, 1e-9, 1e-8])
def test_better_than_scipy_inside_its_lock_band(seq, distance, rng):
    """scipy's as_euler treats |b - lock| < ~1e-7 as locked and loses about that much."""
    angles = rng.uniform(-np.pi, np.pi, (200, 3))
    angles[:, 1] = lock_values(seq)[1] - distance if not is_proper(seq) else distance
    rot = Rotation.from_euler(seq, angles)
    target = matrix_from_quat(rot.as_quat())
    with pytest.warns(UserWarning, match="Gimbal lock detected"):
        theirs = rot.as_euler(seq)
    ours = ef.quat_to_euler(rot, seq)
    err_theirs = rotation_error(matrix_from_euler(theirs, seq), target).max()
    err_ours = rotation_error(matrix_from_euler(ours, seq), target).max()
    assert err_ours < 1e-12
    assert err_theirs > 0.5 * distance


@pytest.mark.parametrize("seq", TAIT_BRYAN_SEQS)
@pytest.mark.parametrize("b", [np.pi / 2, -np.pi / 2])
def test_exact_lock_third_angle_zero_tait_bryan(seq, b):
    angles = np.array([[0.3, b, 0.0], [0.0, b, -1.1], [2.5, b, 2.0]])
    out = ef.quat_to_euler(Rotation.from_euler(seq, angles), seq)
    assert np.all(out[:, 2] == 0.0)
    assert np.allclose(out[:, 1], b, rtol=0, atol=1e-15)
    assert rotation_error(matrix_from_euler(out, seq), matrix_from_euler(angles, seq)).max() < 1e-14


@pytest.mark.parametrize("seq", PROPER_SEQS)
def test_exact_lock_third_angle_zero_proper(seq):
    angles = np.array([[0.3, 0.0, 0.2], [0.3, np.pi, 0.2], [-2.0, 0.0, -2.0]])
    out = ef.quat_to_euler(ef.euler_to_quat(angles, seq), seq)
    assert np.all(out[:, 2] == 0.0)
    assert np.allclose(out[:, 1], [0.0, np.pi, 0.0], rtol=0, atol=1e-15)
    assert np.allclose(out[:, 0], [0.5, 0.1, 2 * np.pi - 4.0],
                       rtol=0, atol=1e-15)


def test_identity(seq):
    for out in (ef.quat_to_euler([0, 0, 0, 1.0], seq), ef.matrix_to_euler(np.eye(3), seq)):
        assert np.array_equal(out, [0.0, 0.0, 0.0])


def test_round_trip_euler_quat_euler(seq, rng):
    """Canonical input triplets off lock come back (angles, not only rotations)."""
    angles = rng.uniform(-3.0, 3.0, (500, 3))
    angles[:, 1] = rng.uniform(0.1, 3.0, 500) if is_proper(seq) else rng.uniform(-1.5, 1.5, 500)
    assert np.allclose(ef.quat_to_euler(ef.euler_to_quat(angles, seq), seq), angles,
                       rtol=0, atol=1e-13)
    assert np.allclose(ef.matrix_to_euler(ef.euler_to_matrix(angles, seq), seq), angles,
                       rtol=0, atol=1e-13)


# --------------------------------------------------------------------------- shapes and types


def test_broadcasting_leading_dimensions(seq, rng):
    quat = random_quats(rng, 24).reshape(2, 3, 4, 4)
    out = ef.quat_to_euler(quat, seq)
    assert out.shape == (2, 3, 4, 3)
    assert np.array_equal(out[1, 2], ef.quat_to_euler(quat[1, 2], seq))
    assert np.array_equal(out[1, 2, 3], ef.quat_to_euler(quat[1, 2, 3], seq))
    assert ef.euler_to_quat(out, seq).shape == (2, 3, 4, 4)
    matrix = ef.euler_to_matrix(out, seq)
    assert matrix.shape == (2, 3, 4, 3, 3)
    assert ef.matrix_to_euler(matrix, seq).shape == (2, 3, 4, 3)
    ref = np.zeros((5, 1, 1, 1, 3))
    assert ef.quat_to_euler(quat, seq, reference=ref).shape == (5, 2, 3, 4, 3)


def test_empty_arrays(seq):
    assert ef.euler_to_quat(np.zeros((0, 3)), seq).shape == (0, 4)
    assert ef.euler_to_matrix(np.zeros((2, 0, 3)), seq).shape == (2, 0, 3, 3)
    assert ef.quat_to_euler(np.zeros((0, 4)), seq).shape == (0, 3)
    assert ef.quat_to_euler(np.zeros((0, 4)), seq, reference=[1, 2, 3]).shape == (0, 3)
    assert ef.matrix_to_euler(np.zeros((0, 3, 3)), seq).shape == (0, 3)


def test_float32_input(seq, rng):
    quat = random_quats(rng, 300).astype(np.float32)
    out = ef.quat_to_euler(quat, seq)
    assert out.dtype == np.float64
    assert rotation_error(matrix_from_euler(out, seq), matrix_from_quat(quat.astype(float))).max() < 1e-12
    angles = rng.uniform(-3, 3, (300, 3)).astype(np.float32)
    assert ef.euler_to_quat(angles, seq).dtype == np.float64
    assert np.abs(ef.euler_to_matrix(angles, seq) - matrix_from_euler(angles.astype(float), seq)).max() < 1e-14


def test_rotation_objects(seq, rng):
    rot = Rotation.random(100, random_state=rng)
    expected = ef.quat_to_euler(rot.as_quat(), seq)
    assert np.array_equal(ef.quat_to_euler(rot, seq), expected)
    # A Rotation is always read scalar-last: scalar_first does not apply to it.
    assert np.array_equal(ef.quat_to_euler(rot, seq, scalar_first=True), expected)
    assert ef.quat_to_euler(rot[0], seq).shape == (3,)


def test_scalar_first_input(seq, rng):
    quat = random_quats(rng, 100)
    assert np.array_equal(ef.quat_to_euler(quat[:, [3, 0, 1, 2]], seq, scalar_first=True),
                          ef.quat_to_euler(quat, seq))


def test_int_and_list_input():
    assert np.array_equal(ef.quat_to_euler([0, 0, 0, 2], "xyz"), [0.0, 0.0, 0.0])
    out = ef.matrix_to_euler([[0, -1, 0], [1, 0, 0], [0, 0, 1]], "ZYX", degrees=True)
    assert np.allclose(out, [90.0, 0.0, 0.0], rtol=0, atol=1e-13)


# --------------------------------------------------------------------------- tool mappings

BLENDER_ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


@pytest.mark.parametrize("order", BLENDER_ORDERS)
def test_blender_maya_rotation_order(order, rng):
    """Blender/Maya order "XYZ": X applied first (R = Rz @ Ry @ Rx), triplet stored by axis
    name (rx, ry, rz). Here: seq = order.lower(), angles picked from (rx, ry, rz) in order."""
    rx, ry, rz = rng.uniform(-3, 3, 3)
    by_name = {"X": rx, "Y": ry, "Z": rz}
    first, second, third = (elementary(ax, by_name[ax]) for ax in order)
    expected = third @ second @ first
    angles = [by_name[ax] for ax in order]
    assert np.abs(ef.euler_to_matrix(angles, order.lower()) - expected).max() < 1e-15
    if order == "XYZ":
        hand = elementary("z", rz) @ elementary("y", ry) @ elementary("x", rx)
        assert np.abs(ef.euler_to_matrix([rx, ry, rz], "xyz") - hand).max() < 1e-15


@pytest.mark.parametrize("channels", BLENDER_ORDERS)
def test_bvh_channel_order(channels, rng):
    """BVH "CHANNELS 3 Zrotation Xrotation Yrotation": R = Rz @ Rx @ Ry, i.e. seq "ZXY" with
    the values in channel order."""
    values = rng.uniform(-3, 3, 3)
    expected = (elementary(channels[0], values[0]) @ elementary(channels[1], values[1])
                @ elementary(channels[2], values[2]))
    assert np.abs(ef.euler_to_matrix(values, channels) - expected).max() < 1e-15


def test_bvh_zxy_degrees():
    z, x, y = 30.0, -45.0, 60.0
    expected = (elementary("z", np.deg2rad(z)) @ elementary("x", np.deg2rad(x))
                @ elementary("y", np.deg2rad(y)))
    assert np.abs(ef.euler_to_matrix([z, x, y], "ZXY", degrees=True) - expected).max() < 1e-15


def test_scipy_same_seq(seq, rng):
    angles = rng.uniform(-3, 3, (50, 3))
    assert np.abs(ef.euler_to_matrix(angles, seq)
                  - Rotation.from_euler(seq, angles).as_matrix()).max() < 1e-14
    deg = np.rad2deg(angles)
    assert np.abs(ef.euler_to_matrix(deg, seq, degrees=True)
                  - Rotation.from_euler(seq, deg, degrees=True).as_matrix()).max() < 1e-14


@pytest.mark.parametrize(
    ("axes", "seq"), [("sxyz", "xyz"), ("rzyx", "ZYX"), ("szxz", "zxz"), ("rxyx", "XYX")]
)
def test_transforms3d_naming(axes, seq, rng):
    """transforms3d: 's' = static (extrinsic, first letter first), 'r' = rotating (intrinsic);
    euler2mat(ai, aj, ak, axes) with ai about the first letter."""
    ai, aj, ak = rng.uniform(-3, 3, 3)
    m = [elementary(axes[n + 1], v) for n, v in enumerate((ai, aj, ak))]
    expected = m[2] @ m[1] @ m[0] if axes[0] == "s" else m[0] @ m[1] @ m[2]
    assert np.abs(ef.euler_to_matrix([ai, aj, ak], seq) - expected).max() < 1e-15


def test_scipy_warning_is_scipys_own():
    """Our conversions never warn at lock (pytest turns warnings into errors)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ef.quat_to_euler(Rotation.from_euler("xyz", [0.1, np.pi / 2, 0.2]), "xyz")


def test_matrix_to_euler_accepts_a_rotation_object(seq):
    rotation = Rotation.from_rotvec([[0.3, -0.2, 0.5], [1.0, 2.0, -0.5]])
    np.testing.assert_allclose(
        ef.matrix_to_euler(rotation, seq), ef.matrix_to_euler(rotation.as_matrix(), seq),
        rtol=0, atol=0)
