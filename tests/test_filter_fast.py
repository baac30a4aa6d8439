"""EulerFilter's common one-rotation step equals its general path bit for bit, errors too.

The filter takes one scalar function for its most common call (one plain quaternion, no
bounds, no jump threshold, after the first frame, off lock); anything that function does not
take, it hands to the general path. Here a filter with that function and a twin without it
(``_fast = None``: the general path only) are fed the same streams: every output is the same
double (sign of zero included), every bad sample the same error word for word, after which
both streams go on alike.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import eulerfilter as ef

KINDS = ["array", "list", "tuple"]


def twins(seq: str, **options) -> tuple[ef.EulerFilter, ef.EulerFilter]:
    """A filter and its twin that takes the general path only."""
    fast, general = ef.EulerFilter(seq, **options), ef.EulerFilter(seq, **options)
    assert fast._fast is not None
    general._fast = None
    return fast, general


def as_kind(quat: np.ndarray, kind: str):
    """One quaternion as the caller hands it over."""
    if kind == "array":
        return quat.copy()
    values = [float(v) for v in quat]
    return values if kind == "list" else tuple(values)


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal doubles, signed zeros and all."""
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def stream(seq: str, seed: int, count: int, step: float, lock_gap: float | None,
           scale: float) -> np.ndarray:
    """Quaternions of a random walk (random signs and norm), every third frame near lock."""
    rng = np.random.default_rng(seed)
    rotvec = np.cumsum(rng.normal(0.0, step, (count, 3)), axis=0)
    quat = Rotation.from_rotvec(rotvec).as_quat()
    if lock_gap is not None:
        angles = rng.uniform(-np.pi, np.pi, (len(quat[::3]), 3))
        proper = seq[0].lower() == seq[2].lower()
        locks = [0.0, np.pi] if proper else [-np.pi / 2, np.pi / 2]
        angles[:, 1] = rng.choice(locks, len(angles)) + rng.choice([-1.0, 1.0],
                                                                     len(angles)) * lock_gap
        quat[::3] = ef.euler_to_quat(angles, seq)
    return quat * rng.choice([-1.0, 1.0], (count, 1)) * scale


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), step=st.sampled_from([0.05, 0.5, 2.0]),
       lock_gap=st.sampled_from([None, 0.0, 1e-15, 1e-10, 1e-9, 1e-8, 1e-6]),
       scale=st.sampled_from([1.0, 1e-3, 7.5, 1e-75, 1e75]), degrees=st.booleans(),
       scalar_first=st.booleans(), kind=st.sampled_from(KINDS),
       turns=st.integers(-3, 3), lock_tol=st.sampled_from([1e-9, 0.0, 1e-6]))
def test_common_step_equals_the_general_path(seq, seed, step, lock_gap, scale, degrees,
                                             scalar_first, kind, turns, lock_tol):
    quat = stream(seq, seed, 30, step, lock_gap, scale)
    if scalar_first:
        quat = np.roll(quat, 1, axis=1)
    period = 360.0 if degrees else 2.0 * np.pi
    rng = np.random.default_rng(seed + 1)
    reference = rng.uniform(-0.5, 0.5, 3) * period + turns * period  # outputs with turns
    fast, general = twins(seq, degrees=degrees, scalar_first=scalar_first,
                          reference=reference, lock_tol=lock_tol)
    for q in quat:
        got, expected = fast.update(as_kind(q, kind)), general.update(as_kind(q, kind))
        assert same_bits(got, expected)
    assert same_bits(fast.state, general.state) and fast.frames == general.frames
    assert fast._input == general._input


def test_huge_angles_take_the_general_path_alike(seq):
    # Outputs near MAX_ANGLE (many turns from the canonical triplet): folded as the kernel.
    fast, general = twins(seq, reference=[1e8 - 1.0, 0.0, -1e8 + 1.0])
    for q in stream(seq, 3, 40, 0.5, None, 1.0):
        assert same_bits(fast.update(q), general.update(q))


BAD = [
    [np.nan, 0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0, np.inf],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0, 1.0, 0.0],
    np.array([0.0, 0.0, 0.0, 1.0], dtype=np.float32),
    np.array([0, 0, 0, 1]),
    np.array([[0.0, 0.0, 0.0, 1.0]]),
    np.array([0.0, 0.0, np.nan, 1.0]),
    (0.0, 0.0, 0.0, "1"),
    [0.0, 0.0, 0.0, True],
    [0, 0, 0, 1],
    [np.float64(0.0), 0.0, 0.0, 1.0],
    "wxyz",
    None,
    np.zeros(4),
    [1e-200, 0.0, 0.0, 1e-200],
    [1e200, 0.0, 0.0, 1e200],
]


