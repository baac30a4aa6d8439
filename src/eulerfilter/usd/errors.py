"""The one error class of :mod:`eulerfilter.usd`: a file or layer that cannot be repaired."""

from __future__ import annotations

from collections.abc import Callable


class UsdRepairError(ValueError):
    """A USD file that cannot be opened, or a rotation value that cannot be repaired.

    Parameters
    ----------
    message : str
        What is wrong, e.g. ``"time code 12: a sample is not finite"``.
    path : str, optional
        The file (or layer identifier), first in ``str(error)``.
    attribute : str, optional
        The attribute path, e.g. ``"/Root/Hips.xformOp:rotateZXY"``.

    Examples
    --------
    >>> err = UsdRepairError("time code 3: NaN", path="a.usda", attribute="/A.xformOp:rotateX")
    >>> str(err), err.reason
    ('a.usda: /A.xformOp:rotateX: time code 3: NaN', 'time code 3: NaN')
    """

    def __init__(self, message: str, *, path: str | None = None, attribute: str | None = None):
        self.reason = message
        self.path = path
        self.attribute = attribute
        where = ": ".join(part for part in (path, attribute) if part)
        super().__init__(f"{where}: {message}" if where else message)

    def __reduce__(self) -> tuple[Callable[..., Exception], tuple[object, ...]]:
        # Keyword-only arguments need an explicit recipe to cross a process pool.
        return (_rebuild, (self.reason, self.path, self.attribute))


def _rebuild(message: str, path: str | None, attribute: str | None) -> UsdRepairError:
    return UsdRepairError(message, path=path, attribute=attribute)
