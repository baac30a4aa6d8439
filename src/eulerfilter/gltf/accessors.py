r"""glTF accessors: where each element's bytes are, read as the specification says.

An accessor is ``count`` elements of a ``type`` (``"VEC4"``: 4 components) of one
``componentType`` (5126 FLOAT, 5120 BYTE, 5121 UNSIGNED_BYTE, 5122 SHORT, 5123
UNSIGNED_SHORT, 5125 UNSIGNED_INT), at ``byteOffset`` in a buffer view, whose elements are
``byteStride`` bytes apart (tightly packed without one). A sparse accessor replaces the
elements listed in ``sparse.indices`` with ``sparse.values``. Normalized integers decode as
``max(c / 127, -1)`` (BYTE), ``max(c / 32767, -1)`` (SHORT), ``c / 255`` and ``c / 65535``.

:func:`element_view` gives a writable NumPy view of an accessor's stored elements inside the
buffer's ``bytearray`` (interleaving included), so a repair writes the values where they live.

>>> import numpy as np
>>> decode(np.array([127, -127, -128, 0], dtype=np.int8), 5120)
array([ 1., -1., -1.,  0.])
>>> negate(np.array([127, -127, -128, 0], dtype=np.int8))
array([-127,  127,  127,    0], dtype=int8)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .container import Buffer, items
from .errors import GltfError

#: componentType -> (NumPy dtype, name)
COMPONENT_TYPES: dict[int, tuple[np.dtype, str]] = {
    5120: (np.dtype("<i1"), "BYTE"),
    5121: (np.dtype("<u1"), "UNSIGNED_BYTE"),
    5122: (np.dtype("<i2"), "SHORT"),
    5123: (np.dtype("<u2"), "UNSIGNED_SHORT"),
    5125: (np.dtype("<u4"), "UNSIGNED_INT"),
    5126: (np.dtype("<f4"), "FLOAT"),
}
#: type -> number of components
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_SPARSE_INDEX_TYPES = (5121, 5123, 5125)


def element_size(type_: str, component_type: int) -> int:
    """Bytes of one element; matrix columns of 1- and 2-byte components are 4-byte aligned.

    Examples
    --------
    >>> element_size("VEC4", 5126), element_size("MAT3", 5120), element_size("MAT2", 5122)
    (16, 12, 8)
    """
    size = COMPONENT_TYPES[component_type][0].itemsize
    if type_.startswith("MAT") and size < 4:
        rows = int(type_[3])
        column = -(-rows * size // 4) * 4
        return column * rows
    return TYPE_SIZES[type_] * size


def decode(values: np.ndarray, component_type: int, normalized: bool = True) -> np.ndarray:
    """Return stored components as float64: normalized integers mapped as glTF says.

    Examples
    --------
    >>> decode(np.array([32767, -32768], dtype=np.int16), 5122)
    array([ 1., -1.])
    """
    out = np.asarray(values, dtype=np.float64)
    if component_type == 5126 or not normalized:
        return out
    scale = float(np.iinfo(COMPONENT_TYPES[component_type][0]).max)
    return np.maximum(out / scale, -1.0)


def negate(values: np.ndarray) -> np.ndarray:
    """Negate stored components exactly, in their type.

    ``-x`` for floats (the sign bit); for signed normalized integers ``-c``, the most
    negative value going to the largest (``-128`` decodes as ``-1``, as ``-127`` does, so its
    negation is ``127``).

    Examples
    --------
    >>> negate(np.array([-32768, 5, 0], dtype=np.int16))
    array([32767,    -5,     0], dtype=int16)
    >>> negate(np.array([0.5, -0.0], dtype=np.float32))
    array([-0.5,  0. ], dtype=float32)
    """
    if values.dtype.kind == "f":
        return -values
    info = np.iinfo(values.dtype)
    wide = -values.astype(np.int64)
    return np.minimum(wide, info.max).astype(values.dtype)


@dataclass(frozen=True)
class Layout:
    """Where an accessor's stored elements are: buffer, first byte, stride, size, count."""

    buffer: int
    start: int
    stride: int
    size: int
    count: int

    def byte_indices(self, elements: ArrayLike | None = None) -> np.ndarray:
        """Buffer byte offsets of the elements (all, or those listed), one row each."""
        rows = np.arange(self.count) if elements is None else np.asarray(elements)
        return (self.start + rows[:, None] * self.stride + np.arange(self.size)[None, :])

    @property
    def end(self) -> int:
        """One past the last byte of the last element."""
        return self.start + (self.count - 1) * self.stride + self.size if self.count else 0


