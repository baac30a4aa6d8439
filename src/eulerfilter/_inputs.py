"""Reading input files safely: regular files only, of a bounded size, read interruptibly.

Every reader of eulerfilter (BVH, limits files, CSV and NPY tables, USD layers) opens its input
through :func:`open_regular` or :func:`read_regular`, so that

- a FIFO, a device (``/dev/zero``), a socket or a folder is refused before anything is read,
  and opening it never blocks (the file is opened with ``O_NONBLOCK``, which makes no
  difference to a regular file);
- a file larger than what its kind may hold is refused from its size, before it is read;
- the bytes are read in chunks, so a signal (Ctrl-C, SIGTERM) is handled between two of them.
"""

from __future__ import annotations

import errno
import os
import stat
from typing import BinaryIO

#: Bytes a motion file (BVH, CSV, NPY) may hold: 1 GiB.
MAX_MOTION_BYTES = 1 << 30
#: Bytes a limits file may hold: 16 MiB (50,000 globs take about 2 MiB).
MAX_LIMITS_BYTES = 16 << 20
_CHUNK = 1 << 20


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def not_regular(path: str | os.PathLike[str], mode: int) -> OSError:
    """Return the error for an input that is not a regular file (its kind named).

    Examples
    --------
    >>> import stat
    >>> str(not_regular("pipe.bvh", stat.S_IFIFO))
    "[Errno 22] a FIFO (named pipe), not a regular file: 'pipe.bvh'"
    """
    kind = _kind(mode)
    code = errno.EISDIR if stat.S_ISDIR(mode) else errno.EINVAL
    what = kind if kind == "not a regular file" else f"{kind}, not a regular file"
    return OSError(code, what, os.fspath(path))


def check_regular(path: str | os.PathLike[str], limit: int | None = None) -> os.stat_result:
    """Raise OSError unless ``path`` is a regular file (of at most ``limit`` bytes).

    Examples
    --------
    >>> check_regular("/dev/null")
    Traceback (most recent call last):
    ...
    OSError: [Errno 22] a device, not a regular file: '/dev/null'
    """
    status = os.stat(path)
    if not stat.S_ISREG(status.st_mode):
        raise not_regular(path, status.st_mode)
    _check_size(path, status.st_size, limit)
    return status


def _check_size(path: str | os.PathLike[str], size: int, limit: int | None) -> None:
    if limit is not None and size > limit:
        raise OSError(errno.EFBIG, f"too large ({size:,} bytes; at most {limit:,} are read)",
                      os.fspath(path))


def open_regular(path: str | os.PathLike[str], limit: int | None = None) -> BinaryIO:
    """Open a regular file for reading in binary mode, never blocking on a FIFO.

    Raises
    ------
    OSError
        The file cannot be opened, is not a regular file, or holds more than ``limit``
        bytes.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile() as file, open_regular(file.name) as handle:
    ...     handle.read()
    b''
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    fd = os.open(path, flags)
    try:
        status = os.fstat(fd)
        if not stat.S_ISREG(status.st_mode):
            raise not_regular(path, status.st_mode)
        _check_size(path, status.st_size, limit)
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_regular(path: str | os.PathLike[str], limit: int | None = None) -> bytes:
    """Read a whole regular file of at most ``limit`` bytes, in chunks (interruptible).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile(delete=False) as file:
    ...     _ = file.write(b"HIERARCHY")
    >>> read_regular(file.name, limit=100)
    b'HIERARCHY'
    >>> read_regular(file.name, limit=4)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    OSError: [Errno 27] too large (9 bytes; at most 4 are read): '...'
    """
    with open_regular(path, limit) as handle:
        chunks = []
        total = 0
        while True:
            chunk = handle.read(_CHUNK)
            if not chunk:
                break
            total += len(chunk)
            if limit is not None and total > limit:  # it grew while being read
                _check_size(path, total, limit)
            chunks.append(chunk)
    return b"".join(chunks)
