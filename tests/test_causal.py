"""One rule for the per-frame filter (issue 16, class 7): EulerFilter == unroll(causal=True).

Both take every decision about a frame from one step kernel (``eulerfilter._step``); unroll's
causal path runs it at events and the blocked recurrence between. Here the two are compared
bit for bit over every combination of options (bounds, jump threshold, reference, lock
tolerance, unit), all 24 sequences, curves with locked runs (exact and within the tolerance)
and glitches, one rotation and bones, quaternions and Euler input, on both kernel paths.
Without the options that make unroll look ahead, plain unroll is the same curve.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXCERPT_DIR
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import both_paths  # noqa: F401 (the fixture)
from strategies import ALL_SEQS, TWO_PI, limits, lock_values

import eulerfilter as ef
from eulerfilter import _step
from eulerfilter._seq import parse_seq
from eulerfilter.bvh import read_bvh

# Every test of the module runs on the NumPy and on the compiled kernel path.
pytestmark = pytest.mark.usefixtures("both_paths")

EXAMPLES = 30


def run_filter(f: ef.EulerFilter, frames, method: str) -> np.ndarray:
    return np.array([getattr(f, method)(frame) for frame in frames])


def make_curve(seq, seed, count, bones, degrees, lock_tol, locked_share, glitch_share, step):
    """Random-walk triplets (count, bones, 3) with locked runs and glitches."""
    rng = np.random.default_rng(seed)
    period = 360.0 if degrees else TWO_PI
    angles = np.cumsum(rng.normal(0.0, step, (count, bones, 3)), axis=0)
    if degrees:
        angles = np.rad2deg(angles)
    # Locked runs of 1 to 4 frames, exactly at a lock or within lock_tol of it.
    locks = np.array(lock_values(seq, period))
    starts = np.flatnonzero(rng.random(count) < locked_share)
    for start in starts:
        length = int(rng.integers(1, 5))
        which = locks[rng.integers(0, 2, bones)]
        tol = np.rad2deg(lock_tol) if degrees else lock_tol
        offset = rng.choice([0.0, 0.5, -0.9]) * tol
        angles[start : start + length, :, 1] = which + offset
    # Glitches: random triplets (a marker swap, a spliced pose) for a frame or two.
    for start in np.flatnonzero(rng.random(count) < glitch_share):
        length = int(rng.integers(1, 3))
        angles[start : start + length] = rng.uniform(-0.5, 0.5, (bones, 3)) * period
    return angles


@st.composite
def options(draw):
    """One combination of every option of the filter and the curve it is fed."""
    degrees = draw(st.booleans())
    threshold = draw(st.sampled_from([None, 20.0, 45.0, 90.0]))
    if threshold is not None and not degrees:
        threshold = float(np.deg2rad(threshold))
    return dict(
        seq=draw(st.sampled_from(ALL_SEQS)),
        degrees=degrees,
        lock_tol=draw(st.sampled_from([0.0, 1e-9, 1e-6, 1e-4])),
        jump_threshold=threshold,
        bounds=draw(st.one_of(st.none(), limits(degrees))),
        with_reference=draw(st.booleans()),
        seed=draw(st.integers(0, 2**32 - 1)),
        locked_share=draw(st.sampled_from([0.0, 0.05, 0.2])),
        glitch_share=draw(st.sampled_from([0.0, 0.05, 0.15])),
        step=draw(st.sampled_from([0.05, 0.3, 1.0])),
    )


def filter_and_unroll(opts, count=50, bones=3, method="update_euler"):
    """Feed a curve to filters and to unroll(causal=True); return (bones, singles, unrolled)."""
    seq, degrees = opts["seq"], opts["degrees"]
    angles = make_curve(seq, opts["seed"], count, bones, degrees, opts["lock_tol"],
                        opts["locked_share"], opts["glitch_share"], opts["step"])
    period = 360.0 if degrees else TWO_PI
    reference = angles[0] + np.array([1.0, -2.0, 0.3]) * period if opts["with_reference"] \
        else None
    kwargs = dict(degrees=degrees, lock_tol=opts["lock_tol"],
                  jump_threshold=opts["jump_threshold"], bounds=opts["bounds"])
    if method == "update":
        frames = ef.euler_to_quat(angles, seq, degrees=degrees)
        curve = ef.quat_to_euler(frames, seq, degrees=degrees)
    else:
        frames = curve = angles
    together = run_filter(ef.EulerFilter(seq, reference=reference, **kwargs), frames, method)
    alone = np.stack([run_filter(ef.EulerFilter(
        seq, reference=None if reference is None else reference[b], **kwargs), frames[:, b],
        method) for b in range(bones)], axis=1)
    unrolled = ef.unroll(curve, seq, reference=reference, causal=True, **kwargs)
    return together, alone, unrolled, curve


@settings(max_examples=EXAMPLES, deadline=None)
@given(opts=options())
def test_filter_is_causal_unroll_for_every_option(opts):
    together, alone, unrolled, _ = filter_and_unroll(opts)
    # The one-rotation filters run the scalar step, the bones filter the row step, unroll
    # the blocked recurrence between events: the same decisions, bit for bit.
    np.testing.assert_array_equal(alone, unrolled)
    np.testing.assert_array_equal(together, unrolled)


@settings(max_examples=EXAMPLES // 2, deadline=None)
@given(opts=options())
def test_filter_of_quaternions_is_causal_unroll_of_their_canonical_triplets(opts):
    together, alone, unrolled, _ = filter_and_unroll(opts, count=40, bones=2, method="update")
    np.testing.assert_array_equal(alone, unrolled)
    np.testing.assert_array_equal(together, unrolled)


@pytest.mark.slow
@pytest.mark.parametrize("seq", ALL_SEQS)
@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
def test_every_sequence_with_every_event(seq, degrees):
    # Locked runs, glitches, jumps and bounds together in each of the 24 sequences.
    threshold = 30.0 if degrees else float(np.deg2rad(30.0))
    bounds = [[-200.0, 200.0], None, [-170.0, 190.0]]
    if not degrees:
        bounds = [np.deg2rad(side).tolist() if side is not None else None for side in bounds]
    opts = dict(seq=seq, degrees=degrees, lock_tol=1e-9, jump_threshold=threshold,
                bounds=bounds, with_reference=False, seed=7, locked_share=0.1,
                glitch_share=0.1, step=0.4)
    for with_bounds in (False, True):
        for with_reference in (False, True):
            case = dict(opts, bounds=bounds if with_bounds else None,
                        with_reference=with_reference)
            together, alone, unrolled, _ = filter_and_unroll(case, count=80, bones=2)
            np.testing.assert_array_equal(alone, unrolled)
            np.testing.assert_array_equal(together, unrolled)


@settings(max_examples=EXAMPLES, deadline=None)
@given(opts=options())
def test_without_lookahead_features_causal_is_plain_unroll(opts):
    # No jump threshold, no bounds, no locked frame: nothing for unroll to look ahead at, so
    # the causal and the plain curve (and the filter) are one and the same.
    opts = dict(opts, jump_threshold=None, bounds=None, locked_share=0.0)
    together, _, unrolled, curve = filter_and_unroll(opts)
    seq, degrees = opts["seq"], opts["degrees"]
    period = 360.0 if degrees else TWO_PI
    reference = curve[0] + np.array([1.0, -2.0, 0.3]) * period if opts["with_reference"] \
        else None
    plain = ef.unroll(curve, seq, degrees=degrees, lock_tol=opts["lock_tol"],
                      reference=reference)
    from eulerfilter._equivalents import lock_sign_and_mask, working_units

    period, tol = working_units(degrees, opts["lock_tol"])
    locked, _ = lock_sign_and_mask(curve[..., 1], parse_seq(seq), period, tol)
    if locked.any():  # a glitch drawn within lock_tol of lock (lock_tol 1e-4): a lock event
        return
    np.testing.assert_array_equal(unrolled, plain)
    np.testing.assert_array_equal(together, plain)


def test_causal_unroll_keeps_axis_and_shape():
    angles = make_curve("ZXY", 3, 30, 4, True, 1e-9, 0.1, 0.1, 0.3)
    moved = np.moveaxis(angles, 0, 1)  # (bones, frames, 3), time axis 1
    out = ef.unroll(moved, "ZXY", degrees=True, axis=1, causal=True, jump_threshold=30.0)
    direct = ef.unroll(angles, "ZXY", degrees=True, causal=True, jump_threshold=30.0)
    np.testing.assert_array_equal(out, np.moveaxis(direct, 0, 1))
    assert ef.unroll(angles[:1], "ZXY", degrees=True, causal=True).tolist() == \
        angles[:1].tolist()
    with pytest.raises(TypeError, match="causal: expected True or False"):
        ef.unroll(angles, "ZXY", causal="yes")


def test_causal_unroll_is_idempotent_off_lock():
    angles = make_curve("xyz", 5, 60, 3, True, 1e-9, 0.0, 0.1, 0.5)
    once = ef.unroll(angles, "xyz", degrees=True, causal=True, jump_threshold=30.0)
    np.testing.assert_array_equal(
        ef.unroll(once, "xyz", degrees=True, causal=True, jump_threshold=30.0), once)


def test_winding_past_the_angle_bound_folds_as_the_filter_does():
    # A spin of 90 degrees a frame from just under 1e8: closest folds each output back
    # by whole turns; the causal path hands such frames to the step kernel.
    spin = np.zeros((12, 1, 3))
    spin[:, 0, 0] = (99999000.0 + 90.0 * np.arange(12) + 180.0) % 360.0 - 180.0
    spin[0, 0, 0] = 99999000.0
    filtered = run_filter(ef.EulerFilter("xyz", degrees=True), spin[:, 0], "update_euler")
    causal = ef.unroll(spin, "xyz", degrees=True, causal=True)[:, 0]
    np.testing.assert_array_equal(causal, filtered)
    assert np.abs(causal).max() <= 1e8


def test_the_one_step_rule():
    # The jump rule of one step: from (0, 0, 0) the rotation jumps by 156 degrees; its second
    # branch is 20 degrees nearer, not more than the jump: the input stays as given.
    rule = _step.StepRule(parse_seq("xyz"), True, 1e-9, 30.0)
    prev = (0.0, 0.0, 0.0)
    x = (100.0, 80.0, 100.0)
    assert _step.step_one(x, prev, prev, None, rule) == x
    rows = _step.step_rows(np.array([x]), np.array([prev]), np.array([prev]), None, rule)
    assert rows.tolist() == [list(x)]
    # With bounds that the given triplet leaves, the bounded closest triplet.
    limits = np.array([[-90.0, 90.0], [-180.0, 180.0], [-180.0, 180.0]])
    bounded = _step.step_one(x, prev, prev, _step.Limits(limits), rule)
    assert bounded == (-80.0, 100.0, -80.0)
    rows = _step.step_rows(np.array([x]), np.array([prev]), np.array([prev]), limits[None],
                           rule)
    assert rows.tolist() == [list(bounded)]


def test_committed_cmu_excerpts_filter_equals_causal_unroll():
    # Every joint of every committed excerpt, degrees, the CLI's threshold: the filter fed
    # the file frame by frame is unroll(causal=True) of the whole take, bit for bit.
    for path in sorted(EXCERPT_DIR.glob("*.bvh")):
        motion = read_bvh(path)
        for joint in motion.joints:
            columns = list(joint.rotation_columns)
            if len(columns) != 3:
                continue
            angles = motion.values[:, columns]
            f = ef.EulerFilter(joint.seq, degrees=True, jump_threshold=30.0)
            live = run_filter(f, angles, "update_euler")
            offline = ef.unroll(angles, joint.seq, degrees=True, jump_threshold=30.0,
                                causal=True)
            np.testing.assert_array_equal(live, offline, err_msg=f"{path.name} {joint.name}")


# Found by the exploring profile: a frame at exact lock with bounds that the scalar step
# placed an ulp away from the bounded kernel's continuum point.
LOCKED_WITH_BOUNDS = [
    (dict(seq="xyx", degrees=False, lock_tol=0.0, jump_threshold=None,
          bounds=[[-0.2617993877991494, 0.2617993877991494], None,
                  [-0.2617993877991494, 0.2617993877991494]],
          with_reference=False, seed=0, locked_share=0.2, glitch_share=0.0, step=0.05),
     "update", 40, 2),
    (dict(seq="xyz", degrees=False, lock_tol=0.0, jump_threshold=None,
          bounds=[None, [-1.5795229730548683, 1.5795229730548683],
                  [-0.2617993877991494, 0.2617993877991494]],
          with_reference=True, seed=1, locked_share=0.05, glitch_share=0.15, step=1.0),
     "update_euler", 50, 3),
]


@pytest.mark.parametrize(("opts", "method", "count", "bones"), LOCKED_WITH_BOUNDS)
def test_a_locked_frame_with_bounds_is_placed_alike_by_every_step(opts, method, count, bones):
    together, alone, unrolled, curve = filter_and_unroll(opts, count=count, bones=bones,
                                                         method=method)
    locked = np.isclose(np.abs(curve[..., 1]), np.pi if opts["seq"] == "xyx" else np.pi / 2,
                        rtol=0, atol=1e-12)
    assert locked.any()  # the case exercises exact lock
    np.testing.assert_array_equal(alone, unrolled)
    np.testing.assert_array_equal(together, unrolled)
