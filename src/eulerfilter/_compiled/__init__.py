"""The optional compiled path (extra ``[fast]``: numba), chosen at call time.

The NumPy kernels are the reference and always present; where numba imports, some of their
loops run compiled instead, with the same arithmetic in the same order, so both paths make
the same decisions and give the same values. Nothing here imports numba until a kernel is
asked for (``import eulerfilter`` and ``eulerfilter --help`` stay fast), and setting the
environment variable ``EULERFILTER_NO_COMPILED`` to anything but ``""`` or ``"0"`` forces
the NumPy path (read at every call, so it can be switched in a running process); ``"0"``
forces the compiled one.

Unset, the compiled path is taken once its kernels are loaded in the process, and before
that only for a call whose NumPy time is estimated above what loading them costs (numba's
import and the cached kernels: about a second). A command line run on one small file would
otherwise start a second later to save milliseconds. :func:`worth` sets the estimate.

- :func:`unroll_kernels`: the compiled loops of unroll (the blocked recurrence, its restarts,
  the per-event pieces of locked runs, and a whole curve with locked runs or real jumps in
  one call), or None;
- :func:`bounds_kernels`: the compiled programme of ``unroll(bounds=)``, or None;
- :func:`filter_kernels`: the per-frame step over bones (``EulerFilter``, the event frames
  of ``unroll(causal=True)``), or None.

Still NumPy's on both paths: the real-jump classifier (its decisions are passed to the
compiled event loop per frame), and the bounds programme of curves with a locked frame after
the first (the lock continuum inside the box).
"""

from __future__ import annotations

import contextlib
import contextvars
import importlib
import os
from collections.abc import Iterator

#: The environment variable that turns the compiled path off.
SWITCH = "EULERFILTER_NO_COMPILED"

#: Seconds of NumPy work a call must be estimated at before it loads the compiled kernels.
LOAD_SECONDS = 1.0

_loaded: dict[str, object] = {}
_estimate: contextvars.ContextVar[float | None] = contextvars.ContextVar(
    "eulerfilter_compiled_estimate", default=None)


@contextlib.contextmanager
def worth(seconds: float) -> Iterator[None]:
    """Within the block, calls count as ``seconds`` of NumPy work (see the module docstring).

    Nested blocks keep the larger estimate: a caller that knows its whole job is large (a
    batch of files) may say so around many small calls.
    """
    outer = _estimate.get()
    token = _estimate.set(seconds if outer is None else max(outer, seconds))
    try:
        yield
    finally:
        _estimate.reset(token)


def enabled() -> bool:
    """Whether the compiled path may be used (numba importable and not switched off)."""
    setting = os.environ.get(SWITCH, "")
    if setting not in ("", "0"):
        return False
    if setting == "" and not any(_loaded.get(name) for name in ("._unroll_loops",
                                                                 "._bounds_loops",
                                                                 "._filter_loops")):
        estimate = _estimate.get()
        if estimate is not None and estimate < LOAD_SECONDS:
            return False
    return _module("numba") is not None


def _module(name: str):
    """Import ``name`` once (relative names from this package); None if it cannot be.

    An optional accelerator must never break the library: a numba that does not import, or
    whose cache cannot be placed (numba raises RuntimeError then), leaves the NumPy path.
    """
    if name not in _loaded:
        try:
            _loaded[name] = importlib.import_module(name, __name__)
        except (ImportError, RuntimeError):
            _loaded[name] = None
    return _loaded[name]


def unroll_kernels():
    """Return the compiled unroll loops (:mod:`._unroll_loops`), or None for NumPy."""
    return _module("._unroll_loops") if enabled() else None


def bounds_kernels():
    """Return the compiled bounds programme (:mod:`._bounds_loops`), or None for NumPy."""
    return _module("._bounds_loops") if enabled() else None


def filter_kernels():
    """Return the compiled per-frame step over bones (:mod:`._filter_loops`), or None."""
    return _module("._filter_loops") if enabled() else None
