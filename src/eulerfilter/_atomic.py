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
- The temporary name is short (``.ef.<pid>.<random>.eftmp``), so a destination whose name
  is as long as the file system allows can still be written.
- A symbolic link at the destination is replaced by the file (the link goes, what it pointed
  to is untouched), so no write ever lands outside the destination's folder; only
  ``follow_links=True`` (an in-place repair) writes through it onto the file it names.
- An existing destination keeps its permission bits, and its owner and group where the
  process may set them; where it may not, or where the file has other hard links (which keep
  the old content: the name gets a new file), an :class:`OutputWarning` says so. One the
  user may not write is refused (renaming over it would succeed in a writable folder), and
  so is one that is not a regular file (``/dev/null``, a FIFO): it is never replaced by a
  plain file.
- :class:`OutputGroup` writes several files all or nothing: every temporary file is written
  first, and the renames start only when all are ready.

Errors name the destination as the caller gave it, never the temporary file.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
import stat
import tempfile
import warnings
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Literal

_SUFFIX = ".eftmp"
_STALE = re.compile(r"\A\..*\.([0-9]+)\.[0-9a-f]{8}" + re.escape(_SUFFIX) + r"\Z")
_cleaned: set[str] = set()  # folders already swept by this process
_PRIVATE = "eulerfilter-"  # prefix of the private folders in the system's temporary folder


class OutputWarning(UserWarning):
    """A destination was written, but something about the old file could not be kept."""


def _umask_mode() -> int:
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


def remove_stale_temporaries(folder: str | os.PathLike[str]) -> list[str]:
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


def private_folder() -> tempfile.TemporaryDirectory[str]:
    """Make a private folder in the system's temporary folder, removed on exit (a context manager).

    Its name holds the process id, so that :func:`remove_private_folders` can remove what a
    killed process left.
    """
    return tempfile.TemporaryDirectory(prefix=f"{_PRIVATE}{os.getpid()}-")


def remove_private_folders(pid: int) -> None:
    """Remove the private folders (:func:`private_folder`) of process ``pid``, which is gone."""
    prefix = f"{_PRIVATE}{pid}-"
    with contextlib.suppress(OSError), os.scandir(tempfile.gettempdir()) as entries:
        for entry in entries:
            if entry.name.startswith(prefix) and entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)


@contextlib.contextmanager
def folders_for(path: str | os.PathLike[str]) -> Iterator[None]:
    """Create the missing folders ``path`` is written in; remove them again if the block fails.

    A failed write into a new deep path so leaves no empty folders behind (a folder that
    is not empty by then is kept).

    Examples
    --------
    >>> import tempfile
    >>> root = Path(tempfile.mkdtemp())
    >>> try:
    ...     with folders_for(root / "a" / "b" / "out.bvh"):
    ...         raise OSError("disk full")
    ... except OSError:
    ...     pass
    >>> os.listdir(root)
    []
    """
    folder = os.path.dirname(os.path.abspath(path))
    missing = []
    while not os.path.lexists(folder) and os.path.dirname(folder) != folder:
        missing.append(folder)
        folder = os.path.dirname(folder)
    made: list[str] = []
    try:
        for name in reversed(missing):  # outermost first
            try:
                os.mkdir(name)
            except FileExistsError:  # another process of the batch made it meanwhile
                continue
            made.append(name)
        yield
    except BaseException:
        _remove_empty(reversed(made))
        raise


def _remove_empty(folders: Iterable[str]) -> None:
    for name in folders:  # deepest first
        with contextlib.suppress(OSError):
            os.rmdir(name)


def _temp_name(target: Path) -> Path:
    # Short and independent of the destination's name, which may already be NAME_MAX long.
    return target.with_name(f".ef.{os.getpid()}.{secrets.token_hex(4)}{_SUFFIX}")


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


def _check_destination(target: Path, shown: str) -> os.stat_result | None:
    """Refuse a destination that must not be replaced; return its status (None: none yet).

    ``target`` is never a symbolic link here unless it is one to replace (its own status).
    """
    try:
        status = os.lstat(target)
    except FileNotFoundError:
        return None
    if stat.S_ISLNK(status.st_mode):
        return None  # the link itself is replaced: nothing of what it names is kept or touched
    if stat.S_ISDIR(status.st_mode):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), shown)
    if not stat.S_ISREG(status.st_mode):
        # A device, a pipe or a socket: renaming over it would replace it with a plain file.
        raise OSError(errno.EPERM, "not a regular file (a device, pipe or socket is never "
                      "replaced)", shown)
    if not os.access(target, os.W_OK):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), shown)
    return status


def _keep_owner(fd: int, old: os.stat_result, shown: str) -> None:
    """Give the new file the old one's owner and group, or warn about what could not be kept."""
    if not hasattr(os, "fchown"):
        return
    if (old.st_uid, old.st_gid) == (os.geteuid(), os.getegid()):
        return  # the new file has them already
    try:
        os.fchown(fd, old.st_uid, old.st_gid)
        return
    except OSError:
        pass
    kept = "owner"
    try:  # a member of the file's group may still keep the group
        os.fchown(fd, -1, old.st_gid)
        kept = "owner (the group is kept)"
    except OSError:
        kept = "owner and group"
    warnings.warn(OutputWarning(
        f"{shown}: written, but this process may not keep its {kept}: it now belongs to "
        f"user {os.geteuid()}, was {old.st_uid}:{old.st_gid}"), stacklevel=4)


