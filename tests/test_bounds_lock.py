"""Bounds near lock: within ``lock_tol`` the middle angle is chosen by distance too.

Issue 16, class 4.

Within ``lock_tol`` of gimbal lock both branches lie on one continuum of the outer angles, and
their middle angles differ by twice the lock distance modulo a turn. A bound at the lock value
can put the given branch's middle a whole turn away (``b = 180 + 3e-8`` inside
``[-180, 180]`` is ``-179.99999997``) while the mirrored one (``179.99999997``) is inside and
next to the reference. The oracle here enumerates the middle angles of both branches with
whole turns and the outer angles on the continuum lines, ranked by (violation, L1 distance).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import both_paths  # noqa: F401 (the fixture)
from strategies import (
    ALL_SEQS,
    LOCK_SIGNS,
    is_proper,
    lock_values,
    matrix_from_euler,
    rotation_error,
)

import eulerfilter as ef

# Every test of the module runs on the NumPy and on the compiled kernel path.
pytestmark = pytest.mark.usefixtures("both_paths")

LOCK_TOL = 1e-9  # the default, radians


def outside(values, low, high):
    """Summed distance outside [low, high] (written here, not the library's)."""
    return (np.clip(low - values, 0, None) + np.clip(values - high, 0, None)).sum(axis=-1)


def brute_near_lock(angles, reference, bounds, seq, upper, period):
    """Least (violation, distance) over the triplets treated as equivalent near lock.

    Middle: the given and the mirrored middle angle, each with whole turns in [-4, 4];
    outer: the lines ``a + s*c = const + m * turn`` through the given outer angles, searched
    at their breakpoints (the ranking is piecewise linear along a line).
    """
    s = LOCK_SIGNS[(seq, upper)]
    low, high = bounds[:, 0], bounds[:, 1]
    half = 0.5 * period
    b = angles[1]
    mirrored = -b if is_proper(seq) else half - b
    mids = np.concatenate([b + np.arange(-4, 5) * period, mirrored + np.arange(-4, 5) * period])
    mid_key = min((outside(np.array([m]), low[1:2], high[1:2]), abs(m - reference[1]))
                  for m in mids)
    ra, rc = reference[0], reference[2]
    best = (np.inf, np.inf)
    for m in range(-8, 9):
        total = angles[0] + s * angles[2] + m * period
        for a in (low[0], high[0], ra, total - s * rc, total - s * low[2], total - s * high[2]):
            if not np.isfinite(a):
                continue
            c = s * (total - a)
            v = outside(np.array([a, c]), low[::2], high[::2])
            best = min(best, (v, abs(a - ra) + abs(c - rc)))
    return mid_key[0] + best[0], mid_key[1] + best[1]


def trap_bounds(seq, upper, period, rng):
    """Middle limits with an edge exactly at the lock value (the other edge a turn away or
    open), random or no limits on the outer angles."""
    lock = lock_values(seq, period)[1 if upper else 0]
    edge = lock + rng.integers(-1, 2) * period
    if rng.random() < 0.5:  # the lock value is the high limit
        middle = [edge - period if rng.random() < 0.7 else -np.inf, edge]
    else:
        middle = [edge, edge + period if rng.random() < 0.7 else np.inf]
    outer = []
    for _ in range(2):
        if rng.random() < 0.5:
            outer.append([-np.inf, np.inf])
        else:
            low = rng.uniform(-1.5, 0.5) * period
            outer.append([low, low + rng.choice([0.1, 0.5, 1.0, 2.0]) * period])
    return np.array([outer[0], middle, outer[1]]), lock, edge


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [True, False], ids=["deg", "rad"])
@pytest.mark.parametrize("seq", ALL_SEQS)
@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), upper=st.booleans(),
       fraction=st.sampled_from([0.0, 0.3, 0.99, -0.3, -0.99]))
def test_closest_near_lock_matches_brute_force(seq, degrees, seed, upper, fraction):
    rng = np.random.default_rng(seed)
    period = 360.0 if degrees else 2 * np.pi
    tol = np.rad2deg(LOCK_TOL) if degrees else LOCK_TOL
    bounds, lock, edge = trap_bounds(seq, upper, period, rng)
    angles = rng.uniform(-0.5, 0.5, 3) * period
    angles[1] = lock + fraction * tol + rng.integers(-1, 2) * period  # within lock_tol
    reference = rng.uniform(-0.6, 0.6, 3) * period
    reference[1] = edge + rng.uniform(-0.1, 0.1) * period  # next to the lock edge
    out = ef.closest_euler(angles, seq, reference=reference, degrees=degrees, bounds=bounds)
    got = (outside(out, bounds[:, 0], bounds[:, 1]), np.abs(out - reference).sum())
    want = brute_near_lock(angles, reference, bounds, seq, upper, period)
    slack = 1e-9 * period
    assert got[0] == pytest.approx(want[0], abs=slack)
    # The kept given middle may be up to twice the lock distance farther than the mirror.
    assert got[1] <= want[1] + 4 * tol + slack
    # The rotation moves by at most pi * lock_tol (a reference-decided split at lock).
    error = rotation_error(matrix_from_euler(out, seq, degrees),
                           matrix_from_euler(angles, seq, degrees))
    assert error <= np.pi * LOCK_TOL + 1e-11


def test_the_reported_example():
    out = ef.closest_euler([10, 180 + 3e-8, 20], "ZXZ", reference=[10, 170, 20], degrees=True,
                           bounds=[None, [-180, 180], None])
    np.testing.assert_allclose(out, [10, 180 - 3e-8, 20], rtol=0, atol=1e-12)


