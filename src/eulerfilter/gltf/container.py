r"""Read and write glTF 2.0 containers byte for byte: ``.gltf`` JSON and ``.glb`` binary.

A glTF asset is a JSON document plus buffers. A ``.gltf`` file is the JSON text; its buffers
are files beside it (``"uri": "scene.bin"``) or base64 ``data:`` URIs inside it. A ``.glb``
file is a 12-byte header (``glTF``, version 2, total length), a JSON chunk and an optional
binary chunk that holds buffer 0 (the buffer without ``uri``). All numbers are little-endian.

:func:`read_gltf` keeps the file's own bytes: the JSON text as written and each buffer as a
``bytearray`` that a repair changes in place. :func:`write_gltf` writes the asset back: the
JSON bytes as read unless the document had to change, the GLB chunks in their order with
their lengths, and each buffer whole. Nothing else is touched.

>>> import json, os, pathlib, struct, tempfile
>>> folder = tempfile.mkdtemp()
>>> text = json.dumps({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4}]}).encode()
>>> text += b" " * (-len(text) % 4)
>>> data = (struct.pack("<4sII", b"glTF", 2, 28 + len(text) + 4)
...         + struct.pack("<I4s", len(text), b"JSON") + text
...         + struct.pack("<I4s", 4, b"BIN\0") + b"\1\2\3\4")
>>> path = os.path.join(folder, "a.glb")
>>> with open(path, "wb") as file:
...     _ = file.write(data)
>>> asset = read_gltf(path)
>>> asset.container, bytes(asset.buffers[0].data)
('glb', b'\x01\x02\x03\x04')
>>> write_gltf(asset, os.path.join(folder, "b.glb"))
>>> pathlib.Path(folder, "b.glb").read_bytes() == data
True
"""

from __future__ import annotations

import base64
import binascii
import json
import os
import struct
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

from ..fileio import atomic_output
from .errors import GltfError

GLB_MAGIC = b"glTF"
_JSON_CHUNK = 0x4E4F534A  # "JSON"
_BIN_CHUNK = 0x004E4942  # "BIN\0"
_DATA_PREFIXES = ("data:application/octet-stream;base64,", "data:application/gltf-buffer;base64,")


@dataclass
class Buffer:
    """One buffer of an asset.

    Attributes
    ----------
    index : int
        Its index in the document's ``buffers``.
    data : bytearray
        Its bytes: the whole GLB binary chunk (padding included), the whole ``.bin`` file, or
        the decoded ``data:`` URI. Repairs change it in place; its length never changes.
    kind : {"glb", "data", "file"}
        Where it lives.
    byte_length : int
        The document's ``byteLength`` (at most ``len(data)``).
    uri : str or None
        The ``uri`` as written (None for the GLB chunk).
    path : pathlib.Path or None
        The file a ``"file"`` buffer was read from.
    """

    index: int
    data: bytearray
    kind: str
    byte_length: int
    uri: str | None = None
    path: Path | None = None
    original: bytes = b""

    @property
    def changed(self) -> bool:
        """True if ``data`` differs from what was read."""
        return self.data != self.original


@dataclass
class GltfAsset:
    """A glTF asset as read: its JSON document, its JSON bytes and its buffers.

    Attributes
    ----------
    path : pathlib.Path
        The file read.
    container : {"gltf", "glb"}
        JSON text or binary GLB (decided by the content, not the extension).
    document : dict
        The parsed JSON (change it only through :meth:`set_json_value`).
    buffers : list of Buffer
        One per entry of ``document["buffers"]``.
    """

    path: Path
    container: str
    document: dict[str, Any]
    buffers: list[Buffer]
    raw: bytes = b""
    json_bytes: bytes = b""
    #: GLB: (offset, length) of the JSON chunk's data and the chunks after it, as read.
    chunks: list[tuple[int, int, int]] = field(default_factory=list)
    document_changed: bool = False

    def set_json_value(self, where: list[Any] | dict[str, Any], key: Any, value: Any) -> None:
        """Set ``where[key] = value`` in the document and remember that the JSON changed."""
        if where[key] != value:
            where[key] = value
            self.document_changed = True


def _error(path: str | os.PathLike[str], message: str, where: str | None = None) -> GltfError:
    return GltfError(message, path=os.fspath(path), where=where)


def is_glb(head: bytes) -> bool:
    r"""Tell whether the first bytes of a file are a GLB header.

    Examples
    --------
    >>> is_glb(b"glTF\x02\x00\x00\x00"), is_glb(b'{"asset"')
    (True, False)
    """
    return head[:4] == GLB_MAGIC