def _resolve(path: str | os.PathLike[str], follow_links: bool) -> Path:
    """Return the destination's absolute name.

    Its folder is resolved, and the last name too only when ``follow_links``.
    """
    if follow_links:
        return Path(os.path.realpath(path))
    folder, name = os.path.split(os.path.abspath(path))
    return Path(os.path.realpath(folder)) / name


class _Pending:
    """One output being written aside: open, write, :meth:`finish`, then :meth:`commit`."""

    def __init__(self, path: str | os.PathLike[str], follow_links: bool) -> None:
        self.shown = os.fspath(path)
        self.target = _resolve(path, follow_links)
        self.temp: Path | None = None

    def open(self, mode: str, kwargs: dict[str, Any]) -> IO[Any]:
        target, shown = self.target, self.shown
        old = _check_destination(target, shown)
        if str(target.parent) not in _cleaned:
            _cleaned.add(str(target.parent))
            remove_stale_temporaries(target.parent)
        file_mode = old.st_mode & 0o7777 if old is not None else _umask_mode()
        fd = _unnamed_file(target.parent, file_mode)
        if fd is None:
            self.temp = _temp_name(target)
            fd = os.open(self.temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        try:
            if old is not None:
                _keep_owner(fd, old, shown)
                if old.st_nlink > 1:
                    warnings.warn(OutputWarning(
                        f"{shown}: has {old.st_nlink - 1} other hard link(s), which keep the "
                        "old content: the name now points to a new file"), stacklevel=3)
            if hasattr(os, "fchmod"):
                os.fchmod(fd, file_mode)  # exactly what open() would give (after fchown)
            encoding = None if "b" in mode else kwargs.pop("encoding", "utf-8")
            return os.fdopen(fd, mode, encoding=encoding, **kwargs)
        except BaseException:
            os.close(fd)
            raise

    def finish(self, file: IO[Any]) -> None:
        """Put the data on disk and give the file its temporary name (not yet the target's)."""
        file.flush()
        os.fsync(file.fileno())  # the data is on disk before the name points to it
        if self.temp is None:  # give the unnamed file a name, renamed over the target later
            self.temp = _temp_name(self.target)
            _link_unnamed(file.fileno(), self.temp)

    def commit(self) -> None:
        assert self.temp is not None  # (finish gave the file its temporary name)
        os.replace(self.temp, self.target)
        self.temp = None

    def discard(self) -> None:
        if self.temp is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.temp)
            self.temp = None

    def named(self, exc: OSError) -> OSError:
        """Return the error naming the destination as given (never the temporary name)."""
        if exc.filename is None or os.fspath(exc.filename) != self.shown:
            # (ENOSPC and EIO from a write carry no name at all: the destination is meant)
            return type(exc)(exc.errno, exc.strerror or str(exc), self.shown)
        return exc


class OutputGroup:
    """Write several files all or nothing: nothing is renamed before every file is ready.

    Use :meth:`open` as :func:`atomic_output` for each file inside ``with OutputGroup() as
    group``; the renames happen when the ``with`` block ends without an error, and on any
    error every temporary file is removed and no destination is touched.

    Examples
    --------
    >>> import os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> with OutputGroup() as group:
    ...     for name in ("a.txt", "b.txt"):
    ...         with group.open(os.path.join(folder, name)) as file:
    ...             _ = file.write(name)
    ...     print([n for n in os.listdir(folder) if not n.endswith(".eftmp")])  # not yet
    []
    >>> sorted(os.listdir(folder))
    ['a.txt', 'b.txt']
    """

    def __init__(self) -> None:
        self._ready: list[_Pending] = []

    def __enter__(self) -> OutputGroup:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        try:
            if kind is None:
                for pending in self._ready:
                    try:
                        pending.commit()
                    except OSError as exc:
                        raise pending.named(exc) from None
        finally:
            for pending in self._ready:
                pending.discard()
            self._ready = []
        return False

    @contextlib.contextmanager
    def open(self, path: str | os.PathLike[str], mode: str = "w", *, follow_links: bool = False,
             **kwargs: Any) -> Iterator[IO[Any]]:
        """Open a file to write ``path`` with; it is renamed into place when the group ends."""
        pending = _Pending(path, follow_links)
        try:
            with pending.open(mode, kwargs) as file:
                yield file
                pending.finish(file)
        except OSError as exc:
            pending.discard()
            raise pending.named(exc) from None
        except BaseException:
            pending.discard()
            raise
        self._ready.append(pending)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str], mode: str = "w", *, follow_links: bool = False,
                  **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a file to write ``path`` with; on success it replaces ``path`` in one rename.

    If the block raises, nothing is left behind and ``path`` is untouched, so a reader never
    sees a partial file (see the module docstring for symbolic links, owners, modes and
    kills).

    Parameters
    ----------
    path : str or os.PathLike
        The destination. A symbolic link there is replaced by the new file, unless
        ``follow_links``: then the file it names is replaced and the link stays.
    mode : str, optional
        ``"w"`` (text, UTF-8 unless ``encoding=`` is given) or ``"wb"``.
    follow_links : bool, optional
        Write through a symbolic link at ``path`` (what an in-place repair means).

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
    with OutputGroup() as group, group.open(path, mode, follow_links=follow_links,
                                            **kwargs) as file:
        yield file
