"""Synthetic glTF 2.0 files for the tests: built in code, byte by byte, never copied.

:class:`Asset` collects buffer views and accessors in one binary buffer (4-byte aligned)
and writes it as ``.glb``, as ``.gltf`` with a ``.bin`` beside it, or as ``.gltf`` with a
base64 ``data:`` URI. Rotation keys come from :func:`spin` (a smooth turn) and are re-signed
as a matrix-based converter would (:func:`shepperd`: the largest component positive).
"""

from __future__ import annotations

import base64
import json
import struct
import urllib.parse
from pathlib import Path

import numpy as np

FLOAT, BYTE, UNSIGNED_BYTE, SHORT, UNSIGNED_SHORT = 5126, 5120, 5121, 5122, 5123
DTYPES = {FLOAT: "<f4", BYTE: "<i1", UNSIGNED_BYTE: "<u1", SHORT: "<i2", UNSIGNED_SHORT: "<u2"}


def spin(keys: int, degrees_per_key: float = 20.0, axis=(0.0, 0.3, 1.0)) -> np.ndarray:
    """Unit quaternions (x, y, z, w) turning about ``axis``, sign-continuous, float64."""
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    half = np.deg2rad(degrees_per_key) * np.arange(keys) / 2.0
    return np.column_stack([np.sin(half)[:, None] * axis, np.cos(half)])


def shepperd(quat: np.ndarray) -> np.ndarray:
    """Each quaternion signed with its largest-magnitude component positive."""
    biggest = np.abs(quat).argmax(axis=1)
    sign = np.sign(quat[np.arange(len(quat)), biggest])
    return quat * sign[:, None]


def quantize(quat: np.ndarray, component: int) -> np.ndarray:
    """Normalized integers for ``quat`` (round to nearest), as KHR_mesh_quantization stores."""
    if component == FLOAT:
        return quat.astype(np.float32)
    info = np.iinfo(np.dtype(DTYPES[component]))
    return np.clip(np.round(quat * info.max), info.min, info.max).astype(DTYPES[component])


def cubic(values: np.ndarray, tangent_scale: float = 0.1) -> np.ndarray:
    """CUBICSPLINE output: ``(in-tangent, value, out-tangent)`` per key, tangents from
    central differences of the values as given (signs included)."""
    diff = np.gradient(values, axis=0) * tangent_scale
    return np.stack([diff, values, diff], axis=1).reshape(-1, 4)


class Asset:
    """A glTF document under construction with one binary buffer."""

    def __init__(self):
        self.bin = bytearray()
        self.doc: dict = {"asset": {"version": "2.0", "generator": "eulerfilter tests"},
                          "scene": 0, "scenes": [{"nodes": []}], "nodes": [],
                          "bufferViews": [], "accessors": []}

    def view(self, data: bytes, *, stride: int | None = None, target: int | None = None) -> int:
        self.bin += b"\0" * (-len(self.bin) % 4)
        spec = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if spec["byteOffset"] == 0:
            del spec["byteOffset"]
        if stride is not None:
            spec["byteStride"] = stride
        if target is not None:
            spec["target"] = target
        self.bin += data
        self.doc["bufferViews"].append(spec)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, view: int | None, component: int, count: int, type_: str, *,
                 offset: int = 0, normalized: bool = False, bounds: np.ndarray | None = None,
                 sparse: dict | None = None) -> int:
        spec = {"componentType": component, "count": count, "type": type_}
        if view is not None:
            spec["bufferView"] = view
        if offset:
            spec["byteOffset"] = offset
        if normalized:
            spec["normalized"] = True
        if bounds is not None:
            cast = float if component == FLOAT else int
            spec["min"] = [cast(v) for v in bounds.min(axis=0)]
            spec["max"] = [cast(v) for v in bounds.max(axis=0)]
        if sparse is not None:
            spec["sparse"] = sparse
        self.doc["accessors"].append(spec)
        return len(self.doc["accessors"]) - 1

    def times(self, keys: int, step: float = 1 / 30) -> int:
        times = (np.arange(keys) * step).astype(np.float32)
        view = self.view(times.tobytes())
        return self.accessor(view, FLOAT, keys, "SCALAR", bounds=times[:, None])

    def node(self, name: str) -> int:
        self.doc["nodes"].append({"name": name})
        index = len(self.doc["nodes"]) - 1
        self.doc["scenes"][0]["nodes"].append(index)
        return index

    def rotation(self, node: int, output: int, input_: int, interpolation: str = "LINEAR",
                 animation: str = "Take") -> None:
        animations = self.doc.setdefault("animations", [])
        found = [a for a in animations if a.get("name") == animation]
        if not found:
            animations.append({"name": animation, "samplers": [], "channels": []})
            found = animations[-1:]
        anim = found[0]
        sampler = {"input": input_, "output": output}
        if interpolation != "LINEAR":
            sampler["interpolation"] = interpolation
        anim["samplers"].append(sampler)
        anim["channels"].append({"sampler": len(anim["samplers"]) - 1,
                                 "target": {"node": node, "path": "rotation"}})

    def keys(self, stored: np.ndarray, component: int = FLOAT, *, bounds: bool = False) -> int:
        """A tightly packed VEC4 accessor of already stored values."""
        stored = np.ascontiguousarray(stored.astype(DTYPES[component]))
        view = self.view(stored.tobytes())
        return self.accessor(view, component, len(stored), "VEC4",
                             normalized=component != FLOAT,
                             bounds=stored if bounds else None)

    def _finish(self) -> bytes:
        self.bin += b"\0" * (-len(self.bin) % 4)
        return bytes(self.bin)

    def write_glb(self, path: Path) -> Path:
        data = self._finish()
        doc = dict(self.doc, buffers=[{"byteLength": len(data)}])
        text = json.dumps(doc, separators=(",", ":")).encode()
        text += b" " * (-len(text) % 4)
        body = struct.pack("<I4s", len(text), b"JSON") + text
        body += struct.pack("<I4s", len(data), b"BIN\0") + data
        path.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)
        return path

    def write_gltf(self, path: Path, *, embed: bool = False) -> Path:
        data = self._finish()
        if embed:
            uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
        else:
            uri = path.stem + ".bin"
            (path.parent / uri).write_bytes(data)
        doc = dict(self.doc, buffers=[{"byteLength": len(data), "uri": uri}])
        path.write_text(json.dumps(doc, indent=2))
        return path


