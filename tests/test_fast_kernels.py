"""Kernels rewritten for speed give, bit for bit, what their plain versions gave.

The plain versions are frozen in ``jumps_reference`` (the full Hamilton product of three axis
quaternions, ``np.linalg.norm``). Samples mix ordinary angles with the values where skipped
terms could show: signed zeros, multiples of pi/2, subnormal and huge angles.
"""

from __future__ import annotations

import itertools

import jumps_reference
import numpy as np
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
