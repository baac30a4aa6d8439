"""Input validation shared by every public function, with one wording for each error.

Public functions validate here and then call the kernels, which trust their input. The one
check made inside a kernel is the quaternion norm (:func:`check_quat_norms`), done on the
squared norms that quat_to_euler computes anyway. Messages follow one pattern: the parameter,
what was expected, what was received and, for a batch, the index of the first bad item.
"""

from __future__ import annotations

import math
import sys
from typing import Literal, overload

import numpy as np


def _index_text(index: tuple[int, ...]) -> str:
    """`` at index i`` or `` at index (i, j)``; empty for a single item."""
    if len(index) == 0:
        return ""
    if len(index) == 1:
        return f" at index {index[0]}"
    return f" at index {index}"


def _first_bad_index(bad: np.ndarray) -> str:
    """Describe the index of the first True item of ``bad`` (over the leading dimensions)."""
    return _index_text(tuple(int(i) for i in np.argwhere(bad)[0]))


def as_float_array(value: object, name: str) -> np.ndarray:
    """Return ``value`` as a float64 array, or raise TypeError for non-numeric input.

    Masked arrays are refused: reading through the mask would use the hidden values.
    """
    # Not np.ma.MaskedArray: that attribute imports numpy.ma (tens of milliseconds) on
    # first use; a masked array cannot exist before numpy.ma has been imported.
    masked = sys.modules.get("numpy.ma")
    if masked is not None and isinstance(value, masked.MaskedArray):
        raise TypeError(
            f"{name}: expected a plain array of numbers, got a masked array (its hidden values "
            f"would be used): pass .filled(...) or only the valid rows"
        )
    try:
        array = np.asarray(value)
    except Exception as exc:  # pragma: no cover - numpy raises for truly odd objects only
        got = type(value).__name__
        raise TypeError(f"{name}: expected an array of numbers, got {got}") from exc
    if array.dtype == object or not (
        np.issubdtype(array.dtype, np.floating)
        or np.issubdtype(array.dtype, np.integer)
        or array.dtype == np.bool_
    ):
        raise TypeError(
            f"{name}: expected an array of real numbers, got dtype {array.dtype} "
            f"({type(value).__name__})"
        )
    if array.dtype == np.bool_:
        raise TypeError(f"{name}: expected an array of real numbers, got booleans")
    return np.asarray(array, dtype=np.float64)


def check_last_axis(array: np.ndarray, name: str, length: int, what: str) -> None:
    """Require ``array.shape[-1] == length`` (``what`` names the components)."""
    if array.ndim == 0 or array.shape[-1] != length:
        raise ValueError(
            f"{name}: expected shape (..., {length}) ({what}), got shape {array.shape}"
        )


def check_finite(array: np.ndarray, name: str, item_ndim: int = 1) -> None:
    """Raise if any value is NaN or infinite, naming the first bad item."""
    if array.size == 0:
        return
    finite = np.isfinite(array)
    if finite.all():
        return
    bad = ~finite.reshape(array.shape[: array.ndim - item_ndim] + (-1,)).all(axis=-1)
    raise ValueError(f"{name}: expected finite values, got NaN or inf{_first_bad_index(bad)}")


#: Largest accepted angle magnitude (radians or degrees): whole turns stay exact arithmetic.
#: No function returns a larger angle (see ``fold_into_range`` in ``_equivalents``), so every
#: output is accepted as input again.
MAX_ANGLE = 1e8


def check_angle_range(array: np.ndarray, name: str, item_ndim: int = 1) -> None:
    """Raise if any angle exceeds ``MAX_ANGLE`` in magnitude, naming the first bad item.

    ``item_ndim`` trailing axes form one item (1 for triplets, 0 for single angles).
    """
    if array.size and max(array.max(), -array.min()) > MAX_ANGLE:  # no |array| temporary
        beyond = np.abs(array) > MAX_ANGLE
        bad = beyond.reshape(array.shape[: array.ndim - item_ndim] + (-1,)).any(axis=-1)
        raise ValueError(
            f"{name}: expected angles within +-{MAX_ANGLE:g} (radians or degrees), got "
            f"{float(np.abs(array).max())!r}{_first_bad_index(bad)}"
        )


def check_angles(value: object, name: str = "angles") -> np.ndarray:
    """Validate Euler angles: real, shape (..., 3), finite and at most ``MAX_ANGLE``."""
    array = as_float_array(value, name)
    check_last_axis(array, name, 3, "three Euler angles in sequence order")
    check_finite(array, name)
    check_angle_range(array, name)
    return array


@overload
def check_positive_finite(value: object, name: str, what: str, *,
                          optional: Literal[False] = False) -> float: ...
@overload
def check_positive_finite(value: object, name: str, what: str, *,
                          optional: bool) -> float | None: ...
def check_positive_finite(value: object, name: str, what: str, *,
                          optional: bool = False) -> float | None:
    """Validate a positive finite number (``what`` says what it is, e.g. "an angle").

    With ``optional=True`` None is accepted and returned. Returns a float.
    """
    if optional and value is None:
        return None
    none = " or None" if optional else ""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise TypeError(f"{name}: expected a number{none}, got {type(value).__name__}")
    number = float(value)
    if not math.isfinite(number) or number <= 0:
        raise ValueError(f"{name}: expected a positive {what}{none}, got {value!r}")
    return number


def check_reference(value: object, angles_shape: tuple[int, ...], *,
                    frame: bool = False) -> np.ndarray:
    """Validate a reference triplet array that must broadcast against the angles.

    With ``frame=True`` (unroll) ``angles_shape`` is one frame's shape, and the reference must
    broadcast *to* it, not widen it.
    """
    reference = check_angles(value, "reference")
    try:
        shape = np.broadcast_shapes(reference.shape, angles_shape)
    except ValueError:
        shape = None
    if shape is None or (frame and shape != tuple(angles_shape)):
        target = f"to one frame, {tuple(angles_shape)}" if frame else f"against {angles_shape}"
        raise ValueError(
            f"reference: expected a shape that broadcasts {target}, got shape {reference.shape}"
        )
    return reference


