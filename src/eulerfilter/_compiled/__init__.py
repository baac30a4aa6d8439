"""The optional compiled path (extra ``[fast]``: numba), chosen at call time.

The NumPy kernels are the reference and always present; where numba imports, some of their
loops run compiled instead, with the same arithmetic in the same order, so both paths make
the same decisions and give the same values. Nothing here imports numba until a kernel is
asked for (``import eulerfilter`` and ``eulerfilter --help`` stay fast), and setting the
environment variable ``EULERFILTER_NO_COMPILED`` to anything but ``""`` or ``"0"`` forces
the NumPy path (read at every call, so it can be switched in a running process).

- :func:`unroll_kernels`: the compiled loops of unroll (the blocked recurrence, its restarts,
  and the per-event pieces of locked runs: closest of one triplet, own steps and path,
  outputs from anchors), or None;
- :func:`bounds_kernels`: the compiled programme of ``unroll(bounds=)``, or None.

Still NumPy's on both paths: the event loop of the general path (which events, in what
order, the look-ahead's decisions), the real-jump classifier, and the bounds programme of
curves with a locked frame after the first (the lock continuum inside the box).
"""

from __future__ import annotations

import importlib
import os

#: The environment variable that turns the compiled path off.
SWITCH = "EULERFILTER_NO_COMPILED"

_loaded: dict[str, object] = {}


def enabled() -> bool:
    """Whether the compiled path may be used (numba importable and not switched off)."""
    if os.environ.get(SWITCH, "") not in ("", "0"):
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
