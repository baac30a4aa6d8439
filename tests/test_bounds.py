"""Joint limits: ``closest_euler(bounds=)``, ``unroll(bounds=)`` and ``bounds_violation``.

The oracles are written here from the definitions (DESIGN section 3, issue 12):

- closest triplet: every candidate of both branches times whole turns in ``[-6, 6]^3``
  around the reference pulled into the limits (wider than any limit drawn), ranked by violation
  (summed distance outside the limits), then L1 distance to the reference;
- at exact lock: the continuum ``a + s*c = const + m * turn``, where along each line the
  ranking is piecewise linear in ``a``, so its optimum is at one of the breakpoints (the
  limits of ``a``, the ``a`` where ``c`` meets its limits or its reference, the reference);
- curves: every branch sequence of a short curve (2**T of them), each frame's whole turns
  fixed by the limits (narrower than a turn) or following the previous output (no limit).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import both_paths  # noqa: F401 (the fixture)
from scipy.spatial.transform import Rotation
from strategies import (
    ALL_SEQS,
    LOCK_SIGNS,
    lock_distance,
    lock_values,
    make_batch,
    matrix_from_euler,
    rotation_error,
    second_branch,
)

import eulerfilter as ef

# Every test of the module runs on the NumPy and on the compiled kernel path.
pytestmark = pytest.mark.usefixtures("both_paths")

TURN_DEG = 360.0
SHIFTS = np.array(list(itertools.product(range(-6, 7), repeat=3)), dtype=float)


def violation_of(values, low, high):
    """Summed distance outside [low, high] (written here, not the library's)."""
    return (np.clip(low - values, 0, None) + np.clip(values - high, 0, None)).sum(axis=-1)


def rank_key(viol, dist):
    """Lexicographic (violation, distance) as one sortable float pair index."""
    return np.lexsort((dist, viol))


def draw_bounds(rng, n, degrees=True):
    """Per row and angle: no limit, one side, a narrow range, about a turn, or wider."""
    scale = 1.0 if degrees else np.pi / 180.0
    low = rng.uniform(-400, 400, (n, 3))
    width = rng.choice([0.0, 5.0, 40.0, 90.0, 179.0, 359.0, 360.0, 400.0, 700.0], (n, 3))
    high = low + width
    kind = rng.integers(0, 6, (n, 3))
    low = np.where(kind == 0, -np.inf, low)  # one-sided or none
    high = np.where((kind == 0) & (rng.random((n, 3)) < 0.5), np.inf, high)
    high = np.where(kind == 1, np.inf, high)
    return np.stack([low * scale, high * scale], axis=-1)


def brute_closest(angles, reference, bounds, seq, degrees):
    """Least (violation, distance) over the enumerated discrete candidates, per row."""
    period = TURN_DEG if degrees else 2 * np.pi
    low, high = bounds[..., 0], bounds[..., 1]
    best_v = np.full(len(angles), np.inf)
    best_d = np.full(len(angles), np.inf)
    # Window of whole turns centred (with floor, not the library's round) per angle on the
    # reference pulled into the limits: every candidate that can win lies within it.
    focus = np.clip(reference, low, high)
    for branch in (angles, second_branch(angles, seq, period)):
        centre = np.floor((focus - branch) / period)
        cand = branch[:, None, :] + (centre[:, None, :] + SHIFTS[None]) * period  # (N, 13**3, 3)
        v = violation_of(cand, low[:, None], high[:, None])
        v = np.round(v / (1e-9 * period)) * (1e-9 * period)  # equal to rounding: equal
        d = np.abs(cand - reference[:, None]).sum(axis=-1)
        for i in range(len(angles)):
            order = rank_key(v[i], d[i])[0]
            if (v[i, order], d[i, order]) < (best_v[i], best_d[i]):
                best_v[i], best_d[i] = v[i, order], d[i, order]
    return best_v, best_d


def assert_same_rotation(out, angles, seq, degrees, tol=None):
    tol = tol if tol is not None else (1e-11 if degrees else 1e-12)
    err = rotation_error(matrix_from_euler(out, seq, degrees), matrix_from_euler(angles, seq, degrees))
    assert np.max(err, initial=0.0) <= tol, float(np.max(err))


# --------------------------------------------------------------------------- closest_euler


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [True, False], ids=["deg", "rad"])
@pytest.mark.parametrize("seq", ALL_SEQS)
@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_closest_matches_brute_force_off_lock(seq, degrees, seed):
    rng = np.random.default_rng(seed)
    angles, reference = make_batch(seq, seed, "uniform", n=300, degrees=degrees)
    period = TURN_DEG if degrees else 2 * np.pi
    off = lock_distance(angles[:, 1], seq, period)[0] > 1e-3 * period
    angles, reference = angles[off], reference[off]
    bounds = draw_bounds(rng, len(angles), degrees)
    out = ef.closest_euler(angles, seq, reference=reference, degrees=degrees, bounds=bounds)
    assert_same_rotation(out, angles, seq, degrees)
    want_v, want_d = brute_closest(angles, reference, bounds, seq, degrees)
    got_v = violation_of(out, bounds[..., 0], bounds[..., 1])
    got_d = np.abs(out - reference).sum(axis=-1)
    slack = 1e-9 * period
    assert np.allclose(got_v, want_v, rtol=0, atol=slack)
    assert np.allclose(got_d, want_d, rtol=0, atol=slack + 1e-12 * np.abs(reference).sum(-1))
    # The public helper agrees with the definition.
    assert np.allclose(ef.bounds_violation(out, bounds).sum(-1), got_v, rtol=0, atol=1e-12)