def check_quat(value: object) -> np.ndarray:
    """Validate quaternions: real and of shape (..., 4).

    A scipy ``Rotation`` is accepted through its ``as_quat()`` method (scalar-last). Finite
    values and a non-zero norm are checked on the squared norms the kernels compute anyway
    (:func:`check_quat_norms`), which costs one pass instead of two reductions.
    """
    if hasattr(value, "as_quat") and callable(value.as_quat):
        value = value.as_quat()
    quat = as_float_array(value, "quat")
    check_last_axis(quat, "quat", 4, "quaternion components")
    return quat


def check_quat_norms(
    norm2: np.ndarray,
    components: np.ndarray,
    batch_shape: tuple[int, ...] | None = None,
    offset: int = 0,
) -> None:
    """Raise for NaN/inf components or zero quaternions, given the squared norms.

    ``components`` is the (4, ...) component-major array the norms were computed from; it is
    read only where a norm is not finite or 0, to tell overflow and underflow from bad input.
    For a block of a larger batch, ``norm2`` is flat, ``offset`` is the block's first flat
    index and ``batch_shape`` the batch's shape, so the message names the caller's index.
    """
    if norm2.size == 0 or (np.isfinite(norm2).all() and norm2.min() > 0):
        return

    def where(bad: np.ndarray) -> str:
        if batch_shape is None:
            return _first_bad_index(bad)
        flat = offset + int(np.flatnonzero(bad)[0])
        return _index_text(tuple(int(i) for i in np.unravel_index(flat, batch_shape)))

    # A NaN or inf component makes the squared norm NaN or inf (so can overflow: look).
    bad = ~np.isfinite(norm2)
    if bad.any():
        bad &= ~np.isfinite(components).all(axis=0)
    if bad.any():
        raise ValueError(f"quat: expected finite values, got NaN or inf{where(bad)}")
    zero = (norm2 == 0) & ~components.any(axis=0)
    if zero.any():
        raise ValueError(
            f"quat: expected a quaternion with norm > 0, got a zero quaternion{where(zero)}"
        )


#: Largest deviation of ``R.T @ R`` from the identity that still counts as a rotation matrix.
ORTHONORMAL_TOL = 1e-6


def check_matrix(value: object) -> np.ndarray:
    """Validate rotation matrices: real, shape (..., 3, 3), finite, orthonormal, det > 0.

    A scipy ``Rotation`` is accepted through its ``as_matrix()`` method.
    """
    if hasattr(value, "as_matrix") and callable(value.as_matrix):
        value = value.as_matrix()
    matrix = as_float_array(value, "matrix")
    if matrix.ndim < 2 or matrix.shape[-2:] != (3, 3):
        raise ValueError(f"matrix: expected shape (..., 3, 3), got shape {matrix.shape}")
    check_finite(matrix, "matrix", item_ndim=2)
    if matrix.size == 0:
        return matrix
    det = np.linalg.det(matrix)
    bad_det = det <= 0
    if bad_det.any():
        first = np.argwhere(bad_det)[0] if bad_det.ndim else ()
        got = float(det[tuple(first)]) if bad_det.ndim else float(det)
        raise ValueError(
            f"matrix: expected a rotation (determinant > 0), got determinant {got:.6g}"
            f"{_first_bad_index(bad_det) if bad_det.ndim else ''}"
        )
    gram = np.swapaxes(matrix, -1, -2) @ matrix
    error = np.abs(gram - np.eye(3)).max(axis=(-2, -1))
    bad = error > ORTHONORMAL_TOL
    if bad.any():
        got = float(error[tuple(np.argwhere(bad)[0])]) if bad.ndim else float(error)
        raise ValueError(
            f"matrix: expected an orthonormal matrix (|R.T @ R - I| <= {ORTHONORMAL_TOL:g}), "
            f"got a deviation of {got:.3g}{_first_bad_index(bad) if bad.ndim else ''}"
        )
    return matrix


def check_lock_tol(value: object) -> float:
    """Validate ``lock_tol``: a finite float in [0, 1e-3] radians."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"lock_tol: expected a float (radians), got {type(value).__name__}")
    tol = float(value)
    if not math.isfinite(tol) or tol < 0 or tol > 1e-3:
        raise ValueError(f"lock_tol: expected a value in [0, 1e-3] radians, got {value!r}")
    return tol


def check_flag(value: object, name: str) -> bool:
    """Require a real boolean for keyword flags such as ``degrees``."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected True or False, got {type(value).__name__}")
    return bool(value)


def check_axis(axis: object, ndim: int, name: str = "axis", *, components: bool = True) -> int:
    """Normalise a time-axis index; the component (last) axis is not allowed if ``components``."""
    if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)):
        raise TypeError(f"{name}: expected an int, got {type(axis).__name__}")
    given = int(axis)
    if not -ndim <= given < ndim:
        raise ValueError(f"{name}: expected an axis in [{-ndim}, {ndim - 1}], got {given}")
    if components and given % ndim == ndim - 1:
        raise ValueError(
            f"{name}: expected a time axis other than the last axis, which holds the "
            f"components, got {given}"
        )
    return given % ndim


def check_series(array: np.ndarray, name: str, what: str) -> None:
    """Require a time axis besides the last (component) axis."""
    if array.ndim < 2:
        raise ValueError(
            f"{name}: expected a time axis and a last axis of {what}, got shape {array.shape}"
        )
