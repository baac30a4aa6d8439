"""fsspec URLs as inputs and outputs of ``fix`` and ``check`` (``memory://``, ``s3://``, ...).

Where :mod:`fsspec` is installed (it comes with ``eulerfilter[dask]``), a path with a scheme
(``memory://lib/walk.bvh``, ``s3://bucket/takes/``) is read and written through the file
system fsspec gives for it: a folder URL is searched recursively like a local folder, a file
is read whole, and an output is written to a hidden temporary name beside the destination
and moved over it, so a reader never sees half a file (on object stores, where a move is a
copy, the destination still appears whole). So far BVH files only; ``file://`` URLs and
plain paths go the local way.
"""

from __future__ import annotations

import contextlib
import posixpath
import uuid
from collections.abc import Iterable
from typing import Any

#: How to install what URLs need.
FSSPEC_HINT = "pip install fsspec (or 'eulerfilter[dask]')"


def is_url(path: object) -> bool:
    """Tell whether ``path`` is an fsspec URL (a scheme other than ``file``).

    Examples
    --------
    >>> is_url("memory://lib/a.bvh"), is_url("s3://b/k"), is_url("lib/a.bvh")
    (True, True, False)
    >>> is_url("file:///tmp/a.bvh"), is_url("C:/takes/a.bvh")
    (False, False)
    """
    text = str(path)
    scheme, sep, _ = text.partition("://")
    return bool(sep) and len(scheme) > 1 and scheme.isidentifier() and scheme != "file"


def file_system(url: str) -> tuple[Any, str]:
    """Return ``(fs, path)`` for a URL.

    Raises
    ------
    ImportError
        fsspec is not installed; the message says how to install it.
    """
    try:
        import fsspec
    except ImportError as error:
        raise ImportError(f"{url}: fsspec URLs need fsspec: {FSSPEC_HINT}") from error
    return fsspec.core.url_to_fs(url)


def _url(fs: Any, path: str) -> str:
    return fs.unstrip_protocol(path)


def collect_urls(url: str, suffixes: Iterable[str], *, skip_suffix: str | None = None,
                 skip_folder: str | None = None) -> list[tuple[str, str | None]]:
    """Expand a folder URL into its files with ``suffixes`` (any case), sorted; a file as is.

    Returns ``(file URL, folder URL or None)`` pairs, as ``batch.collect_files`` does, which
    also skips, inside folders, stems ending with ``skip_suffix`` and what lies below the
    folder URL ``skip_folder`` (earlier outputs).

    Examples
    --------
    >>> import fsspec
    >>> fs = fsspec.filesystem("memory")
    >>> for name in ("lib/b.bvh", "lib/sub/a.BVH", "lib/notes.txt"):
    ...     fs.pipe(name, b"")
    >>> [file for file, _ in collect_urls("memory://lib", (".bvh",))]
    ['memory:///lib/b.bvh', 'memory:///lib/sub/a.BVH']
    >>> [f for f, _ in collect_urls("memory://lib", (".bvh",), skip_folder="memory://lib/sub")]
    ['memory:///lib/b.bvh']
    """
    fs, path = file_system(url)
    if not fs.isdir(path):
        return [(url, None)]
    skipped = None
    if skip_folder is not None and is_url(skip_folder):
        skipped = file_system(skip_folder)[1].rstrip("/") + "/"
    found: list[tuple[str, str | None]] = []
    for name in sorted(fs.find(path)):
        stem, extension = posixpath.splitext(name)
        if extension.lower() not in suffixes or (skip_suffix and stem.endswith(skip_suffix)):
            continue
        if skipped is not None and name.startswith(skipped):
            continue
        found.append((_url(fs, name), url))
    return found


def relative(url: str, root: str) -> str:
    """Return the part of a file URL below its folder URL (``sub/a.bvh``).

    Examples
    --------
    >>> relative("memory:///lib/sub/a.bvh", "memory://lib")
    'sub/a.bvh'
    """
    fs, path = file_system(url)
    _, top = file_system(root)
    return posixpath.relpath(path, top)


def read_bytes(url: str) -> bytes:
    """Return the whole content of the file at ``url``."""
    fs, path = file_system(url)
    return fs.cat_file(path)


def write_bytes(url: str, data: bytes) -> None:
    """Write ``data`` to ``url``: to a hidden temporary name beside it, then moved over it.

    If anything fails the temporary file is removed and the destination is as it was.

    Examples
    --------
    >>> write_bytes("memory://out/a.bvh", b"HIERARCHY")
    >>> read_bytes("memory://out/a.bvh"), [p for p in file_system("memory://out")[0].ls("/out")
    ...                                    if ".eftmp" in str(p)]
    (b'HIERARCHY', [])
    """
    fs, path = file_system(url)
    folder, name = posixpath.split(path)
    temporary = posixpath.join(folder, f".{name}.{uuid.uuid4().hex[:8]}.eftmp")
    try:
        fs.pipe_file(temporary, data)
        fs.mv(temporary, path)
    except BaseException:
        with contextlib.suppress(Exception):
            if fs.exists(temporary):
                fs.rm(temporary)
        raise