def read_gltf(path: str | os.PathLike[str]) -> GltfAsset:
    r"""Read a ``.gltf`` or ``.glb`` file and its buffers (decided by content: ``glTF`` is GLB).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    GltfAsset

    Raises
    ------
    OSError
        The file, or an external buffer file, cannot be read.
    GltfError
        Not glTF 2.0: a broken GLB header or chunk, JSON that does not parse, a document
        without ``asset.version`` 2.x, a buffer that is missing, too short, or an URL.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "a.gltf")
    >>> with open(path, "w") as file:
    ...     _ = file.write('{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 2, '
    ...                    '"uri": "data:application/octet-stream;base64,AAE="}]}')
    >>> asset = read_gltf(path)
    >>> asset.container, asset.buffers[0].kind, bytes(asset.buffers[0].data)
    ('gltf', 'data', b'\x00\x01')
    """
    path = Path(path)
    with open(path, "rb") as file:
        raw = file.read()
    if is_glb(raw):
        json_bytes, binary, chunks = _read_glb(path, raw)
        container = "glb"
    else:
        json_bytes, binary, chunks, container = raw, None, [], "gltf"
    document = _parse_json(path, json_bytes)
    buffers = _read_buffers(path, document, binary)
    return GltfAsset(path, container, document, buffers, raw, json_bytes, chunks)


def _read_glb(path: Path, raw: bytes,
              ) -> tuple[bytes, bytearray | None, list[tuple[int, int, int]]]:
    if len(raw) < 12:
        raise _error(path, f"not a GLB file: the 12-byte header is cut off ({len(raw)} bytes)")
    _, version, length = struct.unpack_from("<4sII", raw, 0)
    if version != 2:
        raise _error(path, f"expected a GLB container of version 2, got version {version}")
    if length != len(raw):
        raise _error(path, f"the GLB header says {length} bytes, the file has {len(raw)} "
                     "(truncated or padded)")
    offset, chunks = 12, []
    while offset < length:
        if length - offset < 8:
            raise _error(path, f"GLB chunk header at byte {offset} is cut off")
        size, kind = struct.unpack_from("<II", raw, offset)
        if offset + 8 + size > length:
            raise _error(path, f"GLB chunk at byte {offset} claims {size} bytes, only "
                         f"{length - offset - 8} follow")
        if size % 4:
            raise _error(path, f"GLB chunk at byte {offset} has length {size}, not a multiple "
                         "of 4")
        chunks.append((offset, size, kind))
        offset += 8 + size
    if not chunks or chunks[0][2] != _JSON_CHUNK:
        raise _error(path, "the first GLB chunk is not the JSON chunk")
    bins = [c for c in chunks[1:] if c[2] == _BIN_CHUNK]
    if len(bins) > 1 or (bins and chunks[1][2] != _BIN_CHUNK):
        raise _error(path, "expected at most one BIN chunk, right after the JSON chunk")
    json_offset, json_size, _ = chunks[0]
    json_bytes = raw[json_offset + 8:json_offset + 8 + json_size]
    binary = None
    if bins:
        bin_offset, bin_size, _ = bins[0]
        binary = bytearray(raw[bin_offset + 8:bin_offset + 8 + bin_size])
    return json_bytes, binary, chunks


def _parse_json(path: Path, json_bytes: bytes) -> dict[str, Any]:
    try:
        text = json_bytes.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _error(path, f"not glTF: the JSON is not UTF-8 (byte {exc.start})") from None
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise _error(path, f"not glTF: the JSON does not parse: line {exc.lineno} column "
                     f"{exc.colno}: {exc.msg}") from None
    except RecursionError:
        raise _error(path, "not glTF: the JSON is nested too deeply") from None
    if not isinstance(document, dict) or not isinstance(document.get("asset"), dict):
        raise _error(path, "not glTF: the JSON has no 'asset' object")
    version = document["asset"].get("version")
    if not isinstance(version, str) or not version.startswith("2."):
        raise _error(path, f"expected glTF 2.x (asset.version), got {version!r}", "/asset")
    return document