@dataclass(frozen=True)
class Accessor:
    """An accessor read from the document: its type, and where base and sparse data are."""

    index: int
    type: str
    component_type: int
    normalized: bool
    count: int
    base: Layout | None  # None: no bufferView (zeros)
    sparse_indices: np.ndarray | None = None  # element indices, increasing
    sparse_values: Layout | None = None
    sparse_index_layout: Layout | None = None

    @property
    def dtype(self) -> np.dtype:
        """The component dtype."""
        return COMPONENT_TYPES[self.component_type][0]

    @property
    def components(self) -> int:
        """Components per element."""
        return TYPE_SIZES[self.type]

    def layouts(self) -> list[Layout]:
        """Every byte range the accessor reads (base, sparse indices, sparse values)."""
        return [x for x in (self.base, self.sparse_index_layout, self.sparse_values) if x]


def _int(spec: dict[str, Any], key: str, default: int | None = None,
         minimum: int = 0) -> int | None:
    value = spec.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        return None
    return value


def _view_layout(document: dict[str, Any], buffers: Sequence[Buffer], view_index: object,
                 offset: int, size: int, count: int, where: str, path: str, *,
                 strided: bool = True) -> Layout:
    views = items(document, "bufferViews", path)
    if (isinstance(view_index, bool) or not isinstance(view_index, int)
            or not 0 <= view_index < len(views) or not isinstance(views[view_index], dict)):
        raise GltfError(f"bufferView {view_index!r} does not exist", path=path, where=where)
    view = views[view_index]
    vwhere = f"/bufferViews/{view_index}"
    buffer = _int(view, "buffer")
    length = _int(view, "byteLength", minimum=1)
    view_offset = _int(view, "byteOffset", 0)
    if buffer is None or buffer >= len(buffers) or length is None or view_offset is None:
        raise GltfError("expected a buffer index, byteLength >= 1 and byteOffset >= 0",
                        path=path, where=vwhere)
    if view_offset + length > buffers[buffer].byte_length:
        raise GltfError(f"bytes {view_offset}-{view_offset + length} lie outside buffer "
                        f"{buffer} of {buffers[buffer].byte_length} bytes", path=path,
                        where=vwhere)
    stride = size
    if strided and "byteStride" in view:
        given = _int(view, "byteStride", minimum=4)
        if given is None or given < size or given > 252:
            raise GltfError(f"byteStride {view.get('byteStride')!r} is not a stride for "
                            f"elements of {size} bytes", path=path, where=vwhere)
        stride = given
    layout = Layout(buffer, view_offset + offset, stride, size, count)
    if count and layout.end > view_offset + length:
        raise GltfError(f"{count} elements from byte {offset} need {layout.end - view_offset} "
                        f"bytes of bufferView {view_index}, which has {length}", path=path,
                        where=where)
    return layout


