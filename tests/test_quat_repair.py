"""eulerfilter.repair.repair_quaternions: sign continuity of quaternion keys, and its events.

The reference is rebuilt here: the sign of each key by walking the keys one by one, the
rotation of a step from hand-written matrices (strategies.matrix_from_quat), and the sweep
of component-wise interpolation as twice the angle between the two 4-vectors.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from strategies import matrix_from_quat, rotation_error

from eulerfilter.repair import repair_quaternions

KEYS = arrays(np.float64, st.tuples(st.integers(1, 12), st.integers(1, 3), st.just(4)),
              elements=st.floats(-2.0, 2.0, allow_nan=False)).filter(
    lambda q: (np.linalg.norm(q, axis=-1) > 1e-3).all())


def walked_signs(quat):
    """+1/-1 per key: each key on the side of the one before as written out (a loop)."""
    signs = np.ones(quat.shape[:-1])
    for k in range(1, len(quat)):
        dot = np.sum(signs[k - 1][:, None] * quat[k - 1] * quat[k], axis=-1)
        signs[k] = np.where(dot < 0, -1.0, 1.0)
    return signs


def vector_angle_deg(p, q):
    """Degrees between two 4-vectors, twice: the sweep of blending their components."""
    p = p / np.linalg.norm(p, axis=-1, keepdims=True)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    half = np.arctan2(np.linalg.norm(p - q, axis=-1), np.linalg.norm(p + q, axis=-1))
    return np.degrees(4.0 * half)


@given(KEYS, st.sampled_from([None, 10.0, 45.0]))
def test_keys_are_negated_to_the_walk_and_events_match_the_reference(quat, threshold):
    found = repair_quaternions(quat, threshold=threshold)
    signs = walked_signs(quat)
    np.testing.assert_array_equal(found.values, signs[..., None] * quat)
    np.testing.assert_array_equal(found.flips, signs < 0)
    np.testing.assert_array_equal(found.before, quat)
    steps = np.zeros_like(found.flips)
    steps[1:] = np.sum(quat[1:] * quat[:-1], axis=-1) < 0  # a step whose sign was wrong
    np.testing.assert_array_equal(found.repaired_steps, steps)
    assert (found.sweep_after[1:] <= 180 + 1e-9).all()  # never the long way round
    np.testing.assert_allclose(found.sweep_before[1:], vector_angle_deg(quat[:-1], quat[1:]),
                               atol=1e-5)
    np.testing.assert_allclose(found.sweep_after[1:],
                               vector_angle_deg(found.values[:-1], found.values[1:]), atol=1e-5)
    unit = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    moves = np.degrees([[rotation_error(matrix_from_quat(unit[k - 1, c]),
                                        matrix_from_quat(unit[k, c]))
                         for c in range(quat.shape[1])] for k in range(1, len(quat))])
    np.testing.assert_allclose(found.moves[1:], moves.reshape(-1, quat.shape[1]), atol=1e-6)
    assert (found.moves[0] == 0).all() and (found.sweep_before[0] == 0).all()
    expected_jumps = np.zeros_like(found.moves) if threshold is None else np.where(
        found.moves > threshold, found.moves, 0.0)
    np.testing.assert_array_equal(found.jumps, expected_jumps)


def test_a_half_turn_sign_flip_by_hand():
    # 60 degrees about z per key, the second key stored as -q: blending sweeps 300 degrees.
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    keys = np.array([[0, 0, 0, 1.0], [0, 0, -s, -c], [0, 0, np.sin(np.radians(60)),
                                                      np.cos(np.radians(60))]])
    found = repair_quaternions(keys, threshold=50.0)
    assert found.flips.tolist() == [False, True, False]
    assert found.repaired_steps.tolist() == [False, True, True]
    np.testing.assert_allclose(found.sweep_before, [0, 300, 300])
    np.testing.assert_allclose(found.sweep_after, [0, 60, 60])
    np.testing.assert_allclose(found.moves, [0, 60, 60])
    np.testing.assert_allclose(found.jumps, [0, 60, 60])  # both steps move over 50 degrees


@pytest.mark.parametrize(("keys", "message"), [
    ([[0, 0, 0, 1.0], [0, 0, 0, 0]], "zero"),
    ([[0, 0, 0, 1.0], [0, np.nan, 0, 1]], "finite"),
    ([[0, 0, 1.0]], "shape"),
])
def test_bad_keys_are_named(keys, message):
    with pytest.raises(ValueError, match=message):
        repair_quaternions(keys)


def test_a_bad_threshold_is_named():
    with pytest.raises(ValueError, match="threshold"):
        repair_quaternions([[0, 0, 0, 1.0]], threshold=-1.0)