def brute_continuum(angles, reference, bounds, seq, upper, degrees):
    """Least (violation, distance) at exact lock: middle by shifts, outer on the lines."""
    period = TURN_DEG if degrees else 2 * np.pi
    s = LOCK_SIGNS[(seq, upper)]
    low, high = bounds[..., 0], bounds[..., 1]
    mid = angles[:, 1, None] + np.arange(-6, 7) * period
    mv = np.clip(low[:, 1, None] - mid, 0, None) + np.clip(mid - high[:, 1, None], 0, None)
    md = np.abs(mid - reference[:, 1, None])
    best = []
    for i in range(len(angles)):
        j = rank_key(mv[i], md[i])[0]
        best_outer = (np.inf, np.inf)
        invariant = angles[i, 0] + s * angles[i, 2]
        for m in range(-12, 13):
            total = invariant + m * period  # a + s*c on this line
            ra, rc = reference[i, 0], reference[i, 2]
            points = [low[i, 0], high[i, 0], ra, total - s * rc,
                      total - s * low[i, 2], total - s * high[i, 2]]
            for a in points:
                if not np.isfinite(a):
                    continue
                c = s * (total - a)
                v = violation_of(np.array([a, c]), low[i, ::2], high[i, ::2])
                v = np.round(v / (1e-9 * period))  # equal to rounding: equal
                d = abs(a - ra) + abs(c - rc)
                best_outer = min(best_outer, (v, d))
        best.append((mv[i, j] + best_outer[0] * 1e-9 * period, md[i, j] + best_outer[1]))
    return np.array(best).T


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [True, False], ids=["deg", "rad"])
@pytest.mark.parametrize("seq", ALL_SEQS)
@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), upper=st.booleans())
def test_closest_at_lock_matches_brute_force(seq, degrees, seed, upper):
    rng = np.random.default_rng(seed)
    period = TURN_DEG if degrees else 2 * np.pi
    n = 60
    angles = rng.uniform(-period, period, (n, 3))
    angles[:, 1] = lock_values(seq, period)[1 if upper else 0] + rng.integers(-1, 2, n) * period
    reference = rng.uniform(-2 * period, 2 * period, (n, 3))
    bounds = draw_bounds(rng, n, degrees)
    out = ef.closest_euler(angles, seq, reference=reference, degrees=degrees, bounds=bounds)
    assert_same_rotation(out, angles, seq, degrees, tol=1e-11 if degrees else 1e-11)
    want_v, want_d = brute_continuum(angles, reference, bounds, seq, upper, degrees)
    got_v = violation_of(out, bounds[..., 0], bounds[..., 1])
    got_d = np.abs(out - reference).sum(axis=-1)
    slack = 1e-9 * period
    assert np.allclose(got_v, want_v, rtol=0, atol=slack)
    assert np.allclose(got_d, want_d, rtol=0, atol=slack)


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_no_limits_is_closest_euler(seq):
    """All-None bounds give exactly the unbounded answer (lock rows included)."""
    angles, reference = make_batch(seq, 7, "near_second", n=500)
    plain = ef.closest_euler(angles, seq, reference=reference)
    bounded = ef.closest_euler(angles, seq, reference=reference, bounds=[None, None, None])
    assert np.array_equal(plain, bounded)


