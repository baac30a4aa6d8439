"""reorder: the same rotations in another sequence, canonical or next to a reference."""

from __future__ import annotations

import numpy as np
import pytest
from strategies import brute_force, l1, lock_distance, matrix_from_euler, rotation_error

import eulerfilter as ef

TARGETS = ["xyz", "ZXY", "zxz", "YXY"]


@pytest.mark.parametrize("new_seq", TARGETS)
def test_same_rotation_canonical(seq, new_seq, rng):
    angles = rng.uniform(-7, 7, (500, 3))
    out = ef.reorder(angles, seq, new_seq)
    assert out.shape == (500, 3)
    err = rotation_error(matrix_from_euler(out, new_seq), matrix_from_euler(angles, seq))
    assert err.max() < 1e-12
    assert np.array_equal(out, ef.quat_to_euler(ef.euler_to_quat(angles, seq), new_seq))


@pytest.mark.parametrize("new_seq", TARGETS)
def test_with_reference_is_the_closest(seq, new_seq, rng):
    angles = rng.uniform(-7, 7, (2000, 3))
    reference = rng.uniform(-20 * np.pi, 20 * np.pi, (2000, 3))
    out = ef.reorder(angles, seq, new_seq, reference=reference)
    canonical = ef.reorder(angles, seq, new_seq)
    discrete, _, continuum, lock_dist = brute_force(canonical, reference, new_seq)
    off = lock_dist > 1e-8
    assert np.all(np.abs(l1(out, reference) - discrete)[off] < 1e-11)
    assert np.all(l1(out, reference)[~off] <= np.minimum(discrete, continuum)[~off] + 1e-8)
    err = rotation_error(matrix_from_euler(out, new_seq), matrix_from_euler(angles, seq))
    assert err[off].max() < 1e-12


def test_degrees(seq, rng):
    angles = rng.uniform(-400, 400, (300, 3))
    out = ef.reorder(angles, seq, "ZXZ", degrees=True)
    err = rotation_error(matrix_from_euler(out, "ZXZ", True), matrix_from_euler(angles, seq, True))
    assert err.max() < 1e-11
    assert np.allclose(out, np.rad2deg(ef.reorder(np.deg2rad(angles), seq, "ZXZ")),
                       rtol=0, atol=1e-11)


def test_same_seq_with_itself_as_reference(seq, rng):
    angles = rng.uniform(-7, 7, (500, 3))
    # Outer angles carry about eps / (distance to lock) of rounding; stay 1e-3 away.
    off_lock = lock_distance(angles[:, 1], seq)[0] > 1e-3
    out = ef.reorder(angles, seq, seq, reference=angles)
    assert np.allclose(out[off_lock], angles[off_lock], rtol=0, atol=1e-12)


@pytest.mark.parametrize(("ext", "intr"), [("xyz", "ZYX"), ("zxy", "YXZ"), ("zxz", "ZXZ")])
def test_extrinsic_is_reversed_intrinsic(ext, intr):
    angles = np.array([[0.3, -0.4, 1.1], [2.0, 0.2, -2.5]])
    assert np.allclose(ef.reorder(angles, ext, intr, reference=angles[:, ::-1]),
                       angles[:, ::-1], rtol=0, atol=1e-14)


def test_hand_checked():
    assert np.allclose(ef.reorder([30.0, 0.0, 0.0], "xyz", "ZYX", degrees=True), [0, 0, 30],
                       rtol=0, atol=1e-13)
    # A quarter turn about z then x (extrinsic), seen as intrinsic Z-X-Z ... checked by matrix:
    out = ef.reorder([90.0, 90.0, 0.0], "zxy", "ZXZ", degrees=True, reference=[0, 90, 0])
    assert rotation_error(matrix_from_euler(out, "ZXZ", True),
                          matrix_from_euler([90.0, 90.0, 0.0], "zxy", True)) < 1e-14
    assert np.allclose(out, [0.0, 90.0, 90.0], rtol=0, atol=1e-12)


def test_shapes():
    assert ef.reorder(np.zeros((2, 5, 3)), "xyz", "ZXZ").shape == (2, 5, 3)
    assert ef.reorder(np.zeros((0, 3)), "xyz", "ZXZ").shape == (0, 3)
    assert ef.reorder(np.zeros((4, 3)), "xyz", "ZXZ", reference=np.zeros((3, 1, 3))).shape == (3, 4, 3)
    assert ef.reorder([0.1, 0.2, 0.3], "xzy", "ZXY").shape == (3,)
