"""eulerfilter.dask.unroll (issue 22, item 3): one long take in chunks equals the in-memory unroll.

Takes: smooth spins wrapped as a converter writes them, random rotations (every step a
candidate for a flip), takes with exactly locked runs and exact ties (chunks unrolled again
in order), several curves at once, and chunk boundaries that fall at lock (moved).
"""

from __future__ import annotations

import re

import dask
import dask.array as da
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import ALL_SEQS, is_proper

import eulerfilter
import eulerfilter.dask as efd


def wrap(x, period=2 * np.pi):
    return (x + 0.5 * period) % period - 0.5 * period


def take(seq: str, seed: int, frames: int, kind: str, curves: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == "random":
        x = rng.uniform(-np.pi, np.pi, (frames, curves, 3))
    else:
        steps = rng.normal(0, 0.2, (frames, curves, 3)) + rng.uniform(-0.3, 0.3, (1, curves, 3))
        x = np.cumsum(steps, axis=0)
    lock = 0.0 if is_proper(seq) else 0.5 * np.pi
    if kind == "locked":  # runs of exactly locked frames, a few frames long
        for start in rng.choice(frames - 5, size=max(frames // 40, 1), replace=False):
            x[start : start + rng.integers(1, 5), :, 1] = lock
    if kind == "ties":  # a pi grid: half turns and equal branches everywhere
        x = np.pi / 4 * rng.integers(-8, 9, (frames, curves, 3))
    return wrap(x)


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
       kind=st.sampled_from(["smooth", "random", "locked", "ties"]),
       chunk=st.integers(7, 90), curves=st.integers(1, 3))
def test_chunked_unroll_equals_the_in_memory_one(seq, seed, kind, chunk, curves):
    x = take(seq, seed, 200, kind, curves)
    expected = eulerfilter.unroll(x, seq)
    with dask.config.set(scheduler="threads"):
        got = efd.unroll(da.from_array(x, chunks=(chunk, 1, 3)), seq).compute()
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * (1 + np.abs(expected).max()))


def test_a_reference_degrees_and_another_time_axis():
    x = np.rad2deg(take("ZXY", 3, 500, "smooth", 2)).transpose(1, 0, 2)  # (curves, time, 3)
    reference = [[400.0, 10.0, -300.0], [0.0, 0.0, 0.0]]
    expected = eulerfilter.unroll(x, "ZXY", axis=1, degrees=True,
                                  reference=np.array(reference)[:, None, :][:, 0])
    got = efd.unroll(da.from_array(x, chunks=(1, 64, 3)), "ZXY", axis=1, degrees=True,
                     reference=np.array(reference)[:, None, :][:, 0]).compute()
    np.testing.assert_allclose(got, expected, atol=1e-9)


def test_a_boundary_at_lock_moves_to_a_frame_away_from_it():
    x = take("xyz", 5, 400, "smooth")
    x[95:106, 0, 1] = np.pi / 2  # a locked run across the boundary at 100
    array = da.from_array(x, chunks=(100, 1, 3))
    sizes = efd._cuts(da.moveaxis(array, 0, 0), False, 2 * np.pi)
    edges = np.cumsum(sizes)[:-1]
    assert 100 not in edges and len(edges) == 3
    assert (np.abs(np.abs(x[edges, 0, 1]) - np.pi / 2) > efd.CUT_CLEARANCE).all()
    np.testing.assert_allclose(efd.unroll(array, "xyz").compute(), eulerfilter.unroll(x, "xyz"),
                               atol=1e-12)


def test_chunks_without_lock_or_ties_are_stitched_not_unrolled_again(monkeypatch):
    x = take("zyx", 11, 400, "smooth")
    calls = []
    real = efd._unroll_in_memory

    def counting(block, **kwargs):
        calls.append(kwargs.get("reference") is not None)
        return real(block, **kwargs)

    monkeypatch.setattr(efd, "_unroll_in_memory", counting)
    array = da.from_array(x, chunks=(50, 1, 3))
    chunks = len(efd._cuts(array, False, 2 * np.pi))
    with dask.config.set(scheduler="sync"):
        efd.unroll(array, "zyx").compute()
    assert chunks >= 6  # the boundaries moved, but few joined
    assert len(calls) == chunks and not any(calls)  # each chunk once, none from a reference


@pytest.mark.slow
def test_on_a_local_cluster_with_two_workers():
    distributed = pytest.importorskip("distributed")
    x = take("XYZ", 2, 2000, "smooth", 3)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster):
        got = efd.unroll(da.from_array(x, chunks=(300, 3, 3)), "XYZ").compute()
    np.testing.assert_allclose(got, eulerfilter.unroll(x, "XYZ"), atol=1e-11)


@pytest.mark.parametrize(("args", "message"), [
    ((np.zeros((10, 2)), "xyz"), "shape"),
    ((np.zeros((10, 3)), "xyq"), "seq"),
    ((np.zeros((10, 3)), "xyz", 1), "last axis"),
])
def test_bad_input_is_named(args, message):
    array, seq, *axis = args
    with pytest.raises(ValueError, match=message):
        efd.unroll(da.from_array(array), seq, **({"axis": axis[0]} if axis else {}))


def test_a_bad_value_names_its_chunk():
    x = np.zeros((40, 3))
    x[25, 1] = np.nan
    with pytest.raises(ValueError, match=r"NaN or inf at index") as caught:
        efd.unroll(da.from_array(x, chunks=(10, 3)), "xyz").compute()
    index, start = map(int, re.search(r"at index (\d+) .*starts at frame (\d+)",
                                      str(caught.value)).groups())
    assert start + index == 25 and start > 0  # the frame of the take, in a later chunk
