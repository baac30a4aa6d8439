"""Atomic file output: a temporary file beside the destination, renamed over it on success.

Every writer in eulerfilter (BVH, tables, plots) goes through :func:`atomic_output`, so a reader
never sees a half-written file and a failure leaves the destination as it was.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def _new_file_mode(target: Path) -> int:
    """Return the mode ``open(target, "w")`` would give: the old file's, else per umask."""
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "w", **kwargs):
    """Open a temporary file beside ``path``; on success move it onto ``path`` with os.replace.

    If the block raises, the temporary file is removed and ``path`` is left untouched, so a
    reader never sees a partial file.

    Examples
    --------
    >>> import os, tempfile
    >>> from eulerfilter._atomic import atomic_output
    >>> path = os.path.join(tempfile.mkdtemp(), "a.txt")
    >>> with atomic_output(path) as f:
    ...     _ = f.write("done")
    >>> Path(path).read_text()
    'done'
    """
    target = Path(path)
    try:
        fd, temp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:  # report the file the user named, not the temporary one
        raise OSError(exc.errno, exc.strerror, str(target)) from None
    try:
        os.chmod(temp, _new_file_mode(target))  # mkstemp makes 0600; give what open() would
        encoding = None if "b" in mode else kwargs.pop("encoding", "utf-8")
        with os.fdopen(fd, mode, encoding=encoding, **kwargs) as file:
            yield file
            file.flush()
            os.fsync(file.fileno())  # the data is on disk before the name points to it
        os.replace(temp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temp)
        raise
