"""Precision of huge angles off lock (issue 16, class 6).

Doubles are ``np.spacing(M)`` apart at magnitude ``M`` (1.9e-9 at 1e7 rad, 1.5e-8 at 1e8), so
the exact equivalent of a huge angle (``pi - b`` plus whole turns, ``a + pi``, ...) can only
be rounded. The rule tested here (docs/conventions.md, "Precision of huge angles"): off lock
every output angle is within ``2 ulp(M) + 2.5e-16`` of its exact equivalent, ``M`` the larger
of its input and output magnitudes plus half a turn (``2.5e-16`` covers the rounding of pi
itself); below 1e3
rad the whole triplet encodes its rotation to 1e-12 rad; an angle that needs no change
comes back bit-identical. Every path is tested: ``closest_euler`` (arrays, the scalar path,
with limits), ``unroll`` and ``EulerFilter``.

The oracle is exact rational arithmetic (``fractions``) with pi to 80 digits: the error of
an output angle is its distance from the nearest exact equivalent of its input.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import ALL_SEQS, is_proper, lock_distance, matrix_from_euler, rotation_error

import eulerfilter as ef

PI = Fraction("3.1415926535897932384626433832795028841971693993751058209749445923078164062862")
#: The rounding of pi itself (pi - float(pi) = 1.2e-16), twice, with margin.
PI_SLACK = 2.5e-16


def exact_errors(out, angles, seq, degrees):
    """Per angle, the distance of ``out`` from the nearest exact equivalent of ``angles``.

    Off lock an equivalent is a branch plus whole turns: the outer angles move by ``n`` half
    turns (``n`` even on the first branch, odd on the second), the middle angle by whole
    turns (first branch) or is reflected (second: ``-b`` proper, ``pi - b`` Tait-Bryan).
    Returns the errors (N, 3) in radians and the branch per row.
    """
    half = Fraction(180) if degrees else PI
    to_rad = float(PI) / 180 if degrees else 1.0
    errors, branches = [], []
    for o_row, x_row in zip(np.reshape(out, (-1, 3)), np.reshape(angles, (-1, 3)), strict=True):
        o = [Fraction(float(v)) for v in o_row]
        x = [Fraction(float(v)) for v in x_row]
        n_first = round((o[0] - x[0]) / half)
        n_third = round((o[2] - x[2]) / half)
        assert n_first % 2 == n_third % 2, "outer angles on different branches"
        second = n_first % 2 == 1
        row = [abs(o[0] - x[0] - n_first * half), None, abs(o[2] - x[2] - n_third * half)]
        if second:
            moved = o[1] + x[1] - (0 if is_proper(seq) else half)
        else:
            moved = o[1] - x[1]
        row[1] = abs(moved - round(moved / (2 * half)) * 2 * half)
        errors.append([float(e) * to_rad for e in row])
        branches.append(second)
    return np.array(errors), np.array(branches)


def allowed(out, angles, degrees):
    """``2 ulp(M) + 2.5e-16`` per angle (radians), M = max(|output|, |input|) + half a turn.

    (Three roundings at most, each of half an ulp of a value no larger than M: 1.5 ulp.)
    """
    half = 180.0 if degrees else np.pi
    magnitude = np.maximum(np.abs(out), np.abs(angles)) + half
    to_rad = np.pi / 180 if degrees else 1.0
    return 2.0 * np.spacing(magnitude) * to_rad + PI_SLACK


def huge_case(rng, seq, degrees, exponent, which, kind):
    """An off-lock triplet with the angles in ``which`` of size about 10**exponent, and a
    reference near its own branch, near its second branch, or elsewhere (huge or small)."""
    period = 360.0 if degrees else 2 * np.pi
    half = 0.5 * period
    x = rng.uniform(-half, half, 3)
    x[1] = rng.uniform(0.05, 0.2) * period + (0.0 if not is_proper(seq) else 0.1 * period)
    size = 10.0**exponent * rng.uniform(0.3, 1.0, 3) * rng.choice([-1.0, 1.0], 3)
    x = np.where(which, x + size, x)
    second = x + [half, 0.0, half]
    second[1] = -x[1] if is_proper(seq) else half - x[1]
    noise = rng.normal(scale=0.05 * period, size=3)
    reference = {
        "own": x + noise,
        "second": second + noise,
        "turned": x + noise + rng.integers(-3, 4, 3) * period,
        "small": noise,
        "huge": rng.uniform(-1, 1, 3) * 10.0**exponent,
    }[kind]
    return x, reference


def all_paths(x, reference, seq, degrees):
    """Every way to ask for the closest triplet of ``x`` to ``reference``."""
    out = {
        "closest": ef.closest_euler(x[None], seq, reference=reference[None], degrees=degrees)[0],
        "scalar": ef.closest_euler(x.tolist(), seq, reference=reference.tolist(),
                                   degrees=degrees),
        "unroll": ef.unroll(np.stack([reference, x]), seq, degrees=degrees)[1],
        "limits": ef.closest_euler(x, seq, reference=reference, degrees=degrees,
                                   bounds=[[-1e8, 1e8]] * 3),
    }
    f = ef.EulerFilter(seq, degrees=degrees, reference=reference)
    out["filter"] = f.update_euler(x)
    return out


@pytest.mark.slow
@settings(max_examples=400, deadline=None)
@given(
    seq=st.sampled_from(ALL_SEQS),
    degrees=st.booleans(),
    exponent=st.floats(2.0, 7.9),
    which=st.tuples(st.booleans(), st.booleans(), st.booleans()),
    kind=st.sampled_from(["own", "second", "turned", "small", "huge"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_every_path_within_two_ulp(seq, degrees, exponent, which, kind, seed):
    rng = np.random.default_rng(seed)
    x, reference = huge_case(rng, seq, degrees, exponent, np.array(which), kind)
    for name, out in all_paths(x, reference, seq, degrees).items():
        errors, _ = exact_errors(out, x, seq, degrees)
        assert np.all(errors[0] <= allowed(out, x, degrees)), (name, errors, out)
        # Below 1e3 rad (in either unit) the triplet keeps the 1e-12 promise.
        if np.abs(np.deg2rad(out) if degrees else out).max() < 1e3 and np.abs(
                np.deg2rad(x) if degrees else x).max() < 1e3:
            assert errors.sum() < 1e-12, name


@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
@pytest.mark.parametrize("seq", ["xyz", "ZXZ", "zyx", "YXY"])
def test_flipped_huge_curves_are_repaired_within_two_ulp(seq, degrees):
    """A walk at 1e7 with flips and wraps as given: continuous, each frame within 2 ulp."""
    rng = np.random.default_rng(21)
    period = 360.0 if degrees else 2 * np.pi
    half = 0.5 * period
    frames = 300
    walk = np.cumsum(rng.normal(scale=0.005 * period, size=(frames, 3)), axis=0)
    walk[:, 1] = 0.1 * period + 0.02 * period * np.sin(np.linspace(0, 6, frames))
    clean = walk + [3.1e7, 1.7e7, -5.3e7]
    flip = rng.random(frames) < 0.3
    flip[0] = False  # frame 0 stays as given: on the clean branch
    x = clean.copy()
    x[flip] += [half, 0.0, half]
    x[flip, 1] = -clean[flip, 1] if is_proper(seq) else half - clean[flip, 1]
    wraps = rng.integers(-2, 3, (frames, 3)) * (rng.random((frames, 1)) < 0.2)
    wraps[0] = 0
    x += wraps * period
    out = ef.unroll(x, seq, degrees=degrees)
    errors, _ = exact_errors(out, x, seq, degrees)
    assert np.all(errors <= allowed(out, x, degrees))
    # Every flip and wrap removed: the steps are the walk's own (to rounding).
    np.testing.assert_allclose(np.diff(out, axis=0), np.diff(clean, axis=0), rtol=0,
                               atol=4 * np.spacing(6e7))
    f = ef.EulerFilter(seq, degrees=degrees)
    filtered = np.array([f.update_euler(frame) for frame in x])
    np.testing.assert_array_equal(filtered, out)


@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
def test_the_reported_class(degrees):
    """|b| of 1e7 .. 1e8 rad, the other branch chosen: within 2 ulp on every path.

    The issue measured up to 9.3e-9 rad there; an ulp of 1e8 is 1.5e-8, so 1e-12 is out of
    reach for any double, and the bound is the resolution itself.
    """
    rng = np.random.default_rng(459)
    period = 360.0 if degrees else 2 * np.pi
    for seq in ALL_SEQS[::3]:
        for _ in range(20):
            b = rng.uniform(1e7, 1e8) * rng.choice([-1, 1])
            if degrees:
                b = np.rad2deg(b) % 1e8 * np.sign(b)
            x = np.array([rng.uniform(-3, 3), b, rng.uniform(-3, 3)])
            if lock_distance(x[1:2], seq, period)[0][0] < 1e-3 * period:
                continue
            second = x + [0.5 * period, 0.0, 0.5 * period]
            second[1] = -x[1] if is_proper(seq) else 0.5 * period - x[1]
            reference = second + rng.normal(scale=0.05, size=3)
            for name, out in all_paths(x, reference, seq, degrees).items():
                errors, on_second = exact_errors(out, x, seq, degrees)
                assert on_second.all(), name  # the flip is repaired
                assert np.all(errors <= allowed(out, x, degrees)), (name, errors)


def test_huge_continuous_curve_is_a_fixed_point():
    """Values that need no change come back bit-identical at any size."""
    t = np.linspace(0, 1, 200)
    curve = np.stack([9.9e7 + t, -9.7e7 + 0.3 * t, 4e7 - t], axis=-1)
    for seq in ("XYZ", "zxz"):
        np.testing.assert_array_equal(ef.unroll(curve, seq), curve)
        np.testing.assert_array_equal(ef.closest_euler(curve, seq, reference=curve), curve)


@pytest.mark.parametrize("seq", ["xyz", "ZXZ"])
def test_below_a_thousand_radians_the_promise_holds(seq):
    """Rotations (matrices, independent formulas) to 1e-12 rad for angles up to 1e3 rad."""
    rng = np.random.default_rng(4)
    n = 3000
    x = rng.uniform(-900, 900, (n, 3))
    period = 2 * np.pi
    off = lock_distance(x[:, 1], seq, period)[0] > 1e-3
    x = x[off]
    reference = np.where(rng.random(x.shape) < 0.5, rng.uniform(-900, 900, x.shape),
                         rng.uniform(-4, 4, x.shape))
    out = ef.closest_euler(x, seq, reference=reference)
    assert np.abs(out).max() < 1e3 + 2 * np.pi
    error = rotation_error(matrix_from_euler(out, seq), matrix_from_euler(x, seq))
    assert error.max() < 1e-12