@pytest.mark.parametrize(
    ("angles", "bounds", "expected"),
    [
        # Unbounded, the second branch (-10, 170, 10) is closer to 0 (190 vs 350)...
        ([170.0, 10.0, -170.0], None, [-10.0, 170.0, 10.0]),
        # ... but b = 170 is outside [-90, 90]: the first branch is the closest inside.
        ([170.0, 10.0, -170.0], [None, [-90, 90], None], [170.0, 10.0, -170.0]),
        # a in [0, 360]: -10 must become 350 on the second branch (350 + 170 + 10 = 530), the
        # first branch costs 170 + 10 + 170 = 350.
        ([170.0, 10.0, -170.0], [[0, 360], None, None], [170.0, 10.0, -170.0]),
        # c in [0, 20]: first branch c = -170 -> 190 (viol 170); second c = 10, inside.
        ([170.0, 10.0, -170.0], [None, None, [0, 20]], [-10.0, 170.0, 10.0]),
        # a fixed to 370 (low == high): a = 10 + 360.
        ([10.0, 20.0, 30.0], [[370, 370], None, None], [370.0, 20.0, 30.0]),
        # No equivalent meets a in [-10, 10]: 30 leaves it by 20, the other branch by 140.
        ([30.0, 40.0, 50.0], [[-10, 10], None, None], [30.0, 40.0, 50.0]),
    ],
)
def test_closest_hand_checked(angles, bounds, expected):
    out = ef.closest_euler(angles, "xyz", reference=[0, 0, 0], degrees=True, bounds=bounds)
    assert np.allclose(out, expected, rtol=0, atol=1e-12)
    assert_same_rotation(out, angles, "xyz", True)


def test_closest_at_lock_hand_checked():
    """zxy at b = -90: only a + c (= 180) is fixed; a limited to [0, 100]."""
    out = ef.closest_euler([180.0, -90.0, 0.0], "zxy", reference=[170, -80, 10], degrees=True,
                           bounds=[[0, 100], None, None])
    # a' <= 100 costs 170 - a' on a and as much on c (c' = 180 - a'): a' = 100 is best.
    assert np.allclose(out, [100.0, -90.0, 80.0], rtol=0, atol=1e-12)
    assert_same_rotation(out, [180.0, -90.0, 0.0], "zxy", True)


def test_unmeetable_limits_are_reported():
    bounds = [[-10, 10], [0, 5], None]
    out = ef.closest_euler([30.0, 40.0, 50.0], "xyz", reference=[0, 0, 0], degrees=True,
                           bounds=bounds)
    # a = 30 (20 outside) and b = 40 (35 outside); the other branch (210, 140, 230) is worse.
    assert np.allclose(ef.bounds_violation(out, bounds), [20.0, 35.0, 0.0])


def test_inside_values_come_back_bit_identical():
    angles = np.array([0.1, -0.0, 3.0])
    out = ef.closest_euler(angles, "ZXZ", reference=[0, 0.1, 3], bounds=[[-1, 1], None, [0, 4]])
    assert out.tobytes() == angles.tobytes()


def test_bounds_per_row_broadcast():
    angles = np.array([[170.0, 10.0, -170.0]] * 2)
    bounds = np.array([[[-np.inf, np.inf]] * 3, [[-np.inf, np.inf], [-90, 90], [-np.inf, np.inf]]])
    out = ef.closest_euler(angles, "xyz", reference=[0, 0, 0], degrees=True, bounds=bounds)
    assert np.allclose(out, [[-10, 170, 10], [170, 10, -170]])


@pytest.mark.parametrize(
    ("bounds", "error", "words"),
    [
        ([[10, 0], None, None], ValueError, "low <= high"),
        ([[0, 10], None], TypeError, "3 items"),
        ([[0, 10, 20], None, None], ValueError, "angle a"),
        ([[0, "x"], None, None], TypeError, "high limit of angle a"),
        ([[0, True], None, None], TypeError, "high limit"),
        ([None, [np.nan, 1], None], ValueError, "NaN for angle b"),
        ([None, None, [np.inf, 1]], ValueError, "wrong side for angle c"),
        ([None, None, [0, 1e9]], ValueError, "within +-1e+08"),
        (np.zeros((3, 3)), ValueError, "shape (3, 2)"),
        (np.zeros((4, 3, 2)), ValueError, "broadcasting"),
        ("0:10", TypeError, "bounds"),
    ],
)
def test_bad_bounds(bounds, error, words):
    with pytest.raises(error, match="bounds") as info:
        ef.closest_euler(np.zeros((2, 3)), "xyz", reference=[0, 0, 0], bounds=bounds)
    assert words in str(info.value)
    with pytest.raises(error, match="bounds"):
        ef.unroll(np.zeros((5, 2, 3)), "xyz", bounds=bounds)