def read_accessor(document: dict[str, Any], buffers: Sequence[Buffer], index: int,
                  path: str) -> Accessor:
    """Read accessor ``index`` of the document, checking it against the buffers.

    Raises
    ------
    GltfError
        The accessor does not exist, or its type, count, buffer view, byte ranges or sparse
        part are not valid glTF.
    """
    where = f"/accessors/{index}"
    accessors = items(document, "accessors", path)
    if not 0 <= index < len(accessors):
        raise GltfError("the accessor does not exist", path=path, where=where)
    spec = accessors[index]
    type_, component = spec.get("type"), _int(spec, "componentType")
    count = _int(spec, "count", minimum=1)
    if not isinstance(type_, str) or type_ not in TYPE_SIZES or (
            component not in COMPONENT_TYPES) or count is None:
        raise GltfError("expected a type, a componentType and a count >= 1", path=path,
                        where=where)
    normalized = spec.get("normalized", False) is True
    size = element_size(type_, component)
    base = None
    if "bufferView" in spec:
        offset = _int(spec, "byteOffset", 0)
        if offset is None:
            raise GltfError("expected a byteOffset >= 0", path=path, where=where)
        base = _view_layout(document, buffers, spec["bufferView"], offset, size, count, where,
                            path)
    accessor = Accessor(index, type_, component, normalized, count, base)
    sparse = spec.get("sparse")
    if sparse is None:
        return accessor
    swhere = where + "/sparse"
    if not isinstance(sparse, dict) or not isinstance(sparse.get("indices"), dict) or (
            not isinstance(sparse.get("values"), dict)):
        raise GltfError("expected count, indices and values", path=path, where=swhere)
    scount = _int(sparse, "count", minimum=1)
    ispec, vspec = sparse["indices"], sparse["values"]
    itype = _int(ispec, "componentType")
    ioffset, voffset = _int(ispec, "byteOffset", 0), _int(vspec, "byteOffset", 0)
    if scount is None or scount > count or itype not in _SPARSE_INDEX_TYPES or (
            ioffset is None or voffset is None):
        raise GltfError("expected a count up to the accessor's, an index componentType of "
                        "UNSIGNED_BYTE/SHORT/INT and byteOffsets >= 0", path=path, where=swhere)
    idtype = COMPONENT_TYPES[itype][0]
    ilayout = _view_layout(document, buffers, ispec.get("bufferView"), ioffset, idtype.itemsize,
                           scount, swhere + "/indices", path, strided=False)
    vlayout = _view_layout(document, buffers, vspec.get("bufferView"), voffset, size, scount,
                           swhere + "/values", path, strided=False)
    raw = buffers[ilayout.buffer].data
    indices = np.frombuffer(raw, dtype=idtype, count=scount, offset=ilayout.start)
    indices = indices.astype(np.int64)
    if (np.diff(indices) <= 0).any() or indices.max() >= count:
        raise GltfError("sparse indices must increase strictly and stay below the count",
                        path=path, where=swhere + "/indices")
    return Accessor(index, type_, component, normalized, count, base, indices, vlayout,
                    ilayout)


def element_view(buffers: Sequence[Buffer], layout: Layout, dtype: np.dtype,
                 components: int) -> np.ndarray:
    """Return a writable ``(count, components)`` view of the elements inside the buffer's bytes."""
    return np.ndarray((layout.count, components), dtype=dtype, buffer=buffers[layout.buffer].data,
                      offset=layout.start, strides=(layout.stride, dtype.itemsize))


def stored_values(buffers: Sequence[Buffer], accessor: Accessor) -> np.ndarray:
    """Return the accessor's elements as stored (sparse substitution applied), a copy."""
    values = np.zeros((accessor.count, accessor.components), dtype=accessor.dtype)
    if accessor.base is not None:
        values[:] = element_view(buffers, accessor.base, accessor.dtype, accessor.components)
    if accessor.sparse_values is not None:
        values[accessor.sparse_indices] = element_view(buffers, accessor.sparse_values,
                                                       accessor.dtype, accessor.components)
    return values


def negate_elements(buffers: Sequence[Buffer], accessor: Accessor,
                    elements: np.ndarray) -> dict[int, np.ndarray]:
    """Negate the listed elements where they are stored (sparse values or the base view).

    Elements of an accessor without ``bufferView`` that no sparse value replaces are zeros,
    and stay so.

    Returns, per buffer index, the byte offsets written.
    """
    written: dict[int, list[np.ndarray]] = {}
    elements = np.asarray(elements, dtype=np.int64)
    targets = []
    sparse = accessor.sparse_indices  # (set together with sparse_values)
    if accessor.sparse_values is not None and sparse is not None:
        position = np.searchsorted(sparse, elements)
        position = np.minimum(position, len(sparse) - 1)
        in_sparse = sparse[position] == elements
        targets.append((accessor.sparse_values, position[in_sparse]))
        elements = elements[~in_sparse]
    if elements.size and accessor.base is not None:
        # (Without a bufferView the other elements are zeros: their negation changes nothing.)
        targets.append((accessor.base, elements))
    for layout, rows in targets:
        if not rows.size:
            continue
        view = element_view(buffers, layout, accessor.dtype, accessor.components)
        view[rows] = negate(view[rows])
        written.setdefault(layout.buffer, []).append(layout.byte_indices(rows).ravel())
    return {b: np.concatenate(parts) for b, parts in written.items()}