@pytest.mark.parametrize(("seq", "lock", "limits"), [
    ("ZXZ", 180.0, [-180.0, 180.0]),
    ("xzx", 0.0, [0.0, 360.0]),
    ("ZXY", 90.0, [-270.0, 90.0]),
    ("xyz", -90.0, [-90.0, 270.0]),
])
@pytest.mark.parametrize("degrees", [True, False], ids=["deg", "rad"])
def test_near_lock_hand_checked(seq, lock, limits, degrees):
    """Just beyond the lock edge, inside lock_tol: the mirrored middle, inside and near."""
    inward = -1.0 if limits[1] == lock else 1.0  # the side of the lock the limits are on
    delta = 3e-8  # degrees, below lock_tol (5.7e-8 degrees)
    angles = np.array([10.0, lock - inward * delta, 20.0])
    reference = np.array([10.0, lock + inward * 10.0, 20.0])
    bounds = [None, limits, None]
    expected = np.array([10.0, lock + inward * delta, 20.0])
    if not degrees:
        angles, reference = np.deg2rad(angles), np.deg2rad(reference)
        expected = np.deg2rad(expected)
        bounds = [None, np.deg2rad(limits).tolist(), None]
    out = ef.closest_euler(angles, seq, reference=reference, degrees=degrees, bounds=bounds)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-10)


def near_lock_curve(rng, seq, period, upper, side, frames=30):
    """A middle angle that comes to a lock edge, touches it within lock_tol, and goes back.

    ``side`` (+1 or -1) is the side of the lock (``upper`` or lower) the curve keeps, and
    the limits lie on: ``[lock, lock + turn]`` or ``[lock - turn, lock]``. The outer angles
    move a little per frame; the middle stays on its side but for the frames that land just
    beyond the lock (by less than lock_tol).
    """
    tol = np.rad2deg(LOCK_TOL) if period == 360.0 else LOCK_TOL
    lock = lock_values(seq, period)[1 if upper else 0]
    depth = np.abs(np.sin(np.linspace(0, 3 * np.pi, frames))) * 0.05 * period  # 0 .. 18 deg
    touch = depth < 0.004 * period
    b = lock + side * depth
    b[touch] = lock - side * rng.uniform(0.1, 0.9, touch.sum()) * tol  # just beyond
    outer = np.cumsum(rng.uniform(-0.01, 0.01, (frames, 2)) * period, axis=0)
    x = np.stack([outer[:, 0], b, outer[:, 1]], axis=-1)
    limits = [None, sorted([lock, lock + side * period]), None]
    return x, limits, touch, lock


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [True, False], ids=["deg", "rad"])
@pytest.mark.parametrize("seq", ["ZXZ", "xyx", "ZXY", "zyx"])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), upper=st.booleans(), side=st.sampled_from([1.0, -1.0]))
def test_curves_touching_the_lock_edge_make_no_excursion(seq, degrees, seed, upper, side):
    """unroll(bounds=) and EulerFilter(bounds=): no step beyond the input's own steps."""
    rng = np.random.default_rng(seed)
    period = 360.0 if degrees else 2 * np.pi
    tol = np.rad2deg(LOCK_TOL) if degrees else LOCK_TOL
    x, limits, touch, lock = near_lock_curve(rng, seq, period, upper, side)
    own_step = np.abs(np.diff(x, axis=0)).sum(axis=-1).max()
    f = ef.EulerFilter(seq, degrees=degrees, bounds=limits)
    filtered = np.array([f.update_euler(frame) for frame in x])
    for out in (ef.unroll(x, seq, degrees=degrees, bounds=limits), filtered):
        assert not ef.bounds_violation(out, limits).any()
        steps = np.abs(np.diff(out, axis=0)).sum(axis=-1)
        assert steps.max() <= own_step + 4 * tol  # no excursion out and back
        # Off lock the frames come back as given; at the touches the middle is mirrored.
        np.testing.assert_array_equal(out[~touch], x[~touch])
        np.testing.assert_allclose(out[touch, 1], 2 * lock - x[touch, 1], rtol=0,
                                   atol=1e-9 * period)
        error = rotation_error(matrix_from_euler(out, seq, degrees),
                               matrix_from_euler(x, seq, degrees))
        assert error.max() <= np.pi * LOCK_TOL + 1e-11


@pytest.mark.parametrize("degrees", [True, False], ids=["deg", "rad"])
def test_reported_curve(degrees):
    b = np.array([170, 175, 180 + 3e-8, 175, 170])
    x = np.stack([np.full(5, 10.0), b, np.full(5, 20.0)], axis=-1)
    limits = [None, [-180.0, 180.0], None]
    expected = x.copy()
    expected[2, 1] = 180 - 3e-8
    if not degrees:
        x, expected = np.deg2rad(x), np.deg2rad(expected)
        limits = [None, [-np.pi, np.pi], None]
    f = ef.EulerFilter("ZXZ", degrees=degrees, bounds=limits)
    for out in (ef.unroll(x, "ZXZ", degrees=degrees, bounds=limits),
                np.array([f.update_euler(frame) for frame in x])):
        np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seq", ["ZXZ", "XYZ"])
def test_limits_that_never_bind_near_lock_are_no_limits(seq):
    """Within lock_tol, limits that never bind give what closest_euler gives without them."""
    rng = np.random.default_rng(3)
    n = 400
    lock = lock_values(seq, 360.0)[1]
    angles = rng.uniform(-180, 180, (n, 3))
    angles[:, 1] = lock + rng.uniform(-1, 1, n) * np.rad2deg(LOCK_TOL) * 0.99
    reference = rng.uniform(-300, 300, (n, 3))
    free = ef.closest_euler(angles, seq, reference=reference, degrees=True)
    wide = ef.closest_euler(angles, seq, reference=reference, degrees=True,
                            bounds=[[-1e6, 1e6]] * 3)
    np.testing.assert_array_equal(wide, free)
