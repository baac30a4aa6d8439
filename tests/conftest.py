"""Shared fixtures: the 24 sequences, a seeded random generator and the real CMU files.

The sequence list comes from ``strategies.ALL_SEQS`` (built independently of the library);
``seq`` is module-scoped so that hypothesis tests may use it too.
"""

from __future__ import annotations

import importlib.util
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings
from strategies import ALL_SEQS, PROPER, TAIT_BRYAN

# The suite is deterministic: every run (and CI) tries the same examples, chosen from each
# test's name. HYPOTHESIS_PROFILE=explore draws new ones, to hunt for cases not yet seen.
# No deadline: a per-example time limit is a timed assertion, and fails on a loaded machine.
settings.register_profile("deterministic", derandomize=True, print_blob=True, deadline=None)
settings.register_profile("explore", derandomize=False, print_blob=True, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "deterministic"))


SEQS = ALL_SEQS
TAIT_BRYAN_SEQS = TAIT_BRYAN + [s.upper() for s in TAIT_BRYAN]
PROPER_SEQS = PROPER + [s.upper() for s in PROPER]


@pytest.fixture(scope="module", params=SEQS)
def seq(request) -> str:
    """Each of the 24 valid sequences (12 extrinsic, 12 intrinsic)."""
    return request.param


@pytest.fixture(scope="module", params=TAIT_BRYAN_SEQS)
def tait_bryan_seq(request) -> str:
    return request.param


@pytest.fixture(scope="module", params=PROPER_SEQS)
def proper_seq(request) -> str:
    return request.param


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator: every run draws the same numbers."""
    return np.random.default_rng(20240611)


# -- real motion capture ----------------------------------------------------------------------
# The committed excerpts (tests/data/bvh) always; the full files in ../shared/data/bvh when the
# developers' shared folder stands beside the project (a user's clone has none).
EXCERPT_DIR = Path(__file__).parent / "data" / "bvh"
SHARED_BVH_DIR = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh"
EXTENDED_MISSING = (f"extended run not done: {SHARED_BVH_DIR} is absent, so the real-file tests "
                    "ran on the excerpts in tests/data/bvh only")


def _excerpt_ranges() -> dict[str, tuple[int, int]]:
    spec = importlib.util.spec_from_file_location("make_excerpts",
                                                  EXCERPT_DIR.parent / "make_excerpts.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.EXCERPTS


EXCERPT_RANGES = _excerpt_ranges()
REAL_NAMES = sorted(EXCERPT_RANGES)


def shared_bvh_present() -> bool:
    return all((SHARED_BVH_DIR / name).is_file() for name in REAL_NAMES)


@dataclass(frozen=True)
class RealBVH:
    """One copy of the real CMU files: the committed excerpts or the full shared files.

    Frame numbers in the tests are the source files' (those of ``shared/data/bvh/README.md``);
    ``frame`` maps one to this copy's numbering, or None where this copy does not hold it.
    """

    kind: str
    folder: Path

    def path(self, name: str) -> Path:
        return self.folder / name

    def first_frame(self, name: str) -> int:
        return EXCERPT_RANGES[name][0] if self.kind == "excerpt" else 0

    def frame(self, name: str, source_frame: int) -> int | None:
        if self.kind == "full":
            return source_frame
        first, count = EXCERPT_RANGES[name]
        return source_frame - first if first <= source_frame < first + count else None

    def frames(self, name: str, source_frames) -> list[int]:
        """The source frames this copy holds, in its own numbering (empty: skip with a reason)."""
        held = [self.frame(name, f) for f in source_frames]
        held = [f for f in held if f is not None]
        if not held:
            pytest.skip(f"frames {list(source_frames)} of {name} lie outside the excerpt; "
                        "the extended run on the full file covers them")
        return held


@pytest.fixture(scope="session")
def shared_bvh_dir() -> Path:
    """The full CMU files; skips with one clear message where they are absent."""
    if not shared_bvh_present():
        pytest.skip(EXTENDED_MISSING)
    return SHARED_BVH_DIR


@pytest.fixture(scope="module", params=["excerpt", "full"])
def real_bvh(request) -> RealBVH:
    """The real files twice: the committed excerpts, then (extended run) the full files."""
    if request.param == "excerpt":
        return RealBVH("excerpt", EXCERPT_DIR)
    return RealBVH("full", request.getfixturevalue("shared_bvh_dir"))


def pytest_terminal_summary(terminalreporter):
    if "not slow" in (terminalreporter.config.getoption("markexpr") or ""):
        terminalreporter.write_line("the tests marked slow were left out (make test-fast): "
                                    "make test runs them all", yellow=True)
    if shared_bvh_present():
        terminalreporter.write_line(f"extended run: real-file tests also ran on {SHARED_BVH_DIR}")
    else:
        terminalreporter.write_line(EXTENDED_MISSING, yellow=True)
