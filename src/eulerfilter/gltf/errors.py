"""The one error class of :mod:`eulerfilter.gltf`: a file that cannot be read or repaired."""

from __future__ import annotations

from collections.abc import Callable


class GltfError(ValueError):
    """A glTF file that cannot be read, or a rotation that cannot be repaired where it lives.

    Parameters
    ----------
    message : str
        What is wrong, e.g. ``"key 12 is a zero quaternion"``.
    path : str, optional
        The file, first in ``str(error)``.
    where : str, optional
        The JSON pointer of the object concerned, e.g. ``"/accessors/3"``.

    Examples
    --------
    >>> error = GltfError("key 2 is a zero quaternion", path="a.glb", where="/accessors/3")
    >>> str(error), error.reason
    ('a.glb: /accessors/3: key 2 is a zero quaternion', 'key 2 is a zero quaternion')
    """

    def __init__(self, message: str, *, path: str | None = None,
                 where: str | None = None) -> None:
        self.reason = message
        self.path = path
        self.where = where
        prefix = ": ".join(part for part in (path, where) if part)
        super().__init__(f"{prefix}: {message}" if prefix else message)

    def __reduce__(self) -> tuple[Callable[..., GltfError], tuple[str, str | None, str | None]]:
        # Keyword-only arguments need an explicit recipe to cross a process pool.
        return (_rebuild, (self.reason, self.path, self.where))


def _rebuild(message: str, path: str | None, where: str | None) -> GltfError:
    return GltfError(message, path=path, where=where)