@pytest.mark.parametrize("sample", BAD, ids=[f"bad-{n}" for n in range(len(BAD))])
@pytest.mark.parametrize("seq", ["xyz", "ZXY", "zxz"])
def test_every_other_input_is_the_general_path_word_for_word(seq, sample):
    fast, general = twins(seq)
    quat = stream(seq, 7, 10, 0.3, None, 1.0)
    for q in quat[:5]:
        assert same_bits(fast.update(q), general.update(q))
    outcomes = []
    for f in (fast, general):
        try:
            outcomes.append(("ok", f.update(sample).tobytes()))
        except (ValueError, TypeError) as exc:
            outcomes.append((type(exc), str(exc)))
    assert outcomes[0] == outcomes[1]
    for q in quat[5:]:
        assert same_bits(fast.update(q), general.update(q))
    assert fast.frames == general.frames


def test_bounds_and_threshold_keep_the_general_path():
    assert ef.EulerFilter("xyz", bounds=[[-4.0, 4.0], None, None])._fast is None
    assert ef.EulerFilter("xyz", jump_threshold=0.5)._fast is None


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), step=st.sampled_from([0.05, 0.5, 2.0]),
       lock_gap=st.sampled_from([None, 0.0, 1e-12, 1e-9, 1e-8]),
       scale=st.sampled_from([1.0, 1e-3, 1e-75, 1e75]), degrees=st.booleans(),
       scalar_first=st.booleans(), turns=st.integers(-3, 3))
def test_bones_step_equals_the_general_path(seq, seed, step, lock_gap, scale, degrees,
                                            scalar_first, turns):
    # Compiled where the compiled path is on; on the NumPy path both twins take the same one.
    quat = np.stack([stream(seq, seed + bone, 12, step, lock_gap, scale) for bone in range(5)],
                    axis=1)
    if scalar_first:
        quat = np.roll(quat, 1, axis=-1)
    period = 360.0 if degrees else 2.0 * np.pi
    rng = np.random.default_rng(seed)
    reference = rng.uniform(-0.5, 0.5, (5, 3)) * period + turns * period
    fast, general = twins(seq, degrees=degrees, scalar_first=scalar_first,
                          reference=reference)
    for frame in quat:
        assert same_bits(fast.update(frame), general.update(frame))
        assert same_bits(fast._input, general._input)
    assert same_bits(fast.state, general.state) and fast.frames == general.frames


BAD_BONES = [
    (1, [np.nan, 0.0, 0.0, 1.0]),
    (2, [0.0, 0.0, 0.0, 0.0]),
    (0, [0.0, np.inf, 0.0, 1.0]),
    (1, [1e-200, 0.0, 0.0, 1e-200]),
]


@pytest.mark.parametrize(("bone", "bad"), BAD_BONES, ids=[f"bad-{n}" for n in range(4)])
def test_bones_bad_input_is_the_general_path_word_for_word(bone, bad):
    quat = np.stack([stream("ZXY", b, 6, 0.3, None, 1.0) for b in range(3)], axis=1)
    fast, general = twins("ZXY")
    for frame in quat[:3]:
        assert same_bits(fast.update(frame), general.update(frame))
    sample = quat[3].copy()
    sample[bone] = bad
    outcomes = []
    for f in (fast, general):
        try:
            outcomes.append(("ok", f.update(sample).tobytes()))
        except ValueError as exc:
            outcomes.append((type(exc), str(exc)))
    assert outcomes[0] == outcomes[1]
    for frame in [quat[3][:2], quat[3].astype(np.float32), quat[3][:, ::-1].copy(),
                  np.asfortranarray(np.stack([quat[3]] * 2, axis=1))[:, 0]]:
        outcomes = []
        for f in (fast, general):
            try:
                outcomes.append(("ok", f.update(frame).tobytes()))
            except ValueError as exc:
                outcomes.append((type(exc), str(exc)))
        assert outcomes[0] == outcomes[1]
    for frame in quat[4:]:
        assert same_bits(fast.update(frame), general.update(frame))


