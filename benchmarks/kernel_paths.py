"""Run a benchmark row on each kernel path: NumPy alone, and compiled (extra ``[fast]``).

The compiled path is chosen per call by the environment variable ``EULERFILTER_NO_COMPILED``
(see ``eulerfilter._compiled``), so both are timed in the same process, side by side.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import statistics
import time

SWITCH = "EULERFILTER_NO_COMPILED"
HAVE_NUMBA = importlib.util.find_spec("numba") is not None
#: The paths timed here: ("numpy", ...) always, ("fast", ...) where numba is installed.
PATHS = ["numpy", "fast"] if HAVE_NUMBA else ["numpy"]


@contextlib.contextmanager
def kernel_path(path: str):
    """Use the NumPy kernels (``"numpy"``) or the compiled ones (``"fast"``) inside."""
    before = os.environ.get(SWITCH)
    os.environ[SWITCH] = "1" if path == "numpy" else "0"
    try:
        yield
    finally:
        if before is None:
            del os.environ[SWITCH]
        else:
            os.environ[SWITCH] = before


def median_ratio(function, peer, repeats: int) -> float:
    """Median over ``repeats`` of ``function()``'s time over ``peer()``'s, timed in turns.

    Each repeat times the two back to back (after one warm-up call of each), so a change of
    the machine's load between repeats moves both: on a shared machine the ratio of one run
    is steadier than two medians taken at different moments.
    """
    function()
    peer()
    ratios = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        middle = time.perf_counter()
        peer()
        ratios.append((middle - start) / (time.perf_counter() - middle))
    return statistics.median(ratios)
