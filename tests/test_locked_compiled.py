"""A curve with locked runs in one compiled call, against the per-event loop (issue 21).

On the compiled path a curve with locked frames and no real jump goes through
``_compiled._unroll_loops.unroll_locked_curve`` (the event loop, the locked runs and the
stretches between them in one call). It must give what the per-event loop gives, bit for
bit (the same operations in the same order): the NumPy path's loop, and the compiled
path's with the whole-curve kernel switched off. Curves: every sequence, many locked runs
of random lengths (1 included) at either lock, a run at the first or the last frame, short
and long stretches between runs, keyed ramps through lock (the run's own reading kept),
values within 1e-10 of lock and whole turns away from it, several curves at once.

Curves with real jumps go through ``unroll_event_curve`` (the classifier's decisions passed
in per frame): glitches of random rotations (single, long, dense, at the start and at the
end), cuts to other rotations, poses spliced at the start, fast spins, and locked runs
among them, with the command line's threshold.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import HAVE_NUMBA
from strategies import lock_values

import eulerfilter as ef
from eulerfilter import unroll
from eulerfilter._compiled import SWITCH
from eulerfilter._seq import ALL_SEQUENCES
from eulerfilter._unroll import general

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")


def locked_curves(seq: str, frames: int, curves: int, seed: int, ramp: bool,
                  first_locked: bool, last_locked: bool, degrees: bool) -> np.ndarray:
    """Curves (frames, curves, 3) of smooth motion with many locked runs."""
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.normal(0.0, rng.choice([0.05, 0.4, 1.5]), (frames, curves, 3)), axis=0)
    x += rng.uniform(-4.0, 4.0, (1, curves, 3))
    locks = lock_values(seq)
    for n in range(curves):
        t = 0 if first_locked else int(rng.integers(0, 12))
        while t < frames:
            length = int(rng.choice([1, 1, 2, 3, rng.integers(1, 40)]))
            stop = min(frames, t + length)
            lock = locks[int(rng.integers(0, 2))]
            jitter = rng.choice([0.0, 0.0, 1e-10, -1e-10, 2 * np.pi, -2 * np.pi], stop - t)
            x[t:stop, n, 1] = lock + jitter
            if ramp:  # a keyed ramp through lock: the outer angles go on linearly
                x[t:stop, n, 0] = x[t, n, 0] + 0.01 * np.arange(stop - t)
                x[t:stop, n, 2] = x[t, n, 2] - 0.02 * np.arange(stop - t)
            t = stop + int(rng.choice([1, 2, 5, 9, 30, rng.integers(1, 60)]))
        if last_locked:
            x[-1, n, 1] = locks[int(rng.integers(0, 2))]
    return np.rad2deg(x) if degrees else x


def jump_curves(seq: str, frames: int, curves: int, seed: int, degrees: bool) -> np.ndarray:
    """Curves (frames, curves, 3) with real jumps: glitches, cuts, splices, locked runs."""
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.normal(0.0, rng.choice([1.0, 5.0, 20.0]), (frames, curves, 3)), axis=0)
    if rng.random() < 0.3:  # a fast spin on one axis
        x[:, :, 0] += rng.choice([-1.0, 1.0]) * rng.uniform(35.0, 150.0) * np.arange(
            frames)[:, None]
    locks = np.rad2deg(lock_values(seq))
    for n in range(curves):
        for _ in range(int(rng.integers(0, 4))):  # locked runs
            t = int(rng.integers(0, frames))
            x[t : t + int(rng.integers(1, 6)), n, 1] = locks[int(rng.integers(0, 2))]
        kind = rng.choice(["dense", "glitches", "cuts", "start", "end"])
        share = {"dense": rng.choice([0.05, 0.2, 0.5]), "glitches": 0.03, "cuts": 0.0,
                 "start": 0.0, "end": 0.0}[kind]
        replaced = rng.random(frames) < share
        if kind == "start":  # a spliced pose of a few frames, or several jumps near the start
            replaced[: int(rng.integers(1, 12))] = True
            replaced &= rng.random(frames) < 0.7
        elif kind == "end":
            replaced[frames - int(rng.integers(1, 12)):] = True
        elif kind == "glitches" and frames > 12:  # a long glitch too
            t = int(rng.integers(0, frames - 12))
            replaced[t : t + int(rng.integers(1, 12))] = True
        quat = rng.normal(size=(int(replaced.sum()), 4))
        x[replaced, n] = ef.quat_to_euler(quat / np.linalg.norm(quat, axis=-1, keepdims=True),
                                          seq, degrees=True)
        if kind == "cuts":  # the take moves on from another rotation: whole stretches turned
            for t in rng.integers(1, frames, int(rng.integers(1, 4))):
                x[t:, n] += rng.uniform(-180.0, 180.0, 3)
    if rng.random() < 0.5:  # read back canonically, as a file holds them
        x = ef.quat_to_euler(ef.euler_to_quat(x, seq, degrees=True), seq, degrees=True)
    return x if degrees else np.deg2rad(x)


def on_path(path: str, x: np.ndarray, seq: str, whole: bool = True, **options) -> np.ndarray:
    """``unroll`` on the path forced by the switch ("numpy" or "compiled", however small)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(SWITCH, "1" if path == "numpy" else "0")
        patch.setattr(general, "WHOLE_CURVE_COMPILED", whole)
        return unroll(x, seq, **options)


