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


def median_time(function, repeats: int) -> float:
    """Median wall time of ``repeats`` calls of ``function()`` after one warm-up call, in s.

    The median (not the best) because the machines these run on are shared: one slow
    repeat must not decide a ratio, and neither must one lucky one.
    """
    function()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)
