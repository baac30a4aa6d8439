"""Validation: every error names the parameter, what was expected, what was received and, for a
batch, the index of the first bad item. Every message is matched."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import eulerfilter as ef

NAN, INF = float("nan"), float("inf")


# --------------------------------------------------------------------------- angles


@pytest.mark.parametrize(
    "call",
    [
        lambda a: ef.euler_to_quat(a, "xyz"),
        lambda a: ef.euler_to_matrix(a, "ZXZ"),
        lambda a: ef.closest_euler(a, "zxy", reference=[0, 0, 0]),
        lambda a: ef.reorder(a, "xyz", "ZYX"),
    ],
    ids=["euler_to_quat", "euler_to_matrix", "closest_euler", "reorder"],
)
class TestAngles:
    def test_shape(self, call):
        with pytest.raises(ValueError, match=r"^angles: expected shape \(\.\.\., 3\) \(three Euler "
                                             r"angles in sequence order\), got shape \(2, 4\)$"):
            call(np.zeros((2, 4)))
        with pytest.raises(ValueError, match=r"^angles: expected shape \(\.\.\., 3\).*got shape \(\)$"):
            call(1.0)

    @pytest.mark.parametrize("bad", [NAN, INF, -INF])
    def test_not_finite_with_index(self, call, bad):
        angles = np.zeros((4, 3))
        angles[2, 1] = bad
        angles[3, 0] = bad
        with pytest.raises(ValueError, match=r"^angles: expected finite values, got NaN or inf "
                                             r"at index 2$"):
            call(angles)
        nested = np.zeros((2, 3, 3))
        nested[1, 2, 0] = bad
        with pytest.raises(ValueError, match=r"at index \(1, 2\)$"):
            call(nested)
        with pytest.raises(ValueError, match=r"^angles: expected finite values, got NaN or inf$"):
            call([0.0, bad, 0.0])

    @pytest.mark.parametrize(
        ("bad", "got"),
        [
            (["a", "b", "c"], r"dtype <U1 \(list\)"),
            (np.array([1 + 2j, 0, 0]), r"dtype complex128 \(ndarray\)"),
            (np.array([None, 1.0, 2.0], dtype=object), r"dtype object \(ndarray\)"),
        ],
    )
    def test_wrong_type(self, call, bad, got):
        with pytest.raises(TypeError, match=r"^angles: expected an array of real numbers, got " + got):
            call(bad)

    def test_booleans_and_ragged(self, call):
        with pytest.raises(TypeError, match=r"^angles: expected an array of real numbers, got "
                                            r"booleans$"):
            call([True, False, True])
        with pytest.raises(TypeError, match=r"^angles: expected an array of numbers, got list$"):
            call([[1.0, 2.0, 3.0], [1.0]])


# --------------------------------------------------------------------------- quaternions


def test_quat_shape():
    with pytest.raises(ValueError, match=r"^quat: expected shape \(\.\.\., 4\) \(quaternion "
                                         r"components\), got shape \(5, 3\)$"):
        ef.quat_to_euler(np.ones((5, 3)), "xyz")


def test_zero_quat_with_index():
    quat = np.ones((3, 2, 4))
    quat[1, 1] = 0.0
    quat[2, 0] = 0.0
    with pytest.raises(ValueError, match=r"^quat: expected a quaternion with norm > 0, got a zero "
                                         r"quaternion at index \(1, 1\)$"):
        ef.quat_to_euler(quat, "xyz")
    with pytest.raises(ValueError, match=r"got a zero quaternion$"):
        ef.quat_to_euler([0.0, -0.0, 0.0, 0.0], "ZYX")


@pytest.mark.parametrize("bad", [NAN, INF])
def test_quat_not_finite(bad):
    quat = np.ones((3, 4))
    quat[1, 3] = bad
    with pytest.raises(ValueError, match=r"^quat: expected finite values, got NaN or inf at index 1$"):
        ef.quat_to_euler(quat, "xyz")


def test_quat_wrong_type():
    with pytest.raises(TypeError, match=r"^quat: expected an array of real numbers, got dtype <U1"):
        ef.quat_to_euler(list("abcd"), "xyz")


def test_rotation_object_is_accepted():
    rot = Rotation.from_euler("xyz", [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    assert np.allclose(ef.quat_to_euler(rot, "xyz"), [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]],
                       rtol=0, atol=1e-14)


# --------------------------------------------------------------------------- matrices


def test_matrix_shape():
    with pytest.raises(ValueError, match=r"^matrix: expected shape \(\.\.\., 3, 3\), got shape "
                                         r"\(2, 3, 4\)$"):
        ef.matrix_to_euler(np.zeros((2, 3, 4)), "xyz")
    with pytest.raises(ValueError, match=r"got shape \(9,\)$"):
        ef.matrix_to_euler(np.zeros(9), "xyz")


def test_matrix_determinant_with_index():
    matrices = np.tile(np.eye(3), (4, 1, 1))
    matrices[2] = np.diag([1.0, 1.0, -1.0])  # a reflection: orthonormal, det -1
    matrices[3] = 0.0
    with pytest.raises(ValueError, match=r"^matrix: expected a rotation \(determinant > 0\), got "
                                         r"determinant -1 at index 2$"):
        ef.matrix_to_euler(matrices, "xyz")
    with pytest.raises(ValueError, match=r"got determinant 0$"):
        ef.matrix_to_euler(np.zeros((3, 3)), "xyz")


def test_matrix_not_orthonormal_names_the_first_bad_item():
    matrices = np.tile(np.eye(3), (4, 1, 1))
    matrices[1, 0, 1] = 1e-3  # deviation about 1e-3
    matrices[3] *= 2.0  # deviation 3
    with pytest.raises(ValueError, match=r"^matrix: expected an orthonormal matrix "
                                         r"\(\|R\.T @ R - I\| <= 1e-06\), got a deviation of "
                                         r"0\.001 at index 1$"):
        ef.matrix_to_euler(matrices, "xyz")


def test_matrix_not_orthonormal_single():
    with pytest.raises(ValueError, match=r"got a deviation of 3$"):
        ef.matrix_to_euler(2.0 * np.eye(3), "xyz")


def test_matrix_not_finite():
    matrices = np.tile(np.eye(3), (2, 2, 1, 1))
    matrices[1, 0, 2, 2] = NAN
    with pytest.raises(ValueError, match=r"^matrix: expected finite values, got NaN or inf at "
                                         r"index \(1, 0\)$"):
        ef.matrix_to_euler(matrices, "xyz")


def test_nearly_orthonormal_matrix_is_accepted():
    rng = np.random.default_rng(5)
    rot = Rotation.random(50, random_state=rng).as_matrix()
    noisy = rot + 1e-8 * rng.normal(size=rot.shape)
    angles = ef.matrix_to_euler(noisy, "zyx")
    back = Rotation.from_euler("zyx", angles).as_matrix()
    assert np.abs(back - rot).max() < 1e-7


# --------------------------------------------------------------------------- reference


@pytest.mark.parametrize(
    "call",
    [
        lambda r: ef.closest_euler(np.zeros((2, 3)), "xyz", reference=r),
        lambda r: ef.quat_to_euler(np.tile([0, 0, 0, 1.0], (2, 1)), "xyz", reference=r),
        lambda r: ef.matrix_to_euler(np.tile(np.eye(3), (2, 1, 1)), "xyz", reference=r),
        lambda r: ef.reorder(np.zeros((2, 3)), "xyz", "ZXZ", reference=r),
    ],
    ids=["closest_euler", "quat_to_euler", "matrix_to_euler", "reorder"],
)
class TestReference:
    def test_not_broadcastable(self, call):
        with pytest.raises(ValueError, match=r"^reference: expected a shape that broadcasts against "
                                             r"\(2, 3\), got shape \(3, 3\)$"):
            call(np.zeros((3, 3)))

    def test_last_axis(self, call):
        with pytest.raises(ValueError, match=r"^reference: expected shape \(\.\.\., 3\).*got shape "
                                             r"\(2, 2\)$"):
            call(np.zeros((2, 2)))

    def test_not_finite(self, call):
        with pytest.raises(ValueError, match=r"^reference: expected finite values, got NaN or inf "
                                             r"at index 1$"):
            call([[0.0, 0.0, 0.0], [0.0, NAN, 0.0]])

    def test_wrong_type(self, call):
        with pytest.raises(TypeError, match=r"^reference: expected an array of real numbers"):
            call(["a", "b", "c"])

    def test_broadcasting_reference_is_fine(self, call):
        assert call([0.0, 0.0, 0.0]).shape == (2, 3)


def test_closest_euler_requires_reference():
    with pytest.raises(TypeError, match=r"reference"):
        ef.closest_euler([0, 0, 0], "xyz")


# --------------------------------------------------------------------------- flags, lock_tol


@pytest.mark.parametrize(
    ("name", "call"),
    [
        ("degrees", lambda v: ef.euler_to_quat([0, 0, 0], "xyz", degrees=v)),
        ("degrees", lambda v: ef.euler_to_matrix([0, 0, 0], "xyz", degrees=v)),
        ("degrees", lambda v: ef.quat_to_euler([0, 0, 0, 1], "xyz", degrees=v)),
        ("degrees", lambda v: ef.matrix_to_euler(np.eye(3), "xyz", degrees=v)),
        ("degrees", lambda v: ef.closest_euler([0, 0, 0], "xyz", reference=[0, 0, 0], degrees=v)),
        ("degrees", lambda v: ef.reorder([0, 0, 0], "xyz", "ZYX", degrees=v)),
        ("scalar_first", lambda v: ef.euler_to_quat([0, 0, 0], "xyz", scalar_first=v)),
        ("scalar_first", lambda v: ef.quat_to_euler([0, 0, 0, 1], "xyz", scalar_first=v)),
    ],
)
@pytest.mark.parametrize("bad", [1, "yes", None])
def test_flags_must_be_bool(name, call, bad):
    with pytest.raises(TypeError, match=rf"^{name}: expected True or False, got "
                                        rf"{type(bad).__name__}$"):
        call(bad)


@pytest.mark.parametrize(
    "call",
    [
        lambda t: ef.closest_euler([0, 0, 0], "xyz", reference=[0, 0, 0], lock_tol=t),
        lambda t: ef.quat_to_euler([0, 0, 0, 1], "xyz", lock_tol=t),
        lambda t: ef.matrix_to_euler(np.eye(3), "xyz", lock_tol=t),
    ],
    ids=["closest_euler", "quat_to_euler", "matrix_to_euler"],
)
class TestLockTol:
    @pytest.mark.parametrize("bad", [-1e-12, 1e-2, NAN, INF])
    def test_range(self, call, bad):
        with pytest.raises(ValueError, match=r"^lock_tol: expected a value in \[0, 1e-3\] radians, "
                                             rf"got {bad!r}$"):
            call(bad)

    @pytest.mark.parametrize("bad", [True, "1e-9", None, [1e-9]])
    def test_type(self, call, bad):
        with pytest.raises(TypeError, match=r"^lock_tol: expected a float \(radians\), got "
                                            rf"{type(bad).__name__}$"):
            call(bad)

    @pytest.mark.parametrize("good", [0, 0.0, 1e-3, np.float32(1e-6)])
    def test_accepted(self, call, good):
        assert call(good).shape == (3,)


def test_unwrap_angles_range_error_names_the_index():
    values = np.zeros((4, 2))
    values[2, 1] = 2e8
    with pytest.raises(ValueError, match=r"values: expected angles within \+-1e\+08 .*got 200000000.0 at index \(2, 1\)$"):
        ef.unwrap_angles(values)


def test_angle_range_error_names_the_triplet():
    with pytest.raises(ValueError, match=r"angles: expected angles within .* at index 1$"):
        ef.euler_to_quat([[0.0, 0.0, 0.0], [0.0, -3e8, 0.0]], "xyz")