def test_bad_bounds_index_named():
    bounds = np.zeros((2, 3, 2))
    bounds[1, 2] = [5, 1]
    with pytest.raises(ValueError, match=r"for angle c \(third\) at index \(1,\)"):
        ef.bounds_violation(np.zeros((2, 3)), bounds)


def test_bounds_checked_on_empty_curves():
    with pytest.raises(ValueError, match="low <= high"):
        ef.unroll(np.zeros((0, 3)), "xyz", bounds=[[1, 0], None, None])


# --------------------------------------------------------------------------- unroll


def brute_path(x, bounds, seq, degrees):
    """Least (total violation, total L1 length) over every branch sequence of one curve."""
    period = TURN_DEG if degrees else 2 * np.pi
    low, high = bounds[:, 0], bounds[:, 1]
    branches = np.stack([x, second_branch(x, seq, period)])  # (2, T, 3)
    limited = np.isfinite(low) | np.isfinite(high)
    best = (np.inf, np.inf)
    for path in itertools.product((0, 1), repeat=len(x)):
        prev = None
        viol = length = 0.0
        for t, br in enumerate(path):
            value = branches[br, t].copy()
            cand = value[None] + np.arange(-8, 9)[:, None] * period  # (17, 3)
            v = np.clip(low - cand, 0, None) + np.clip(cand - high, 0, None)
            for i in range(3):
                if limited[i]:
                    value[i] = cand[np.argmin(v[:, i]), i]  # limits narrower than a turn
                elif prev is not None:
                    value[i] = cand[np.argmin(np.abs(cand[:, i] - prev[i])), i]
            viol += violation_of(value, low, high)
            if prev is not None:
                length += np.abs(value - prev).sum()
            prev = value
        best = min(best, (viol, length))
    return best


@pytest.mark.slow
@pytest.mark.parametrize("seq", ["ZXY", "xyz", "ZXZ", "yxy"])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), frames=st.integers(2, 7))
def test_unroll_is_the_best_path(seq, seed, frames):
    rng = np.random.default_rng(seed)
    # A random walk of rotations, sampled as canonical triplets (flips and wraps included).
    x = ef.quat_to_euler(_walk(rng, frames), seq, degrees=True)
    bounds = draw_bounds(rng, 1)[0]
    bounds[:, 1] = np.minimum(bounds[:, 1], bounds[:, 0] + 359.0)  # narrower than a turn
    one_sided = ~(np.isfinite(bounds[:, 0]) & np.isfinite(bounds[:, 1]))
    bounds[one_sided] = [-np.inf, np.inf]  # (the oracle fixes turns by narrow limits only)
    out = ef.unroll(x, seq, degrees=True, bounds=bounds)
    assert_same_rotation(out, x, seq, True)
    want_v, want_l = brute_path(x, bounds, seq, True)
    got_v = violation_of(out, bounds[:, 0], bounds[:, 1]).sum()
    got_l = np.abs(np.diff(out, axis=0)).sum()
    assert got_v == pytest.approx(want_v, abs=1e-7)
    assert got_l <= want_l + 1e-7


@pytest.mark.parametrize("seq", ["ZXY", "xyz", "ZXZ", "yxy"])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), frames=st.integers(1, 5))
def test_unroll_with_reference_starts_at_the_bounded_closest(seq, seed, frames):
    # Frame 0 with a reference is closest_euler(frame 0, reference, bounds), on whichever
    # branch that lies; the rest of the curve keeps every rotation.
    rng = np.random.default_rng(seed)
    x = ef.quat_to_euler(_walk(rng, frames), seq, degrees=True)
    bounds = draw_bounds(rng, 1)[0]
    reference = rng.uniform(-400, 400, 3)
    out = ef.unroll(x, seq, degrees=True, bounds=bounds, reference=reference)
    assert_same_rotation(out, x, seq, True)
    start = ef.closest_euler(x[0], seq, reference=reference, degrees=True, bounds=bounds)
    np.testing.assert_allclose(out[0], start, atol=1e-9)


