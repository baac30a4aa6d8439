"""fsspec URLs as inputs and outputs of ``fix`` and ``check`` (``memory://``, ``s3://``, ...).

Where :mod:`fsspec` is installed (it comes with ``eulerfilter[dask]``), a path with a scheme
(``memory://lib/walk.bvh``, ``s3://bucket/takes/``) is read and written through the file
system fsspec gives for it. BVH, USD and glTF files alike:

- A folder URL is searched recursively for the extensions a local folder is searched for
  (:data:`~.batch.FOLDER_SUFFIXES`); a file URL is taken as it is.
- A task on URLs is *staged* (:class:`Staging`): its input is copied into a private local
  folder (a ``.gltf`` or ``.glb`` file with the buffer files its relative URIs name; a USD
  file as its own layer, which is all the repair reads without ``--follow-references``),
  the local code runs there unchanged, and what it wrote is uploaded. The local folder
  mirrors the URLs' paths, so an output beside its input, a buffer that would replace an
  input's, a relative path that moves, are decided as on a local disk. A buffer URI is
  resolved on the store, relative to its document's URL; one that leaves the store's root
  (or its bucket), or that cannot be mirrored, is the document's error: nothing outside
  the private folder is read or written.
- Two spellings of one URL (``memory://lib/a.bvh``, ``memory:///lib//a.bvh``) are one
  file (:func:`url_key`), as two spellings of a local path are.
- Outputs are uploaded all or nothing as far as a store allows: every file first to a
  hidden temporary name beside its destination (``.NAME.XXXXXXXX.eftmp``), then each moved
  over its destination (a glTF document after its buffers), so a reader never sees half a
  file (on object stores, where a move is a copy, the destination still appears whole). On
  any error the temporary objects and the local folder are removed.
- Errors and reports name the URLs, never the local copies.

``memory://`` lives in the memory of one process: its tasks run in this process (see
:func:`process_local`). ``file://`` URLs are local paths (:func:`local_path`); plain paths
go the local way. A URL whose scheme is unknown or whose file system cannot be opened
(:class:`UrlError`) is the failure line of its file; the other files go on.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import hashlib
import json
import os
import posixpath
import struct
import urllib.parse
import urllib.request
import uuid
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType
from typing import Any, Literal

from .batch import USD_SUFFIXES

#: How to install what URLs need.
FSSPEC_HINT = "pip install fsspec (or 'eulerfilter[dask]')"
#: fsspec protocols whose files only this process sees.
PROCESS_LOCAL = frozenset({"memory"})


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


def local_path(name: str) -> str:
    """Return the local path of a ``file://`` URL; any other name as it is.

    Examples
    --------
    >>> local_path("file:///tmp/walk%20a.bvh"), local_path("file://localhost/tmp/a.bvh")
    ('/tmp/walk a.bvh', '/tmp/a.bvh')
    >>> local_path("memory://lib/a.bvh"), local_path("lib/a.bvh")
    ('memory://lib/a.bvh', 'lib/a.bvh')
    """
    if not isinstance(name, str) or not name.lower().startswith("file://"):
        return name
    parsed = urllib.parse.urlsplit(name)
    if parsed.netloc not in ("", "localhost"):  # another host's disk: not ours to guess
        return name
    return urllib.request.url2pathname(parsed.path)


def local_paths(args: Any) -> None:
    """Turn the ``file://`` URLs of a command line into local paths (inputs, outputs, report).

    Examples
    --------
    >>> import argparse
    >>> args = argparse.Namespace(inputs=["file:///tmp/a.bvh", "b.bvh"], out_dir="file:///o")
    >>> local_paths(args); args.inputs, args.out_dir
    (['/tmp/a.bvh', 'b.bvh'], '/o')
    """
    if hasattr(args, "inputs"):
        args.inputs = [local_path(name) for name in args.inputs]
    for option in ("output", "out_dir", "report"):
        value = getattr(args, option, None)
        if isinstance(value, str):
            setattr(args, option, local_path(value))


def report_problem(report: str | None) -> str | None:
    """Return the usage error for a ``--report`` URL that cannot be written, else None.

    Said before the batch runs: a misspelt scheme, or a folder at that URL.

    Examples
    --------
    >>> report_problem("MEMORY://r.html"), report_problem("r.html")
    ("--report: MEMORY://r.html: unknown URL scheme 'MEMORY'", None)
    """
    if not (isinstance(report, str) and is_url(report)):
        return None
    try:
        file_system(report)
    except UrlError as error:
        return f"--report: {error}"
    except ImportError:  # (the write says what to install)
        return None
    if is_folder(report):
        return f"--report: {report} is a folder; name the report's file (R.html, R.csv, R.json)"
    return None


class UrlError(OSError):
    """A URL whose file system cannot be had: an unknown scheme, a chained URL's archive gone.

    Its message names the URL and says why (``nosuch://a.bvh: unknown URL scheme 'nosuch'``).
    """


def file_system(url: str) -> tuple[Any, str]:
    """Return ``(fs, path)`` for a URL.

    Raises
    ------
    ImportError
        fsspec, or its backend for the URL's scheme (``s3fs`` for ``s3://``), is not
        installed; the message says what to install (a file's failure line adds the URL).
    UrlError
        The scheme is unknown (schemes are case-sensitive: ``memory``, not ``MEMORY``), or
        the file system cannot be opened (``zip://a.bvh::missing.zip``).

    Examples
    --------
    >>> file_system("nosuch://lib/a.bvh")
    Traceback (most recent call last):
    eulerfilter.commands.urls.UrlError: nosuch://lib/a.bvh: unknown URL scheme 'nosuch'
    """
    try:
        import fsspec
    except ImportError as error:
        raise ImportError(f"fsspec URLs need fsspec: {FSSPEC_HINT}") from error
    try:
        return fsspec.core.url_to_fs(url)
    except ImportError:
        raise
    except ValueError as error:
        if "protocol not known" in str(error).lower():
            scheme = url.partition("://")[0].split("::")[-1]
            raise UrlError(f"{url}: unknown URL scheme {scheme!r}") from None
        raise UrlError(f"{url}: {error}") from None
    except OSError as error:  # a chained URL's outer file (zip://...::archive.zip)
        reason = error.strerror or str(error) or type(error).__name__
        raise UrlError(f"{url}: cannot open: {reason}") from None


def url_key(url: str) -> tuple[str, str]:
    """Return ``(protocol, normalised path)``: equal for two spellings of one file.

    ``//`` and ``.`` fold, as in a local path (``..`` too: a store has no links to follow).

    Examples
    --------
    >>> url_key("memory://lib/./a.bvh") == url_key("memory:///lib//a.bvh")
    True
    """
    fs, path = file_system(url)
    return _protocol(fs), posixpath.normpath(posixpath.join("/", path))


def _url(fs: Any, path: str) -> str:
    return fs.unstrip_protocol(path)


def collect_urls(url: str, suffixes: Iterable[str], *, skip_suffix: str | None = None,
                 skip_folder: str | None = None) -> list[tuple[str, str | None]]:
    """Expand a folder URL into its files with ``suffixes`` (any case), sorted; a file as is.

    Returns ``(file URL, folder URL or None)`` pairs, as ``batch.collect_files`` does, which
    also skips, inside folders, stems ending with ``skip_suffix`` and what lies below the
    folder URL ``skip_folder`` (earlier outputs). A URL whose fsspec backend is not
    installed is returned as a file: its task then fails with the line saying what to
    install.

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
    >>> [f for f, _ in collect_urls("memory://lib", (".bvh",), skip_folder="memory:///lib//sub/")]
    ['memory:///lib/b.bvh']
    """
    try:
        fs, path = file_system(url)
    except (ImportError, UrlError):  # taken as a file, whose failure line says why
        return [(url, None)]
    if not fs.isdir(path):
        return [(url, None)]
    skipped = None
    if skip_folder is not None and is_url(skip_folder):
        with contextlib.suppress(ImportError, UrlError):  # (the outputs' lines say it)
            protocol, top = url_key(skip_folder)
            if protocol == _protocol(fs):  # (any spelling of the folder)
                skipped = top.rstrip("/") + "/"
    found: list[tuple[str, str | None]] = []
    for name in sorted(fs.find(path)):
        stem, extension = posixpath.splitext(name)
        if extension.lower() not in suffixes or (skip_suffix and stem.endswith(skip_suffix)):
            continue
        if skipped is not None and posixpath.normpath(posixpath.join("/", name)).startswith(
                skipped):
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


def is_folder(url: str) -> bool:
    """Tell whether ``url`` names a folder (False where its fsspec backend is missing).

    Examples
    --------
    >>> write_bytes("memory://shelf/a.bvh", b"")
    >>> is_folder("memory://shelf"), is_folder("memory://shelf/a.bvh")
    (True, False)
    """
    try:
        fs, path = file_system(url)
    except (ImportError, UrlError):
        return False
    return fs.isdir(path)


def exists(url: str) -> bool:
    """Tell whether anything (a file or a folder) is at ``url`` (False if it cannot be had).

    Examples
    --------
    >>> write_bytes("memory://shelf2/a.bvh", b"")
    >>> exists("memory://shelf2/a.bvh"), exists("memory://shelf2/b.bvh")
    (True, False)
    """
    try:
        fs, path = file_system(url)
        return bool(fs.exists(path))
    except (ImportError, OSError):
        return False


def below(url: str, folder: str) -> bool:
    """Tell whether the file ``url`` lies in the folder URL ``folder`` (at any depth).

    Examples
    --------
    >>> below("memory:///lib/sub/a.bvh", "memory://lib"), below("memory://libx/a", "memory://lib")
    (True, False)
    """
    try:
        protocol, path = url_key(url)
        top_protocol, top = url_key(folder)
    except (ImportError, UrlError):
        return False
    return protocol == top_protocol and path.startswith(top.rstrip("/") + "/")


def process_local(url: str) -> bool:
    """Tell whether only this process sees the files of ``url`` (``memory://``).

    Worker processes would read a copy (or nothing) and write where nobody looks, so the
    commands run such files in this process (:func:`.files.run_files`).

    Examples
    --------
    >>> process_local("memory://lib/a.bvh"), process_local("lib/a.bvh")
    (True, False)
    """
    try:
        return is_url(url) and _protocol(file_system(url)[0]) in PROCESS_LOCAL
    except (ImportError, UrlError):  # the task fails, wherever it runs
        return False


def _protocol(fs: Any) -> str:
    protocol = fs.protocol
    return protocol if isinstance(protocol, str) else protocol[0]


def _named(error: OSError, url: str) -> OSError:
    """Return the error naming ``url`` (fsspec's often carry no name, or a bare path)."""
    if isinstance(error, FileNotFoundError):
        return FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), url)
    if error.filename is None:
        return type(error)(error.errno, error.strerror or str(error), url)
    return error


def read_bytes(url: str) -> bytes:
    """Return the whole content of the file at ``url``.

    Raises
    ------
    OSError
        The file cannot be read; the error names ``url``.

    Examples
    --------
    >>> read_bytes("memory://nowhere/a.bvh")
    Traceback (most recent call last):
    FileNotFoundError: [Errno 2] No such file or directory: 'memory://nowhere/a.bvh'
    """
    fs, path = file_system(url)
    try:
        return fs.cat_file(path)
    except OSError as error:
        raise _named(error, url) from None


def _temporary(path: str) -> str:
    folder, name = posixpath.split(path)
    return posixpath.join(folder, f".{name}.{uuid.uuid4().hex[:8]}.eftmp")


def write_files(files: Iterable[tuple[str, bytes | Path]]) -> None:
    """Write each ``(url, data)``: all to hidden temporary names first, then each moved over.

    ``data`` is the bytes, or a local file whose content is streamed up.

    No destination changes before every file is stored aside; the moves then go in the
    order given (a glTF document after its buffers). If anything fails, every temporary
    file not yet moved is removed and the destinations not yet moved are as they were.

    Examples
    --------
    >>> write_files([("memory://group/a.bin", b"1"), ("memory://group/a.gltf", b"{}")])
    >>> file_system("memory://group")[0].ls("/group", detail=False)
    ['/group/a.bin', '/group/a.gltf']
    """
    pending: list[tuple[Any, str, str]] = []
    try:
        for url, data in files:
            fs, path = file_system(url)
            _not_a_folder(fs, path, url)
            temporary = _temporary(path)
            pending.append((fs, temporary, path))  # before the write: a part is removed too
            if isinstance(data, Path):
                fs.put_file(str(data), temporary)
            else:
                fs.pipe_file(temporary, data)
        while pending:
            fs, temporary, path = pending[0]
            _not_a_folder(fs, path, fs.unstrip_protocol(path))  # (made since the check)
            fs.mv(temporary, path)
            pending.pop(0)
    except BaseException:
        for fs, temporary, _ in pending:
            with contextlib.suppress(Exception):
                if fs.exists(temporary):
                    fs.rm(temporary)
        raise


def _not_a_folder(fs: Any, path: str, url: str) -> None:
    """Refuse a destination that is a folder: a move would put the file inside it."""
    if fs.isdir(path):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), url)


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
    write_files([(url, data)])


#: First bytes of a GLB file, and its JSON chunk's type.
_GLB_MAGIC, _JSON_CHUNK = b"glTF", b"JSON"


def buffer_uris(data: bytes) -> list[str]:
    """Return the relative file URIs of the buffers of a glTF document (``.gltf`` or ``.glb``).

    Decoded (``%20`` is a space), in document order; ``data:`` URIs, URIs with a scheme and
    absolute ones are left out (the reader refuses them), and so is everything of a file
    that is not a readable glTF document (the reader then says what is wrong).

    Examples
    --------
    >>> buffer_uris(b'{"buffers": [{"uri": "walk%20a.bin"}, {"uri": "data:,"}, {}]}')
    ['walk a.bin']
    >>> buffer_uris(b"HIERARCHY")
    []
    """
    return [uri for _, uri in indexed_buffer_uris(data)]


def indexed_buffer_uris(data: bytes) -> list[tuple[int, str]]:
    """:func:`buffer_uris` with each buffer's index in the document's ``buffers``.

    Examples
    --------
    >>> indexed_buffer_uris(b'{"buffers": [{"uri": "data:,"}, {"uri": "b.bin"}]}')
    [(1, 'b.bin')]
    """
    try:
        if data[:4] == _GLB_MAGIC:
            size, kind = struct.unpack_from("<I4s", data, 12)
            if kind != _JSON_CHUNK:
                return []
            data = data[20:20 + size]
        document = json.loads(data.removeprefix(b"\xef\xbb\xbf"))
        buffers = document.get("buffers", [])
        uris = [(i, b.get("uri")) for i, b in enumerate(buffers) if isinstance(b, dict)]
    except (ValueError, struct.error, AttributeError, TypeError):  # not glTF: read as it is
        return []
    return [(index, urllib.parse.unquote(uri)) for index, uri in uris
            if isinstance(uri, str) and not uri.startswith(("data:", "/"))
            and ":" not in uri.split("/", 1)[0]]


def document_head(name: str) -> bytes:
    """Return the part of a file (local or a URL) that holds a glTF document's JSON.

    All of a ``.gltf`` file; of a GLB file only its header and JSON chunk (not the binary).

    Examples
    --------
    >>> write_bytes("memory://heads/a.gltf", b'{"buffers": []}')
    >>> document_head("memory://heads/a.gltf")
    b'{"buffers": []}'
    """
    if is_url(name):
        fs, path = file_system(name)
        opened = fs.open(path, "rb")
    else:
        opened = open(name, "rb")
    with opened as file:
        head = file.read(20)
        if head[:4] != _GLB_MAGIC or len(head) < 20:
            return head + file.read()
        size = struct.unpack_from("<I", head, 12)[0]
        return head + file.read(size)


#: Extensions whose files bring in no buffer files (every other may be glTF by content).
_NO_BUFFERS = (".bvh", *USD_SUFFIXES)


def _digest(path: Path) -> bytes:
    """SHA-256 of a file, read in blocks (a large take is not held twice in memory)."""
    digest = hashlib.sha256()
    with open(path, "rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.digest()


class Staging:
    """A private local folder that mirrors the URL files of one task (a context manager).

    :meth:`fetch` copies a file (a glTF file with its buffer files) to its mirror,
    :meth:`local` names the mirror of an output, :meth:`upload` writes back what changed
    there, and :meth:`relabel` turns the mirror's names in a message into URLs. The folder
    mirrors the URLs' paths (``memory:///lib/a.gltf`` -> ``FOLDER/memory/lib/a.gltf``), so
    what lies beside what, and in which folder, is as on the store. It is removed on exit,
    also on an error; it is named for this process (:func:`~eulerfilter.fileio.private_folder`),
    so the folder of a killed worker is removed too.

    Examples
    --------
    >>> write_bytes("memory://staging/a.bvh", b"HIERARCHY")
    >>> with Staging() as staging:
    ...     copy = staging.fetch("memory://staging/a.bvh")
    ...     output = Path(staging.local("memory://staging/b.bvh"))
    ...     _ = output.write_bytes(Path(copy).read_bytes() + b"!")
    ...     print(staging.upload(), staging.relabel(f"{copy}:1: bad"))
    ['memory:///staging/b.bvh'] memory://staging/a.bvh:1: bad
    >>> read_bytes("memory://staging/b.bvh"), os.path.exists(copy)
    (b'HIERARCHY!', False)
    """

    def __init__(self) -> None:
        self.root = Path()
        self._folder: Any = None
        self._systems: dict[str, Any] = {}
        self._fetched: dict[Path, bytes] = {}  # digests: a file's bytes are not kept twice
        self._names: dict[str, str] = {}  # mirror -> URL as the caller named it
        self._outputs: set[Path] = set()

    def __enter__(self) -> Staging:
        from ..fileio import private_folder

        self._folder = private_folder()
        self.root = Path(self._folder.name)
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        self._folder.cleanup()
        return False

    def _mirror(self, url: str) -> tuple[Any, str, Path]:
        fs, path = file_system(url)
        protocol = _protocol(fs)
        self._systems[protocol] = fs
        # Normalised under "/": no ".." climbs out of the folder.
        path = posixpath.normpath(posixpath.join("/", path))
        return fs, path, self.root.joinpath(protocol, *path.split("/")[1:])

    def local(self, url: str) -> str:
        """Return the mirror's name for an output URL (its folders made)."""
        _, _, local = self._mirror(url)
        local.parent.mkdir(parents=True, exist_ok=True)
        self._names[str(local)] = url
        self._outputs.add(local)
        return str(local)

    def fetch(self, url: str) -> str:
        """Copy the file at ``url`` to its mirror, with its buffer files; return the mirror.

        Raises
        ------
        OSError
            The file cannot be read (a buffer file that does not exist is left to the
            reader, which names it).
        """
        fs, path, local = self._mirror(url)
        self._names[str(local)] = url
        data = read_bytes(url)
        self._put(local, data)
        if posixpath.splitext(path)[1].lower() not in _NO_BUFFERS:
            for uri in buffer_uris(data):
                sibling = self._buffer(fs, path, local, url, uri)
                try:
                    content = read_bytes(fs.unstrip_protocol(sibling))
                except (FileNotFoundError, IsADirectoryError):
                    continue  # (the reader names the file it does not find in the mirror)
                self._put(self._mirror(fs.unstrip_protocol(sibling))[2], content)
        return str(local)

    def _buffer(self, fs: Any, path: str, local: Path, url: str, uri: str) -> str:
        """Resolve a buffer ``uri`` of the document ``url`` on the store; return its path.

        The local reader resolves the same ``uri`` from the mirror of the document, step by
        step as the system does (``sub/..`` needs ``sub``): the folders it passes are made
        in the mirror, so it finds exactly the file fetched. A ``..`` above the store's root
        (or bucket), or a step through a file, is refused: it would reach outside the
        private folder, or somewhere else than the store's file.
        """
        folder = [part for part in posixpath.dirname(path).split("/") if part]
        floor = 0 if fs.root_marker else 1  # s3://bucket/...: the bucket stays
        place = local.parent
        *steps, name = uri.split("/")
        for step in steps:
            if step in ("", "."):
                continue
            if step == "..":
                if len(folder) <= floor:
                    raise _buffer_error(url, uri, "it leaves the root of the store")
                folder.pop()
                place = place.parent
                continue
            folder.append(step)
            place = place / step
            if place.exists() and not place.is_dir():
                raise _buffer_error(url, uri, f"it goes through the file {step!r}")
            place.mkdir(exist_ok=True)
        if name in ("", ".", ".."):
            raise _buffer_error(url, uri, "it names a folder, not a file")
        resolved = posixpath.join(fs.root_marker, *folder, name)
        if self._mirror(fs.unstrip_protocol(resolved))[2] != place / name:
            raise _buffer_error(url, uri, "it cannot be copied to a private folder")
        return resolved

    def _put(self, local: Path, data: bytes) -> None:
        local.parent.mkdir(parents=True, exist_ok=True)
        local.write_bytes(data)
        self._fetched[local] = _digest(local)

    def _url(self, local: Path) -> str:
        protocol, *parts = local.relative_to(self.root).parts
        fs = self._systems[protocol]
        return fs.unstrip_protocol(fs.root_marker + "/".join(parts))

    def upload(self) -> list[str]:
        """Write every file of the mirror that is new or changed to its URL; return them.

        The outputs named by :meth:`local` are moved into place last (after the buffer
        files that a glTF document names), all through :func:`write_files`.
        """
        changed = [(local in self._outputs, self._url(local), local)
                   for local in sorted(p for p in self.root.rglob("*") if p.is_file())
                   if not local.name.endswith(".eftmp")
                   and self._fetched.get(local) != _digest(local)]
        changed.sort(key=lambda item: item[0])  # (stable: sorted names within each part)
        write_files((url, local) for _, url, local in changed)
        return [url for _, url, _ in changed]

    def relabel(self, text: str) -> str:
        """Return ``text`` with the mirror's names replaced by their URLs."""
        for local in sorted(self._names, key=len, reverse=True):
            text = text.replace(local, self._names[local])
        for protocol, fs in self._systems.items():
            for root in {str(self.root), os.path.realpath(self.root)}:
                text = text.replace(os.path.join(root, protocol) + os.sep,
                                    fs.unstrip_protocol(fs.root_marker))
        return text


def _buffer_error(url: str, uri: str, why: str) -> Exception:
    from ..gltf import GltfError

    return GltfError(f"buffer uri {uri!r} is not read: {why} (only files on the same store "
                     "are read, relative to the document's URL)", path=url)


def relabeled(value: Any, relabel: Any) -> Any:
    """Return ``value`` with ``relabel`` applied to every string in it.

    Through tuples, lists and (frozen) dataclasses, as the summaries of ``fix`` and
    ``check`` are; other values are returned as they are.

    Examples
    --------
    >>> from eulerfilter.commands.report import FileFailure
    >>> relabeled(FileFailure("/tmp/a", "/tmp/a: bad"), lambda s: s.replace("/tmp", "s3:/"))
    FileFailure(file='s3://a', message='s3://a: bad', line=None, internal=False)
    """
    if isinstance(value, str):
        return relabel(value)
    if isinstance(value, (tuple, list)):
        items = [relabeled(item, relabel) for item in value]
        return type(value)(*items) if hasattr(value, "_fields") else type(value)(items)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.replace(value, **{
            field.name: relabeled(getattr(value, field.name), relabel)
            for field in dataclasses.fields(value) if field.init})
    return value