def per_event(x: np.ndarray, seq: str, **options) -> np.ndarray:
    """The compiled path with the whole-curve kernel off: the per-event loop."""
    return on_path("compiled", x, seq, whole=False, **options)


def assert_same(expected: np.ndarray, got: np.ndarray) -> None:
    """Bit for bit: the same values and the same signs of zero."""
    np.testing.assert_array_equal(expected, got)
    assert np.array_equal(np.signbit(expected), np.signbit(got))


@settings(max_examples=300, deadline=None)
@given(seq=st.sampled_from(ALL_SEQUENCES), frames=st.integers(1, 300),
       curves=st.integers(1, 3), seed=st.integers(0, 2**32 - 1), ramp=st.booleans(),
       first_locked=st.booleans(), last_locked=st.booleans(), degrees=st.booleans(),
       with_reference=st.booleans(), threshold=st.sampled_from([None, None, 2.5]))
def test_whole_curve_kernel_equals_the_per_event_loop(seq, frames, curves, seed, ramp,
                                                       first_locked, last_locked, degrees,
                                                       with_reference, threshold):
    x = locked_curves(seq, frames, curves, seed, ramp, first_locked, last_locked, degrees)
    options: dict = {"degrees": degrees}
    if with_reference:
        options["reference"] = x[0] + (40.0 if degrees else 0.7)
    if threshold is not None:  # some curves with a real jump, through unroll_event_curve
        options["jump_threshold"] = np.rad2deg(threshold) if degrees else threshold
    whole = on_path("compiled", x, seq, **options)
    assert_same(per_event(x, seq, **options), whole)
    assert_same(on_path("numpy", x, seq, **options), whole)


@settings(max_examples=400, deadline=None)
@given(seq=st.sampled_from(ALL_SEQUENCES), frames=st.integers(2, 200),
       curves=st.integers(1, 3), seed=st.integers(0, 2**32 - 1), degrees=st.booleans(),
       with_reference=st.booleans(), threshold=st.sampled_from([30.0, 30.0, 10.0, 90.0]))
def test_curves_with_real_jumps_equal_the_per_event_loop(seq, frames, curves, seed, degrees,
                                                         with_reference, threshold):
    x = jump_curves(seq, frames, curves, seed, degrees)
    options: dict = {"degrees": degrees,
                     "jump_threshold": threshold if degrees else np.deg2rad(threshold)}
    if with_reference:
        options["reference"] = x[0] + (40.0 if degrees else 0.7)
    whole = on_path("compiled", x, seq, **options)
    assert_same(per_event(x, seq, **options), whole)
    assert_same(on_path("numpy", x, seq, **options), whole)


@pytest.mark.parametrize("seq", ["xyz", "ZXZ"])
def test_the_benchmark_curve(seq):
    """1000 single locked frames in 10,000 (the benchmark row), stretches of 9 frames."""
    rng = np.random.default_rng(5)
    x = np.cumsum(rng.normal(0.0, 0.05, (10_000, 3)), axis=0)
    x[np.linspace(1, 9_999, 1000).astype(int), 1] = lock_values(seq)[1]
    whole = on_path("compiled", x, seq)
    assert_same(per_event(x, seq), whole)
    assert_same(on_path("numpy", x, seq), whole)


def test_the_kernel_serves_locked_curves(monkeypatch):
    """A curve with a locked run takes the whole-curve kernel on the compiled path."""
    calls = []
    original = general._unroll_compiled
    monkeypatch.setattr(general, "_unroll_compiled",
                        lambda *args: calls.append(1) or original(*args))
    x = np.zeros((12, 3))
    x[3:5, 1] = np.pi / 2
    on_path("compiled", x, "xyz")
    assert calls == [1]


def test_the_kernel_serves_curves_with_real_jumps(monkeypatch):
    """A curve with a real jump takes the compiled event loop, not the per-event one."""
    x = np.zeros((12, 3))
    x[5:7] = [100.0, 20.0, -60.0]  # a glitch of two frames
    expected = per_event(x, "xyz", degrees=True, jump_threshold=30.0)

    def refuse(*args, **kwargs):
        raise AssertionError("the per-event loop ran")

    monkeypatch.setattr(general, "unroll_curve", refuse)
    assert_same(expected, on_path("compiled", x, "xyz", degrees=True, jump_threshold=30.0))