def test_reference_start_on_the_other_branch_is_inside_the_bounds():
    # Found in review: the start lies on the other branch of frame 0; it used to be rebuilt on
    # the given branch and came back as the input, outside the limit of the third angle.
    x = np.array([[51.674, -85, 80.8202], [47.1019, -77.1205, 59.8892]])
    bounds = [None, None, [-243.29, 56.71]]
    out = ef.unroll(x, "XYZ", degrees=True, bounds=bounds, reference=x[0])
    assert ef.bounds_violation(out, bounds).max() == 0
    assert_same_rotation(out, x, "XYZ", True)


def _walk(rng, frames):
    """Quaternions of a random walk with steps of a few to tens of degrees."""
    q = [Rotation.from_rotvec(rng.normal(size=3))]
    scale = rng.choice([0.2, 0.8])
    for _ in range(frames - 1):
        q.append(q[-1] * Rotation.from_rotvec(rng.normal(scale=scale, size=3)))
    return np.stack([r.as_quat() for r in q])


def knee_take(noise_deg=1.5, frames=240, seed=3):
    """A ZXY knee: a hinge about X from 16 past 90 to 145 and back, with small smooth noise
    about all three axes (so the curve passes near, not through, gimbal lock), as a file
    would hold it: canonical triplets, and the hinge angle it was made from."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, frames)
    hinge = 16.0 + (145.0 - 16.0) * np.sin(np.pi * t) ** 2
    noise = rng.normal(size=(frames + 16, 3))
    kernel = np.ones(9) / 9
    for _ in range(3):
        noise = np.apply_along_axis(lambda v: np.convolve(v, kernel, "same"), 0, noise)
    noise = noise[8:-8] / noise[8:-8].std() * np.deg2rad(noise_deg)
    rot = Rotation.from_euler("X", hinge[:, None], degrees=True) * Rotation.from_rotvec(noise)
    return ef.quat_to_euler(rot.as_quat(), "ZXY", degrees=True), hinge


KNEE_LIMITS = [[-90, 90], [-10, 170], [-90, 90]]


def test_knee_with_limits_ends_as_the_file_had_it():
    x, hinge = knee_take()
    # The take passes near lock (within 1 degree) without reaching it.
    assert 0.05 < np.min(90 - np.abs(x[:, 1])) < 1.0
    out = ef.unroll(x, "ZXY", degrees=True, bounds=KNEE_LIMITS)
    assert_same_rotation(out, x, "ZXY", True)
    assert not ef.bounds_violation(out, KNEE_LIMITS).any()
    # Ends as in the file (about (-1, 15, 1)), not on the other branch (-180, 165, 180).
    assert np.array_equal(out[-1], x[-1])
    assert np.all(np.abs(out[-1]) < [5, 20, 5])
    # The middle angle is the hinge (to the noise), past 90 and back.
    assert np.max(np.abs(out[:, 1] - hinge)) < 6.0
    assert out[:, 1].max() > 140


def test_knee_limits_that_cannot_hold_near_lock_are_reported():
    """Z and Y limited to +-45: near lock every continuous curve swings them by about 90."""
    x, _ = knee_take()
    limits = [[-45, 45], [-10, 170], [-45, 45]]
    out = ef.unroll(x, "ZXY", degrees=True, bounds=limits)
    assert_same_rotation(out, x, "ZXY", True)
    outside = ef.bounds_violation(out, limits).sum(-1)
    # Outside only where no equivalent triplet is inside, and then by the least possible.
    least = ef.bounds_violation(
        ef.closest_euler(x, "ZXY", reference=out, degrees=True, bounds=limits), limits
    ).sum(-1)
    assert np.allclose(outside, least, rtol=0, atol=1e-9)
    assert 0 < np.count_nonzero(outside) < 10
    assert np.array_equal(out[-1], x[-1])


def held_arm(frames=400, circles=8):
    """A ZXY upper arm held near b = 90 while its orientation circles around the lock: any
    continuous curve winds the outer angles a whole turn per circle."""
    phase = 2 * np.pi * circles * np.arange(frames) / frames
    wobble = np.deg2rad(6.0) * np.stack([np.cos(phase), 0 * phase, np.sin(phase)], -1)
    rot = Rotation.from_euler("ZXY", [10, 90, -5], degrees=True) * Rotation.from_rotvec(wobble)
    return ef.quat_to_euler(rot.as_quat(), "ZXY", degrees=True)


def test_held_arm_stays_inside_plus_minus_180():
    x = held_arm()
    winding = ef.unroll(x, "ZXY", degrees=True)
    assert np.abs(winding).max() > 900  # the take winds without limits
    limits = [[-180, 180]] * 3
    out = ef.unroll(x, "ZXY", degrees=True, bounds=limits)
    assert_same_rotation(out, x, "ZXY", True)
    assert not ef.bounds_violation(out, limits).any()
    assert np.abs(out).max() <= 180.0


def test_per_curve_limits_match_separate_calls():
    knee, _ = knee_take(frames=120)
    arm = held_arm(frames=120)
    both = np.stack([knee, arm], axis=1)  # (T, 2, 3)
    limits = np.array([KNEE_LIMITS, [[-180, 180]] * 3], dtype=float)
    out = ef.unroll(both, "ZXY", degrees=True, bounds=limits)
    assert np.array_equal(out[:, 0], ef.unroll(knee, "ZXY", degrees=True, bounds=KNEE_LIMITS))
    assert np.array_equal(out[:, 1], ef.unroll(arm, "ZXY", degrees=True, bounds=limits[1]))
    moved = ef.unroll(np.moveaxis(both, 0, 1), "ZXY", axis=1, degrees=True, bounds=limits)
    assert np.array_equal(moved, np.moveaxis(out, 0, 1))


def test_continuous_curve_inside_limits_is_a_fixed_point():
    rng = np.random.default_rng(11)
    curve = np.cumsum(rng.normal(scale=2.0, size=(300, 3)), axis=0) * [1, 0.2, 1]
    limits = [[-1000, 1000], [-85, 85], None]
    curve[:, 1] = np.clip(curve[:, 1], -80, 80)
    out = ef.unroll(curve, "xyz", degrees=True, bounds=limits)
    assert out.tobytes() == curve.tobytes()


def test_reference_sets_frame_zero():
    x, _ = knee_take(frames=60)
    ref = [0.0, 200.0, 0.0]  # nearer the second branch, which the limits exclude
    out = ef.unroll(x, "ZXY", degrees=True, bounds=KNEE_LIMITS, reference=ref)
    start = ef.closest_euler(x[0], "ZXY", reference=ref, degrees=True, bounds=KNEE_LIMITS)
    assert np.array_equal(out[0], start)
    assert np.array_equal(out, ef.unroll(x, "ZXY", degrees=True, bounds=KNEE_LIMITS))


def test_branch_change_where_it_costs_least():
    """The middle angle rises from 11 to 171 but is limited to at most 120: the first branch
    is inside at the start only, the second (180 - b) at the end only, both in between. A
    change from (4, b, -6) to (184, 180 - b, 174) costs 360 + |180 - b_t - b_(t-1)| (a and c
    limited to [-90, 270], so 184 and 174 are their only values there): least between
    b = 87 and b = 91, frames 19 and 20, whatever branch the input gives each frame on."""
    b = 11.0 + 4.0 * np.arange(41)
    first = np.stack([np.full(41, 4.0), b, np.full(41, -6.0)], axis=-1)
    second = np.stack([np.full(41, 184.0), 180.0 - b, np.full(41, 174.0)], axis=-1)
    given = np.where(np.random.default_rng(2).random((41, 1)) < 0.5, first, second)
    limits = [[-90, 270], [-180, 120], [-90, 270]]
    out = ef.unroll(given, "xyz", degrees=True, bounds=limits)
    assert np.array_equal(out[:20], first[:20])
    assert np.array_equal(out[20:], second[20:])


@pytest.mark.parametrize("seq", ["ZXY", "zxz"])
def test_locked_frames_inside_limits(seq):
    """Frames at exact lock: each is the closest inside the limits from the output before."""
    rng = np.random.default_rng(5)
    lock = lock_values(seq, 360.0)[1]
    x = rng.uniform(-180, 180, (50, 3))
    x[10:30, 1] = lock
    limits = [[-60, 60], None, [-60, 60]]
    out = ef.unroll(x, seq, degrees=True, bounds=limits)
    assert_same_rotation(out, x, seq, True)
    for t in range(11, 30):
        step = ef.closest_euler(x[t], seq, reference=out[t - 1], degrees=True, bounds=limits)
        assert np.allclose(out[t], step, rtol=0, atol=1e-12)


@pytest.mark.parametrize("turns", [0, 3, 159155])  # up to about 1e6 rad
def test_huge_angles_stay_exact(turns):
    """Exact to rounding of the outputs' own size (an ulp of 1e6 is 1.2e-10)."""
    x, _ = knee_take(frames=80)
    radians = np.deg2rad(x) + 2 * np.pi * turns * np.array([1, 0, -1])
    limits = [None, [-0.2, 3.0], None]
    tol = 1e-12 + 2 * np.spacing(np.abs(radians).max())
    out = ef.unroll(radians, "ZXY", bounds=limits)
    assert_same_rotation(out, radians, "ZXY", False, tol=tol)
    assert not ef.bounds_violation(out, limits).any()
    # Limited to small values, huge inputs come back small and exact.
    small = ef.unroll(radians, "ZXY", bounds=[[-4, 4], [-0.2, 3.0], [-4, 4]])
    assert np.abs(small).max() <= 4
    assert_same_rotation(small, radians, "ZXY", False)
    start = ef.closest_euler(radians, "ZXY", reference=[0, 0, 0], bounds=[[-4, 4]] * 3)
    assert_same_rotation(start, radians, "ZXY", False)


