"""The one error class of :mod:`eulerfilter.bvh`: a malformed file, with its name and line."""

from __future__ import annotations

from collections.abc import Callable


class BvhError(ValueError):
    """A BVH file that cannot be read, or a skeleton that cannot be written.

    Parameters
    ----------
    message : str
        What is wrong, e.g. ``"expected 96 values in frame 3, got 95"``.
    path : str, optional
        The file (or ``"<string>"`` for text), included in ``str(error)``.
    line : int, optional
        1-based line number of the problem, included in ``str(error)``.

    Examples
    --------
    >>> err = BvhError("unknown channel 'Wrotation'", path="walk.bvh", line=5)
    >>> str(err), err.line, err.reason
    ("walk.bvh:5: unknown channel 'Wrotation'", 5, "unknown channel 'Wrotation'")
    """

    def __init__(self, message: str, *, path: str | None = None, line: int | None = None):
        self.reason = message
        self.path = path
        self.line = line
        where = ":".join(str(part) for part in (path, line) if part is not None)
        super().__init__(f"{where}: {message}" if where else message)

    def __reduce__(self) -> tuple[Callable[..., Exception], tuple[object, ...]]:
        # Keyword-only arguments need an explicit recipe to cross a process pool.
        return (_rebuild, (self.reason, self.path, self.line))


def _rebuild(message: str, path: str | None, line: int | None) -> BvhError:
    return BvhError(message, path=path, line=line)
