"""Shared fixtures: the 24 sequences and a seeded random generator.

The sequence list comes from ``strategies.ALL_SEQS`` (built independently of the library);
``seq`` is module-scoped so that hypothesis tests may use it too.
"""

from __future__ import annotations

import numpy as np
import pytest
from strategies import ALL_SEQS, PROPER, TAIT_BRYAN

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
