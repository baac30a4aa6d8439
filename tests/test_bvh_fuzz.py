"""The BVH fuzz target (fuzz/fuzz_bvh.py), bounded for the suite, and the same invariants as a
hypothesis property over mutated real excerpts (tests/data/bvh).

Invariants (fuzz_bvh.check_one): only BvhError, naming the file and a line, ever leaves the
reader or the repair; whatever parses keeps its bytes outside the changed rotation values,
keeps every rotation to 1e-6 degrees, and is its own repair byte for byte.
"""

from __future__ import annotations

import importlib.util
import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

FUZZ = Path(__file__).resolve().parents[1] / "fuzz" / "fuzz_bvh.py"


def _load():
    spec = importlib.util.spec_from_file_location("fuzz_bvh", FUZZ)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


fuzz_bvh = _load()
SEEDS = fuzz_bvh.synthetic_seeds() + fuzz_bvh.excerpt_seeds()


@pytest.mark.slow
def test_bounded_fuzz_run_finds_no_failure_and_reaches_every_outcome():
    # A fixed number of inputs (a few seconds; the same inputs on every machine);
    # `python fuzz/fuzz_bvh.py --seconds N` runs it longer.
    counts = fuzz_bvh.run(seconds=120.0, seed=20240611, max_inputs=150)
    assert counts["refused"] > 0 and counts["repaired"] > 0 and counts["clean"] > 0
    assert sum(counts.values()) == 150 + len(SEEDS)


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(SEEDS)))
def test_every_seed_is_a_valid_file_that_repairs_to_a_fixed_point(index):
    assert fuzz_bvh.check_one(SEEDS[index]) in {"clean", "repaired"}


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, len(SEEDS) - 1), st.randoms(use_true_random=False))
def test_mutated_real_files_only_raise_bvh_error_and_repair_idempotently(index, rnd):
    rng = random.Random(rnd.getrandbits(64))
    fuzz_bvh.check_one(fuzz_bvh.mutate(SEEDS[index], rng))


@pytest.mark.parametrize(
    "data",
    [b"", b"\x00" * 64, bytes(range(256)), b"MOTION\nFrames: 0\nFrame Time: 1\n",
     "HIERARCHY\nROOT \u00c9paule\n{\n".encode("latin-1")],
)
def test_degenerate_inputs_are_refused_cleanly(data):
    assert fuzz_bvh.check_one(data) == "refused"


def test_the_checker_catches_a_broken_invariant(monkeypatch):
    """The invariants can fail: a repair whose output is not its own repair is reported."""
    import eulerfilter.bvh

    real = eulerfilter.bvh.repair
    calls = []

    def forgetful(motion, **kwargs):
        calls.append(motion)
        # Every second call (the re-repair) sees the original input again.
        return real(calls[0] if len(calls) % 2 == 0 else motion, **kwargs)

    monkeypatch.setattr(fuzz_bvh, "repair", forgetful)
    with pytest.raises(fuzz_bvh.Failure):
        fuzz_bvh.check_one(SEEDS[0])
