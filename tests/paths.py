"""The two kernel paths of unroll and the bounds programme: NumPy, and compiled (numba).

``both_paths`` is a fixture that runs a test once per path: ``"numpy"`` sets
``EULERFILTER_NO_COMPILED=1`` (the reference path, always present), ``"compiled"`` clears it
and is skipped where numba is not installed. A test module opts in with
``pytestmark = pytest.mark.usefixtures("both_paths")`` after ``from paths import both_paths``.
"""

from __future__ import annotations

import importlib.util
import os

import pytest

from eulerfilter._compiled import SWITCH

HAVE_NUMBA = importlib.util.find_spec("numba") is not None
PATHS = ["numpy", pytest.param("compiled", marks=pytest.mark.skipif(
    not HAVE_NUMBA, reason="numba is not installed (pip install 'eulerfilter[fast]')"))]


@pytest.fixture(scope="module", params=PATHS)
def both_paths(request):
    """Run the tests of a module once on the NumPy path and once on the compiled one.

    Module-scoped (hypothesis tests may use it): the variable is set for the module's tests
    of one path and restored after them.
    """
    before = os.environ.get(SWITCH)
    os.environ[SWITCH] = "1" if request.param == "numpy" else "0"
    yield request.param
    if before is None:
        del os.environ[SWITCH]
    else:
        os.environ[SWITCH] = before


def on_path(path: str, function, *args, **kwargs):
    """Call ``function`` with the kernel path ``path`` ("numpy" or "compiled") in force."""
    with pytest.MonkeyPatch.context() as patch:
        if path == "numpy":
            patch.setenv(SWITCH, "1")
        else:
            patch.delenv(SWITCH, raising=False)
        return function(*args, **kwargs)