def test_float32_and_single_frame():
    x = np.array([[170.0, 10.0, -170.0]], dtype=np.float32)
    out = ef.unroll(x, "xyz", degrees=True, bounds=[None, None, [0, 360]])
    assert out.dtype == np.float64
    assert np.array_equal(out, [[170.0, 10.0, 190.0]])


@pytest.mark.parametrize("seq", ["ZXY", "zyz"])
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_every_frame_leaves_the_limits_least(seq, seed):
    """Any limits (wide ones too): the path never leaves the limits more than it must, at
    any frame, and keeps every rotation."""
    rng = np.random.default_rng(seed)
    x = ef.quat_to_euler(_walk(rng, 30), seq, degrees=True)
    limits = draw_bounds(rng, 1)[0]
    out = ef.unroll(x, seq, degrees=True, bounds=limits)
    assert_same_rotation(out, x, seq, True)
    least = ef.closest_euler(x, seq, reference=out, degrees=True, bounds=limits)
    assert np.allclose(ef.bounds_violation(out, limits).sum(-1),
                       ef.bounds_violation(least, limits).sum(-1), rtol=0, atol=1e-9)


def test_jump_rule_keeps_a_take_inside_its_limits_as_the_closest_steps_make_it():
    # A spliced T-pose on frame 0, then a clean take inside [-180, 180]: the whole-curve optimum
    # alone would carry frames 1.. onto the other branch (shorter from the T-pose); with the
    # jump rule the take stays as the closest-step rule keeps it.
    t = np.arange(100.0)
    take = np.c_[np.full(100, 150.0), -40 + 5 * np.sin(t / 10), -110 + 3 * np.cos(t / 7)]
    take[0] = 0.0
    bounds = [(-180, 180)] * 3
    kept = ef.unroll(take, "ZYX", degrees=True, bounds=bounds, jump_threshold=30)
    np.testing.assert_array_equal(kept, ef.unroll(take, "ZYX", degrees=True, jump_threshold=30))
    np.testing.assert_array_equal(kept, take)
    optimum = ef.unroll(take, "ZYX", degrees=True, bounds=bounds)
    assert np.abs(optimum[1:] - take[1:]).max() > 90  # what the rule prevents


def test_jump_rule_leaves_the_optimum_to_curves_that_would_leave_the_limits():
    # A spin past 180 cannot stay inside [-180, 180] by the closest steps: it takes the
    # bounded optimum (inside), with and without a jump rule alike.
    spin = np.c_[np.linspace(0, 400, 41), np.zeros(41), np.zeros(41)]
    canonical = (spin + 180) % 360 - 180
    bounds = [(-180, 180)] * 3
    with_rule = ef.unroll(canonical, "xyz", degrees=True, bounds=bounds, jump_threshold=30)
    np.testing.assert_array_equal(with_rule, ef.unroll(canonical, "xyz", degrees=True,
                                                       bounds=bounds))
    assert ef.bounds_violation(with_rule, bounds).max() == 0