def items(document: dict[str, Any], name: str,
          path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Return the document's array ``name`` (``[]`` when absent); an error if it is not an array."""
    value = document.get(name, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise _error(path, f"expected an array of objects, got {type(value).__name__}",
                     f"/{name}")
    return value


def buffer_file(base: Path, uri: str) -> Path:
    """Return the file a relative buffer ``uri`` names, from the folder of the glTF file ``base``.

    Examples
    --------
    >>> buffer_file(Path("shots/walk.gltf"), "walk%20data.bin").as_posix()
    'shots/walk data.bin'
    """
    return base.parent / urllib.parse.unquote(uri)


def _read_buffers(path: Path, document: dict[str, Any],
                  binary: bytearray | None) -> list[Buffer]:
    buffers = []
    for index, spec in enumerate(items(document, "buffers", path)):
        where = f"/buffers/{index}"
        length = spec.get("byteLength")
        if isinstance(length, bool) or not isinstance(length, int) or length < 1:
            raise _error(path, f"expected a byteLength >= 1, got {length!r}", where)
        uri = spec.get("uri")
        if uri is None:
            if index != 0 or binary is None:
                raise _error(path, "a buffer without uri must be buffer 0 of a GLB file with "
                             "a BIN chunk", where)
            if length > len(binary) or len(binary) - length > 3:
                raise _error(path, f"byteLength {length} does not match the BIN chunk of "
                             f"{len(binary)} bytes", where)
            buffers.append(Buffer(index, binary, "glb", length, original=bytes(binary)))
            continue
        if not isinstance(uri, str):
            raise _error(path, f"expected a uri string, got {type(uri).__name__}", where)
        if uri.startswith("data:"):
            prefix = next((p for p in _DATA_PREFIXES if uri.startswith(p)), None)
            if prefix is None:
                raise _error(path, "expected a base64 data: URI of application/octet-stream "
                             "or application/gltf-buffer", where)
            try:
                data = bytearray(base64.b64decode(uri[len(prefix):], validate=True))
            except (binascii.Error, ValueError):
                raise _error(path, "the base64 data: URI does not decode", where) from None
            kind, file = "data", None
        else:
            if ":" in uri.split("/", 1)[0] or uri.startswith("/"):
                raise _error(path, f"buffer uri {uri!r} is not a relative file name; only "
                             "files beside the glTF file and data: URIs are read", where)
            file = buffer_file(path, uri)
            with open(file, "rb") as handle:
                data = bytearray(handle.read())
            kind = "file"
        if len(data) < length:
            raise _error(path, f"byteLength is {length}, the buffer holds {len(data)} bytes",
                         where)
        buffers.append(Buffer(index, data, kind, length, uri, file, bytes(data)))
    return buffers


def data_uri(buffer: Buffer) -> str:
    """Return the buffer's ``data:`` URI with its current bytes (same media type as read)."""
    assert buffer.uri is not None  # (a "data" buffer has its URI)
    prefix = buffer.uri[:buffer.uri.index(",") + 1]
    return prefix + base64.b64encode(bytes(buffer.data)).decode("ascii")


def json_text(asset: GltfAsset) -> bytes:
    """Return the JSON to write: the bytes as read, unless the document or a data: URI changed.

    A changed ``data:`` URI is replaced in the text where it appears once as written (its
    length does not change); otherwise, and when the document itself changed, the document
    is written again with :func:`json.dumps` (same keys and values, the writer's layout).
    """
    text = asset.json_bytes
    if not asset.document_changed:
        replaced = True
        for buffer in asset.buffers:
            if buffer.kind != "data" or not buffer.changed:
                continue
            old, new = cast(str, buffer.uri).encode(), data_uri(buffer).encode()
            if text.count(old) != 1:
                replaced = False
                break
            text = text.replace(old, new)
        if replaced:
            return text
    document = asset.document
    for buffer in asset.buffers:
        if buffer.kind == "data" and buffer.changed:
            document["buffers"][buffer.index]["uri"] = data_uri(buffer)
    if asset.container == "glb":
        return json.dumps(document, ensure_ascii=False, separators=(",", ":")).encode()
    return json.dumps(document, ensure_ascii=False, indent=2).encode() + b"\n"


def glb_bytes(asset: GltfAsset) -> bytes:
    """Return the GLB file to write: header, JSON chunk, BIN chunk, other chunks.

    The JSON chunk is re-padded with spaces if it changed; the BIN chunk holds the buffer's
    current bytes; any other chunk is kept as read.
    """
    text = json_text(asset)
    if text is not asset.json_bytes and text != asset.json_bytes:
        text += b" " * (-len(text) % 4)
    parts = [struct.pack("<I4s", len(text), b"JSON"), text]
    binary = next((b for b in asset.buffers if b.kind == "glb"), None)
    for offset, size, kind in asset.chunks[1:]:
        if kind == _BIN_CHUNK and binary is not None:
            parts += [struct.pack("<II", size, kind), bytes(binary.data)]
        else:
            parts.append(asset.raw[offset:offset + 8 + size])
    body = b"".join(parts)
    return struct.pack("<4sII", GLB_MAGIC, 2, 12 + len(body)) + body


def write_gltf(asset: GltfAsset, path: str | os.PathLike[str], *,
               buffer_files: dict[int, Path] | None = None,
               write_document: bool = True) -> None:
    """Write ``asset`` to ``path`` atomically (the container it was read as).

    Parameters
    ----------
    asset : GltfAsset
    path : str or os.PathLike
        The ``.gltf`` or ``.glb`` file to write.
    buffer_files : dict of int to pathlib.Path, optional
        Where to write external buffer files (``"file"`` buffers), by buffer index; each is
        written atomically before the JSON. Buffers not named are not written.
    write_document : bool, optional
        False: write only the buffer files (an in-place repair whose JSON is unchanged).

    Examples
    --------
    >>> import os, pathlib, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> path = os.path.join(folder, "a.gltf")
    >>> with open(path, "w") as file:
    ...     _ = file.write('{"asset": {"version": "2.0"}}')
    >>> write_gltf(read_gltf(path), os.path.join(folder, "b.gltf"))
    >>> pathlib.Path(folder, "b.gltf").read_text()
    '{"asset": {"version": "2.0"}}'
    """
    for index, file in (buffer_files or {}).items():
        with atomic_output(file, "wb") as out:
            out.write(bytes(asset.buffers[index].data))
    if not write_document:
        return
    data = glb_bytes(asset) if asset.container == "glb" else json_text(asset)
    with atomic_output(path, "wb") as out:
        out.write(data)