def test_bones_step_is_taken_where_the_compiled_path_is_on():
    from eulerfilter import _compiled

    f = ef.EulerFilter("xyz")
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (3, 1))
    f.update(quat)
    with _compiled.worth(0.0):  # a short stream: forced on, or loaded already
        expected = _compiled.filter_kernels() is not None
    assert (f._bones_step(quat) is not None) == expected


def test_a_long_stream_loads_the_compiled_bones_step(monkeypatch):
    pytest.importorskip("numba")
    from eulerfilter import _compiled

    monkeypatch.setenv(_compiled.SWITCH, "")
    f = ef.EulerFilter("xyz")
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (50, 1))
    f.update(quat)
    f._frames = 100_000  # 5 million bone-frames: some 10 s of NumPy steps
    assert f._bones_step(quat) is not None


def angle_values(period: float):
    """Angles around the places where near_step must decline: turns, half turns, locks, 1e8."""
    return st.one_of(
        st.floats(-period, period),
        st.sampled_from([0.0, -0.0, 0.25 * period, -0.25 * period, 0.5 * period,
                         -0.5 * period, 1e8, -1e8, 1e8 - 0.3 * period]),
        st.tuples(st.integers(-5, 5), st.floats(-0.5, 0.5),
                  st.sampled_from([0.0, 1e-15, 1e-9, 1e-7, 0.49, 0.5, 0.51])).map(
            lambda t: (t[0] + t[1] * t[2]) * period + t[2] * period),
    )


@settings(max_examples=60, deadline=None)
@given(data=st.data(), degrees=st.booleans(), lock_tol=st.sampled_from([1e-9, 0.0, 1e-4]))
def test_near_step_is_closest_angles_or_declines(seq, data, degrees, lock_tol):
    from eulerfilter import _scalar
    from eulerfilter._seq import parse_seq

    period = 360.0 if degrees else 2.0 * np.pi
    values = [data.draw(angle_values(period)) for _ in range(6)]
    info = parse_seq(seq)
    plan = _scalar.step_plan(info, degrees, lock_tol, False)
    got = _scalar.near_step(*values, plan)
    if got is not None:
        expected = _scalar.closest_angles(*values, info, degrees, lock_tol)
        assert expected is not None
        assert np.array(got).tobytes() == np.array(expected).tobytes()


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), degrees=st.booleans(), turns=st.integers(-3, 3))
def test_update_euler_is_a_loop_of_closest_euler(seq, seed, degrees, turns):
    quat = stream(seq, seed, 20, 0.5, 1e-9, 1.0)
    angles = ef.quat_to_euler(quat, seq, degrees=degrees)
    period = 360.0 if degrees else 2.0 * np.pi
    angles[::4] += turns * period
    f = ef.EulerFilter(seq, degrees=degrees)
    previous = f.update_euler(angles[0])
    for x in angles[1:]:
        got = f.update_euler(x)
        assert same_bits(got, ef.closest_euler(x, seq, reference=previous, degrees=degrees))
        previous = got


@settings(max_examples=40, deadline=None)
@given(data=st.data(), degrees=st.booleans(), lock_tol=st.sampled_from([1e-9, 0.0, 1e-4]),
       rows=st.integers(1, 6))
def test_near_rows_is_closest_or_declines(seq, data, degrees, lock_tol, rows):
    from eulerfilter import _step
    from eulerfilter._equivalents import closest
    from eulerfilter._seq import parse_seq

    period = 360.0 if degrees else 2.0 * np.pi
    values = np.array([[data.draw(angle_values(period)) for _ in range(6)]
                       for _ in range(rows)])
    x, reference = values[:, :3].copy(), values[:, 3:].copy()
    if data.draw(st.booleans()):  # a stream: canonical rows, a step from the last output
        x = ef.quat_to_euler(ef.euler_to_quat(np.sin(x) * period, seq, degrees=degrees), seq,
                             degrees=degrees)
        step = data.draw(st.sampled_from([1e-3, 0.01, 0.05, 0.2]))
        turns = data.draw(st.integers(-3, 3))
        reference = x + (np.sin(reference) * step + turns) * period
    rule = _step.StepRule(parse_seq(seq), degrees, lock_tol, None)
    got = _step.near_rows(x, reference, rule)
    if got is not None:
        assert same_bits(got, closest(x, reference, rule.seq, rule.period, rule.tol))
