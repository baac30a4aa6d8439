"""Atomic file output: the data is written aside, then renamed onto the destination at once.

Every writer in eulerfilter (BVH, tables, plots) goes through :func:`atomic_output`, so a reader
never sees a half-written file, a failure leaves the destination as it was, and no temporary
file outlives the write:

- On Linux the data goes to an unnamed file (``O_TMPFILE``) that gets a name only when it is
  complete, just before the rename; a process killed mid-write (even by SIGKILL) leaves
  nothing behind.
- Elsewhere the temporary file is named ``.<name>.<pid>.<random>.eftmp`` in the destination's
  folder and removed on any exception (Ctrl-C included; the command line turns SIGTERM into
  one). After a SIGKILL the next write into that folder removes the temporary files whose
  process is gone.
- A symbolic link is written through: the file it points to is replaced, the link stays.
- An existing destination keeps its permission bits; one the user may not write is refused
  (renaming over it would succeed in a writable folder), and so is one that is not a regular
  file (``/dev/null``, a FIFO): it is never replaced by a plain file.

Errors name the destination as the caller gave it, never the temporary file.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
from pathlib import Path

_SUFFIX = ".eftmp"
_STALE = re.compile(r"\A\..*\.([0-9]+)\.[0-9a-f]{8}" + re.escape(_SUFFIX) + r"\Z")
_cleaned: set[str] = set()  # folders already swept by this process


def _new_file_mode(target: Path) -> int:
    """Return the mode ``open(target, "w")`` would give: the old file's, else per umask."""
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _alive(pid: int) -> bool:
    if pid == os.getpid() or os.name != "posix":
        return True  # (on Windows os.kill would end the process: never ask there)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True  # another user's process, or not a pid we can ask about: leave it
    return True


def remove_stale_temporaries(folder: str | os.PathLike) -> list[str]:
    """Remove the temporary files of writes in ``folder`` whose process no longer runs.

    Returns
    -------
    list of str
        The names removed.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> _ = (folder / ".a.bvh.999999999.0123abcd.eftmp").write_text("left by a killed run")
    >>> remove_stale_temporaries(folder)
    ['.a.bvh.999999999.0123abcd.eftmp']
    """
    removed = []
    with contextlib.suppress(OSError), os.scandir(folder) as entries:
        for entry in entries:
            match = _STALE.match(entry.name)
            if match and not _alive(int(match.group(1))):
                with contextlib.suppress(OSError):
                    os.unlink(entry.path)
                    removed.append(entry.name)
    return sorted(removed)


def _temp_name(target: Path) -> Path:
    return target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}{_SUFFIX}")


def _unnamed_file(folder: Path, mode: int) -> int | None:
    """Open an unnamed (``O_TMPFILE``) file in ``folder``; None where the system has none."""
    flag = getattr(os, "O_TMPFILE", 0)
    if not flag or not os.path.isdir("/proc/self/fd") or os.link not in os.supports_dir_fd:
        return None
    try:
        return os.open(folder, flag | os.O_WRONLY, mode)
    except OSError as exc:
        if exc.errno in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL, errno.ENOENT):
            return None  # the file system cannot, or the folder vanished: the named way says
        raise


def _link_unnamed(fd: int, name: Path) -> None:
    """Give an ``O_TMPFILE`` file a name (``linkat`` through ``/proc``, following the link)."""
    folder = os.open(name.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:  # a directory descriptor makes os.link call linkat, which can follow /proc's link
        os.link(f"/proc/self/fd/{fd}", name.name, dst_dir_fd=folder, follow_symlinks=True)
    finally:
        os.close(folder)


def _check_destination(target: Path, shown: str) -> None:
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), shown)
    if target.exists() and not target.is_file():
        # A device, a pipe or a socket: renaming over it would replace it with a plain file.
        raise OSError(errno.EPERM, "not a regular file (a device, pipe or socket is never "
                      "replaced)", shown)
    if target.exists() and not os.access(target, os.W_OK):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), shown)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "w", **kwargs):
    """Open a file to write ``path`` with; on success it replaces ``path`` in one rename.

    If the block raises, nothing is left behind and ``path`` is untouched, so a reader never
    sees a partial file (see the module docstring for symbolic links, modes and kills).

    Examples
    --------
    >>> import os, tempfile
    >>> from eulerfilter._atomic import atomic_output
    >>> path = os.path.join(tempfile.mkdtemp(), "a.txt")
    >>> with atomic_output(path) as f:
    ...     _ = f.write("done")
    >>> Path(path).read_text(), os.listdir(os.path.dirname(path))
    ('done', ['a.txt'])
    """
    shown = os.fspath(path)
    target = Path(os.path.realpath(path))  # through a symbolic link, onto the file it names
    temp: Path | None = None
    try:
        _check_destination(target, shown)
        if str(target.parent) not in _cleaned:
            _cleaned.add(str(target.parent))
            remove_stale_temporaries(target.parent)
        file_mode = _new_file_mode(target)
        fd = _unnamed_file(target.parent, file_mode)
        if fd is None:
            temp = _temp_name(target)
            fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        if hasattr(os, "fchmod"):
            os.fchmod(fd, file_mode)  # exactly what open() would give, umask or not
        encoding = None if "b" in mode else kwargs.pop("encoding", "utf-8")
        with os.fdopen(fd, mode, encoding=encoding, **kwargs) as file:
            yield file
            file.flush()
            os.fsync(file.fileno())  # the data is on disk before the name points to it
            if temp is None:  # give the unnamed file a name, then rename it over the target
                temp = _temp_name(target)
                _link_unnamed(file.fileno(), temp)
        os.replace(temp, target)
        temp = None
    except OSError as exc:
        if exc.filename is not None and os.fspath(exc.filename) != shown:
            raise type(exc)(exc.errno, exc.strerror, shown) from None  # not the temporary name
        raise
    finally:
        if temp is not None:
            with contextlib.suppress(OSError):
                os.unlink(temp)