def simple(path: Path, stored: np.ndarray, *, component: int = FLOAT, interpolation="LINEAR",
           container: str = "glb", bounds: bool = False) -> Path:
    """One node, one rotation channel with the given stored output elements."""
    asset = Asset()
    node = asset.node("Hips")
    keys = len(stored) // 3 if interpolation == "CUBICSPLINE" else len(stored)
    asset.rotation(node, asset.keys(stored, component, bounds=bounds), asset.times(keys),
                   interpolation)
    if container == "glb":
        return asset.write_glb(path)
    return asset.write_gltf(path, embed=container == "data")


def load(path: Path) -> tuple[dict, list[bytes]]:
    """The document and buffers of a glTF file, read independently of eulerfilter."""
    raw = Path(path).read_bytes()
    binary = None
    if raw[:4] == b"glTF":
        size = struct.unpack_from("<I", raw, 12)[0]
        doc = json.loads(raw[20:20 + size])
        offset = 20 + size
        if offset < len(raw):
            bin_size = struct.unpack_from("<I", raw, offset)[0]
            binary = raw[offset + 8:offset + 8 + bin_size]
    else:
        doc = json.loads(raw)
    buffers = []
    for spec in doc.get("buffers", []):
        uri = spec.get("uri")
        if uri is None:
            buffers.append(binary)
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            buffers.append((Path(path).parent / urllib.parse.unquote(uri)).read_bytes())
    return doc, buffers


def elements(path: Path, index: int) -> np.ndarray:
    """Accessor ``index`` of a file as stored (sparse applied): (count, components)."""
    doc, buffers = load(path)
    spec = doc["accessors"][index]
    width = {"SCALAR": 1, "VEC4": 4}[spec["type"]]
    dtype = np.dtype(DTYPES[spec["componentType"]])
    out = np.zeros((spec["count"], width), dtype=dtype)
    if "bufferView" in spec:
        view = doc["bufferViews"][spec["bufferView"]]
        stride = view.get("byteStride", width * dtype.itemsize)
        start = view.get("byteOffset", 0) + spec.get("byteOffset", 0)
        data = buffers[view["buffer"]]
        for row in range(spec["count"]):
            at = start + row * stride
            out[row] = np.frombuffer(data, dtype=dtype, count=width, offset=at)
    sparse = spec.get("sparse")
    if sparse:
        iview = doc["bufferViews"][sparse["indices"]["bufferView"]]
        vview = doc["bufferViews"][sparse["values"]["bufferView"]]
        idx = np.frombuffer(buffers[iview["buffer"]], dtype=DTYPES[sparse["indices"][
            "componentType"]], count=sparse["count"], offset=iview.get("byteOffset", 0)
            + sparse["indices"].get("byteOffset", 0))
        vals = np.frombuffer(buffers[vview["buffer"]], dtype=dtype, count=sparse["count"] * width,
                             offset=vview.get("byteOffset", 0)
                             + sparse["values"].get("byteOffset", 0)).reshape(-1, width)
        out[idx.astype(np.int64)] = vals
    return out


def decoded(values: np.ndarray) -> np.ndarray:
    """Normalized integers as the glTF specification maps them; floats as float64."""
    if values.dtype.kind == "f":
        return values.astype(np.float64)
    info = np.iinfo(values.dtype)
    return np.maximum(values / info.max, -1.0)
