"""The compiled path (extra ``[fast]``, numba) against the NumPy path, its reference.

Both paths must make the same branch and turn decisions and, as they do the same operations
in the same order, give the same values bit for bit (zeros' signs included), for every kind
of curve: smooth and random motion, exact gimbal-lock runs, ties on grids of pi, huge
angles, several curves at once, with and without a reference, bounds and a jump threshold.
The compiled path is also optional: switched off by ``EULERFILTER_NO_COMPILED`` and not
imported by ``import eulerfilter``.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import HAVE_NUMBA, on_path
from scipy.spatial.transform import Rotation
from strategies import is_proper, lock_values

from eulerfilter import _compiled, unroll
from eulerfilter._seq import ALL_SEQUENCES
from eulerfilter._unroll.fast import block_frames

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
KINDS = ["smooth", "random", "locked", "grid", "huge", "quarter"]


def make_curves(kind: str, seq: str, frames: int, curves: int, seed: int,
                degrees: bool) -> np.ndarray:
    """Triplets (frames, curves, 3) of one kind, in radians or degrees."""
    rng = np.random.default_rng(seed)
    shape = (frames, curves)
    if kind == "smooth":
        rotvec = np.cumsum(rng.normal(0.0, 0.3, shape + (3,)), axis=0).reshape(-1, 3)
        x = Rotation.from_rotvec(rotvec).as_euler(seq).reshape(shape + (3,))
    elif kind == "random":
        x = rng.uniform(-4.0, 4.0, shape + (3,))
    elif kind == "locked":  # runs of frames exactly at (or within 1e-10 of) a lock value
        x = np.cumsum(rng.normal(0.0, 0.4, shape + (3,)), axis=0)
        lock = rng.choice(lock_values(seq), size=shape)
        runs = rng.random(shape) < 0.3
        x[..., 1] = np.where(runs, lock + rng.choice([0.0, 1e-10, -1e-10], size=shape),
                             x[..., 1])
    elif kind == "grid":  # multiples of pi/4 and pi/2: exact ties between branches and turns
        x = rng.integers(-9, 10, shape + (3,)) * (np.pi / rng.choice([2, 4]))
    elif kind == "quarter":  # half-turn steps of single angles
        x = np.cumsum(rng.choice([0.0, np.pi, -np.pi, 0.5], size=shape + (3,)), axis=0)
    else:  # huge windings (1e7 in either unit, within the input bound of 1e8)
        start = rng.uniform(-1e7, 1e7, (1, curves, 3))
        steps = np.cumsum(rng.normal(0.0, 1.0, shape + (3,)), axis=0)
        return start + (np.rad2deg(steps) if degrees else steps)
    return np.rad2deg(x) if degrees else x


def assert_same(numpy_out: np.ndarray, compiled_out: np.ndarray) -> None:
    """Bit for bit: the same values and the same signs of zero."""
    np.testing.assert_array_equal(numpy_out, compiled_out)
    assert np.array_equal(np.signbit(numpy_out), np.signbit(compiled_out))


def both(x: np.ndarray, seq: str, **options) -> tuple[np.ndarray, np.ndarray]:
    return on_path("numpy", unroll, x, seq, **options), on_path("compiled", unroll, x, seq,
                                                                 **options)


@needs_numba
@settings(max_examples=120, deadline=None)
@given(kind=st.sampled_from(KINDS), seq=st.sampled_from(ALL_SEQUENCES),
       frames=st.integers(2, 80), curves=st.integers(1, 4), seed=st.integers(0, 2**32 - 1),
       degrees=st.booleans(), with_reference=st.booleans(),
       threshold=st.sampled_from([None, 0.5, 2.0]))
def test_unroll_paths_agree(kind, seq, frames, curves, seed, degrees, with_reference,
                            threshold):
    x = make_curves(kind, seq, frames, curves, seed, degrees)
    options = {"degrees": degrees}
    if with_reference:
        options["reference"] = x[0] + (40.0 if degrees else 0.7)
    if threshold is not None:
        options["jump_threshold"] = np.rad2deg(threshold) if degrees else threshold
    assert_same(*both(x, seq, **options))


@needs_numba
@settings(max_examples=60, deadline=None)
@given(kind=st.sampled_from(KINDS), seq=st.sampled_from(ALL_SEQUENCES),
       frames=st.integers(2, 60), curves=st.integers(1, 4), seed=st.integers(0, 2**32 - 1),
       degrees=st.booleans(), with_reference=st.booleans(),
       limits=st.sampled_from(["wide", "tight", "one-sided", "infeasible"]))
def test_bounds_paths_agree(kind, seq, frames, curves, seed, degrees, with_reference, limits):
    x = make_curves(kind, seq, frames, curves, seed, degrees)
    if kind == "huge":
        x = x % (360.0 if degrees else 2 * np.pi)  # bounds need angles within a few turns
    bounds = {
        "wide": [[-np.pi, np.pi]] * 3,
        "tight": [[-2.0, 1.0], [-1.0, 1.2], [0.0, 3.0]],
        "one-sided": [[None, 2.0], [-1.5, None], None],
        "infeasible": [[-0.2, 0.2], [0.1, 0.3], [-3.0, 3.0]],
    }[limits]
    if degrees:
        bounds = [None if pair is None else [None if v is None else np.rad2deg(v)
                                             for v in pair] for pair in bounds]
    options = {"degrees": degrees, "bounds": bounds}
    if with_reference:
        options["reference"] = x[0] + (40.0 if degrees else 0.7)
    assert_same(*both(x, seq, **options))


@needs_numba
@pytest.mark.parametrize("seq", ["xyz", "ZXZ", "YXZ"])
def test_many_curves_cross_many_blocks(seq):
    """Blocks are sized in bytes: with many curves a block is a few frames, carried often."""
    curves = 20_000
    assert block_frames(curves) < 10
    x = make_curves("smooth", seq, 25, curves, 7, False)
    x[10, ::97] = np.pi / 2 * np.array([1.0, 1.0, 1.0])  # some grid values: restarts
    assert_same(*both(x, seq))


@needs_numba
def test_long_curve_with_ties_restarts_the_same_way():
    """A long curve on a grid of pi/2 restarts at many ties, across block boundaries."""
    rng = np.random.default_rng(5)
    x = rng.integers(-3, 4, (3 * block_frames(1) + 17, 3)) * (np.pi / 2)
    x[:, 1] += 0.25  # off lock: every restart is a tie of the blocked path
    numpy_out, compiled_out = both(x, "xyz")
    assert_same(numpy_out, compiled_out)


@needs_numba
@pytest.mark.parametrize("seq", ["xyz", "zxz"])
def test_bounds_mixed_locked_and_free_curves(seq):
    """Curves with a locked frame go to the NumPy programme, the others are compiled."""
    x = make_curves("smooth", seq, 40, 6, 11, True)
    x[17, ::2, 1] = np.rad2deg(lock_values(seq)[0])
    x[0, 1, 1] = np.rad2deg(lock_values(seq)[1])  # a locked first frame stays compiled
    assert_same(*both(x, seq, degrees=True, bounds=[[-170, 170], [-200, 200], None]))


@needs_numba
@settings(max_examples=300, deadline=None)
@given(seq=st.sampled_from(ALL_SEQUENCES), degrees=st.booleans(),
       kind=st.sampled_from(["any", "lock", "grid", "huge"]), seed=st.integers(0, 2**32 - 1))
def test_closest_of_one_triplet_agrees(seq, degrees, kind, seed):
    """The compiled closest of the event loops is _equivalents.closest bit for bit."""
    from eulerfilter._equivalents import closest, working_units
    from eulerfilter._seq import parse_seq
    from eulerfilter._unroll.fast import decide
    from eulerfilter._unroll.locked import closest_one

    rng = np.random.default_rng(seed)
    angles, reference = rng.uniform(-7.0, 7.0, 3), rng.uniform(-7.0, 7.0, 3)
    if kind == "lock":
        angles[1] = rng.choice(lock_values(seq)) + rng.choice([0.0, 5e-10, -5e-10, 2 * np.pi])
    elif kind == "grid":
        angles, reference = (rng.integers(-6, 7, (2, 3)) * (np.pi / 2))
    elif kind == "huge":
        angles = angles + rng.uniform(-1e8, 1e8)
        reference = angles + rng.uniform(-1e3, 1e3, 3)
    if degrees:
        angles, reference = np.rad2deg(angles), np.rad2deg(reference)
        angles = np.clip(angles, -1e8, 1e8)
    period, tol = working_units(degrees, 1e-9)
    info = parse_seq(seq)
    expected = on_path("numpy", closest, angles, reference, info, period, tol)
    assert_same(expected, on_path("compiled", closest_one, angles, reference, info, period, tol))
    # The restarts' decision (branch and whole turns) too.
    numpy_second, numpy_turns = on_path("numpy", decide, angles[None], reference[None], info,
                                        period)
    second, turns = on_path("compiled", decide, angles[None], reference[None], info, period)
    assert np.array_equal(numpy_second, second)
    np.testing.assert_array_equal(numpy_turns, turns)


def test_switch_turns_the_compiled_path_off(monkeypatch):
    monkeypatch.setenv(_compiled.SWITCH, "1")
    assert _compiled.unroll_kernels() is None
    assert _compiled.bounds_kernels() is None
    monkeypatch.setenv(_compiled.SWITCH, "0")
    assert (_compiled.unroll_kernels() is not None) == HAVE_NUMBA


def test_without_numba_the_numpy_path_serves(monkeypatch):
    """A numba that does not import (or is absent) leaves the NumPy path, same results."""
    x = make_curves("locked", "xyz", 40, 3, 2, False)
    expected = on_path("numpy", unroll, x, "xyz", bounds=[[-3, 3]] * 3)
    monkeypatch.delenv(_compiled.SWITCH, raising=False)
    monkeypatch.setitem(_compiled._loaded, "numba", None)
    assert not _compiled.enabled() and _compiled.unroll_kernels() is None
    assert_same(expected, unroll(x, "xyz", bounds=[[-3, 3]] * 3))


def test_import_does_not_import_numba():
    code = ("import sys, numpy as np, eulerfilter, eulerfilter.cli; "
            "eulerfilter.unroll(np.zeros((4, 3)), 'xyz'); print('numba' in sys.modules)")
    env = {"EULERFILTER_NO_COMPILED": "1", "PATH": ""}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**env, "PYTHONPATH": ":".join(sys.path)}, check=True)
    assert run.stdout.strip() == "False"
    run = subprocess.run([sys.executable, "-c", "import sys, eulerfilter.cli; "
                          "print('numba' in sys.modules)"], capture_output=True, text=True,
                         env={"PYTHONPATH": ":".join(sys.path)}, check=True)
    assert run.stdout.strip() == "False"


def test_proper_and_tait_bryan_are_both_sampled():
    assert any(is_proper(s) for s in ALL_SEQUENCES) and not all(
        is_proper(s) for s in ALL_SEQUENCES)
