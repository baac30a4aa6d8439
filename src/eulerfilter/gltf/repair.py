r"""Sign continuity for the rotation channels of glTF 2.0 animations, written where they live.

glTF stores a node's ``rotation`` as unit quaternions ``(x, y, z, w)`` (scalar-last, as
eulerfilter's default), and ``q`` and ``-q`` are the same rotation. Between two keys whose
dot product is negative, a player that blends components (NLERP) or a slerp without the
shortest-path test goes the long way round, and a cubic spline dips through zero. Converters
that go through matrices (Shepperd's method keeps the largest component positive) flip the
sign wherever that component changes.

For every animation channel whose target path is ``rotation`` (also a
``KHR_animation_pointer`` to ``/nodes/N/rotation``):

- LINEAR and STEP: each key is negated where its dot product with the previous (already
  repaired) key is negative (:func:`eulerfilter.unflip_quat` along the keys), so every
  consecutive dot product is ``>= 0``.
- CUBICSPLINE: the output holds ``(in-tangent, value, out-tangent)`` per key; the signs are
  decided on the values, and a key's tangents flip with its value, so the Hermite segments
  between keys are the curve of the repaired values.
- Float and normalized integer components (``BYTE``, ``SHORT``; ``KHR_mesh_quantization``):
  negation is exact in the stored type (``-128`` decodes as ``-1``, as ``-127`` does, so it
  becomes ``127``). Unsigned components hold no negative component, so their consecutive
  dot products are never negative and their keys never change.
- The values are negated where the accessor stores them: in its buffer view (interleaved,
  ``byteStride``, included) or, for keys listed by a sparse accessor, in its sparse values.
  When those bytes are also read as something else (another accessor, an image, a channel
  that is not a rotation, a compressed buffer view), the file is not repaired and the error
  says why.
- Nothing else changes: each buffer keeps its length and every byte outside the negated
  values; the JSON is written as read, unless an accessor of repaired values declares
  ``min``/``max`` (they are recomputed) or an external buffer needs a new file name.

>>> import numpy as np
>>> keys = np.array([[0, 0, 0.38268343, 0.9238795], [0, 0, -0.70710677, -0.70710677]])
>>> flips, _ = key_signs(keys, "LINEAR")
>>> flips
array([False,  True])
"""

from __future__ import annotations

import os
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from ..repair import REAL_JUMP_DEG, QuatRepair, repair_quaternions
from .accessors import (
    COMPONENT_TYPES,
    Accessor,
    Layout,
    decode,
    negate_elements,
    read_accessor,
    stored_values,
)
from .container import GltfAsset, buffer_file, items, json_text, read_gltf, write_gltf
from .errors import GltfError

#: Consecutive keys whose shortest rotation is at least this many degrees are reported as
#: *wide*: the motion between them may be a spin past 180 degrees, which no pair of
#: quaternions can hold (both signs then read as a turn of at most 180): resample densely.
WIDE_STEP_DEG = 170.0
#: Interpolation modes of glTF samplers.
INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
#: File extensions of glTF files (the content decides which container is read).
GLTF_EXTENSIONS = (".gltf", ".glb")
_COMPRESSION = ("EXT_meshopt_compression", "KHR_meshopt_compression")


@dataclass(frozen=True)
class ChannelReport:
    """What the repair does to one rotation channel of one animation.

    Keys are numbered from 0 in the sampler's order (the ``input`` times are in ``times``).

    Attributes
    ----------
    name : str
        ``"<animation>/<node>"`` with the names of the file (``#i`` where one has none).
    animation, channel, sampler, node : int
        Indices in the document (``node`` is None for a channel without a target node).
    interpolation : {"LINEAR", "STEP", "CUBICSPLINE"}
    accessor : int
        The sampler's output accessor.
    component_type : str
        ``"FLOAT"``, ``"BYTE"``, ``"SHORT"``, ``"UNSIGNED_BYTE"`` or ``"UNSIGNED_SHORT"``; kept.
    keys : int
        Keys of the sampler.
    times : tuple of float
        The key times (seconds), from the input accessor.
    flip_keys : tuple of int
        Keys whose sign changes (value and, for CUBICSPLINE, both tangents).
    repaired_steps : tuple of int
        Keys ``k`` whose dot product with key ``k - 1`` was negative (the steps repaired).
    real_jumps : tuple of (int, float)
        ``(key, degrees)`` where the rotation moves more than the threshold from the key before.
    wide_steps : tuple of (int, float)
        ``(key, degrees)`` where the shortest rotation from the key before is at least
        :data:`WIDE_STEP_DEG`: a spin that a pair of quaternions may not hold (resample).
    worst_step_before, worst_step_after : float
        Degrees: the largest rotation that interpolating the stored components sweeps between
        two keys (``2 acos(p.q / |p||q|)``), before and after.
    quat : ndarray, shape (keys, 4)
        The key values as decoded, ``(x, y, z, w)`` (the repair negates ``flip_keys``). Not
        compared, not in the repr.

    Examples
    --------
    >>> import numpy as np
    >>> report = ChannelReport(name="walk/Hips", animation=0, channel=0, sampler=0, node=0,
    ...                        interpolation="LINEAR", accessor=2, component_type="FLOAT",
    ...                        keys=2, times=(0.0, 1.0), flip_keys=(1,), repaired_steps=(1,),
    ...                        real_jumps=(), wide_steps=(), worst_step_before=360.0,
    ...                        worst_step_after=0.0, quat=np.array([[0, 0, 0, 1.0]] * 2))
    >>> report.flip_keys, report.worst_step_after
    ((1,), 0.0)
    """

    name: str
    animation: int
    channel: int
    sampler: int
    node: int | None
    interpolation: str
    accessor: int
    component_type: str
    keys: int
    times: tuple[float, ...]
    flip_keys: tuple[int, ...]
    repaired_steps: tuple[int, ...]
    real_jumps: tuple[tuple[int, float], ...]
    wide_steps: tuple[tuple[int, float], ...]
    worst_step_before: float
    worst_step_after: float
    quat: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)), compare=False,
                             repr=False)


@dataclass(frozen=True)
class GltfReport:
    """The report of one glTF repair or check: one :class:`ChannelReport` per rotation channel.

    Attributes
    ----------
    file : str
        The input file.
    container : {"gltf", "glb"}
        How it was stored (and is written).
    channels : tuple of ChannelReport
        Animation by animation, channel by channel.
    threshold : float
        Degrees used for real jumps.
    output : str or None
        Where the repair was written (None for a check, or an in-place repair with nothing
        to change).
    buffer_files : tuple of str
        External buffer files written beside the output.
    moved_relative_paths : tuple of str
        Relative image URIs kept as authored although the output is in another folder: they
        now resolve from the output's folder.
    """

    file: str
    container: str
    channels: tuple[ChannelReport, ...]
    threshold: float
    output: str | None = None
    buffer_files: tuple[str, ...] = ()
    moved_relative_paths: tuple[str, ...] = ()

    @property
    def needs_fix(self) -> bool:
        """True if any key changes sign (what ``eulerfilter check`` exits 1 for)."""
        return any(c.flip_keys for c in self.channels)

    @property
    def flips(self) -> int:
        """Keys that change sign, over all channels."""
        return sum(len(c.flip_keys) for c in self.channels)


def key_signs(values: np.ndarray, interpolation: str) -> tuple[np.ndarray, np.ndarray]:
    """Which keys of a rotation sampler to negate, and the values' quaternions per key.

    Parameters
    ----------
    values : array_like, shape (n, 4)
        The sampler's output elements, decoded (floats): one per key for LINEAR and STEP,
        ``(in-tangent, value, out-tangent)`` per key for CUBICSPLINE (``3 * keys`` rows).
    interpolation : {"LINEAR", "STEP", "CUBICSPLINE"}

    Returns
    -------
    flips : ndarray of bool, shape (keys,)
        True for the keys to negate (with their tangents for CUBICSPLINE): after negating
        them, ``dot(q[k], q[k - 1]) >= 0`` for every key (:func:`eulerfilter.unflip_quat`).
    quat : ndarray, shape (keys, 4)
        The key values as given.

    Raises
    ------
    ValueError
        A key value that is not finite or is a zero quaternion (the message names the key),
        or a CUBICSPLINE output whose length is not a multiple of 3.

    Examples
    --------
    >>> flips, quat = key_signs([[0, 0, 0, 5], [0, 0, 0, 1], [0, 0, 0, 5],
    ...                          [0, 0, 0, -5], [0, 0, 0, -1], [0, 0, 0, -5]], "CUBICSPLINE")
    >>> flips.tolist(), quat[:, 3].tolist()
    ([False, True], [1.0, -1.0])
    """
    found = _key_repair(values, interpolation, None)
    return found.flips, found.before


def _key_repair(values, interpolation: str, threshold: float | None) -> QuatRepair:
    """Repair a sampler's key values with the engine (tangents left out); see key_signs."""
    values = np.asarray(values, dtype=np.float64)
    if interpolation == "CUBICSPLINE":
        if len(values) % 3:
            raise ValueError(f"expected 3 elements per key (in-tangent, value, out-tangent), "
                             f"got {len(values)}")
        quat = values[1::3]
    else:
        quat = values
    try:
        return repair_quaternions(quat, threshold=threshold)
    except ValueError as exc:
        message = str(exc).removeprefix("quat: ")
        raise ValueError(message.replace(" at index ", " at key ")) from None


@dataclass
class _Use:
    """A rotation sampler output accessor and the channels that read it."""

    accessor: Accessor
    interpolation: str
    channels: list = field(default_factory=list)  # (animation, channel, sampler, node, input)


def _obj(value) -> dict:
    """``value`` if it is a JSON object, else an empty one (the validator's business)."""
    return value if isinstance(value, dict) else {}


def _arr(value) -> list:
    """``value`` if it is a JSON array, else an empty one."""
    return value if isinstance(value, list) else []


def _index(value):
    """``value`` if it is a JSON integer (not a boolean), else None."""
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def _label(document: dict, kind: str, index) -> str:
    if index is None:
        return "?"
    entries = _arr(document.get(kind))
    name = _obj(entries[index]).get("name") if 0 <= index < len(entries) else None
    return name if isinstance(name, str) and name else f"#{index}"


def _rotation_node(channel: dict):
    """Return the node a channel rotates, or False if it does not target a node's rotation."""
    target = channel.get("target")
    if not isinstance(target, dict):
        return False
    if target.get("path") == "rotation":
        return _index(target.get("node"))
    pointer = _obj(target.get("extensions")).get("KHR_animation_pointer")
    if target.get("path") == "pointer" and isinstance(pointer, dict):
        parts = str(pointer.get("pointer", "")).split("/")
        if len(parts) == 4 and parts[0] == "" and parts[1] == "nodes" and parts[3] == "rotation":
            if parts[2].isdigit():
                return int(parts[2])
    return False


def _accessor_users(document: dict, path) -> dict[int, list[str]]:
    """Every use of every accessor outside animation samplers (mesh attributes, skins, ...)."""
    users: dict[int, list[str]] = {}

    def add(index, where):
        if _index(index) is not None:
            users.setdefault(index, []).append(where)

    for m, mesh in enumerate(items(document, "meshes", path)):
        for p, primitive in enumerate(_arr(mesh.get("primitives"))):
            primitive = _obj(primitive)
            where = f"/meshes/{m}/primitives/{p}"
            for name, index in _obj(primitive.get("attributes")).items():
                add(index, f"{where}/attributes/{name}")
            add(primitive.get("indices"), f"{where}/indices")
            for t, target in enumerate(_arr(primitive.get("targets"))):
                for name, index in _obj(target).items():
                    add(index, f"{where}/targets/{t}/{name}")
    for s, skin in enumerate(items(document, "skins", path)):
        add(skin.get("inverseBindMatrices"), f"/skins/{s}/inverseBindMatrices")
    for n, node in enumerate(items(document, "nodes", path)):
        instancing = _obj(_obj(node.get("extensions")).get("EXT_mesh_gpu_instancing"))
        for name, index in _obj(instancing.get("attributes")).items():
            add(index, f"/nodes/{n}/extensions/EXT_mesh_gpu_instancing/attributes/{name}")
    return users


def _rotation_uses(asset: GltfAsset) -> tuple[dict[int, _Use], list]:
    """Return the rotation outputs to repair, and every other sampler's accessors."""
    document, path = asset.document, asset.path
    uses: dict[int, _Use] = {}
    others: list[tuple[int, str]] = []  # (accessor, where) of samplers that are not rotations
    for a, animation in enumerate(items(document, "animations", path)):
        samplers = animation.get("samplers")
        channels = animation.get("channels")
        if not isinstance(samplers, list) or not isinstance(channels, list):
            raise GltfError("expected arrays of channels and samplers", path=str(path),
                            where=f"/animations/{a}")
        rotation_samplers: dict[int, list[tuple[int, Any]]] = {}
        for c, channel in enumerate(channels):
            where = f"/animations/{a}/channels/{c}"
            if not isinstance(channel, dict):
                raise GltfError("expected a channel object", path=str(path), where=where)
            s = channel.get("sampler")
            if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < len(samplers) or (
                    not isinstance(samplers[s], dict)):
                raise GltfError(f"sampler {s!r} does not exist in this animation", path=str(path),
                                where=where)
            node = _rotation_node(channel)
            if node is not False:
                rotation_samplers.setdefault(s, []).append((c, node))
        for s, sampler in enumerate(samplers):
            where = f"/animations/{a}/samplers/{s}"
            output, input_ = sampler.get("output"), sampler.get("input")
            if s not in rotation_samplers:
                others += [(output, where + "/output"), (input_, where + "/input")]
                continue
            interpolation = sampler.get("interpolation", "LINEAR")
            if not isinstance(interpolation, str) or interpolation not in INTERPOLATIONS:
                raise GltfError(f"expected interpolation LINEAR, STEP or CUBICSPLINE, got "
                                f"{interpolation!r}", path=str(path), where=where)
            if isinstance(output, bool) or not isinstance(output, int):
                raise GltfError(f"expected an output accessor index, got {output!r}",
                                path=str(path), where=where)
            if isinstance(input_, bool) or not isinstance(input_, int):
                raise GltfError(f"expected an input accessor index, got {input_!r}",
                                path=str(path), where=where)
            accessor = read_accessor(document, asset.buffers, output, str(path))
            _check_output(asset, accessor, where)
            use = uses.get(output)
            if use is None:
                use = uses[output] = _Use(accessor, interpolation)
            elif use.interpolation != interpolation:
                use.interpolation = "mixed"
            for c, node in rotation_samplers[s]:
                use.channels.append((a, c, s, node, input_))
    return uses, others


def _check_output(asset: GltfAsset, accessor: Accessor, where: str) -> None:
    if accessor.type != "VEC4":
        raise GltfError(f"a rotation output must be VEC4, got accessor {accessor.index} of type "
                        f"{accessor.type}", path=str(asset.path), where=where)
    name = COMPONENT_TYPES[accessor.component_type][1]
    if accessor.component_type != 5126 and (not accessor.normalized
                                            or accessor.component_type == 5125):
        raise GltfError(f"a rotation output must be FLOAT or a normalized BYTE, UNSIGNED_BYTE, "
                        f"SHORT or UNSIGNED_SHORT, got accessor {accessor.index} of "
                        f"{'' if accessor.normalized else 'non-normalized '}{name}",
                        path=str(asset.path), where=where)


def _times(asset: GltfAsset, index: int, where: str) -> np.ndarray:
    accessor = read_accessor(asset.document, asset.buffers, index, str(asset.path))
    if accessor.type != "SCALAR" or accessor.component_type != 5126:
        raise GltfError(f"a sampler input must be a SCALAR FLOAT accessor, got accessor {index} "
                        f"of {accessor.type} {COMPONENT_TYPES[accessor.component_type][1]}",
                        path=str(asset.path), where=where)
    return stored_values(asset.buffers, accessor)[:, 0].astype(np.float64)


def _in_layout(layout: Layout, positions: np.ndarray) -> np.ndarray:
    """Which buffer byte positions an accessor layout reads."""
    inside = (positions >= layout.start) & (positions < layout.end)
    return inside & ((positions - layout.start) % layout.stride < layout.size)


def _protected(asset: GltfAsset, repaired: set[int]):
    """Byte ranges read by anything but the repaired accessors: ``(layout or range, name)``."""
    document = asset.document
    accessors = items(document, "accessors", asset.path)
    read_views: set[int] = set()
    ranges = []
    for index in range(len(accessors)):
        spec = accessors[index]
        sparse = _obj(spec.get("sparse"))
        for view in (spec.get("bufferView"), _obj(sparse.get("indices")).get("bufferView"),
                     _obj(sparse.get("values")).get("bufferView")):
            view_index = _index(view)
            if view_index is not None:
                read_views.add(view_index)
        if index in repaired:
            continue
        try:
            accessor = read_accessor(document, asset.buffers, index, str(asset.path))
        except GltfError:
            continue  # an accessor we cannot read: its view counts as a whole, below
        ranges += [(layout, f"accessor {index}") for layout in accessor.layouts()]
    views = items(document, "bufferViews", asset.path)
    named = _view_references(document)
    for v, view in enumerate(views):
        if v in read_views and v not in named and not _compressed(view):
            continue
        buffer, offset, length = (_index(view.get("buffer")), _index(view.get("byteOffset", 0)),
                                  _index(view.get("byteLength", 0)))
        if None not in (buffer, offset, length):
            what = named.get(v, "read by no accessor")
            ranges.append((Layout(buffer, offset, max(length, 1), max(length, 1), 1),
                           f"bufferView {v} ({what})"))
    return ranges


def _view_references(document: dict) -> dict[int, str]:
    """Buffer views named outside ``accessors`` (images, extensions): JSON pointer of one use."""
    found: dict[int, str] = {}

    def walk(value, where):
        if isinstance(value, dict):
            view = _index(value.get("bufferView"))
            if view is not None:
                found.setdefault(view, where)
            for key, item in value.items():
                walk(item, f"{where}/{key}")
        elif isinstance(value, list):
            for index, item in enumerate(value):
                walk(item, f"{where}/{index}")

    for key, value in document.items():
        if key not in ("accessors", "bufferViews", "buffers", "animations"):
            walk(value, f"/{key}")
    return found


def _compressed(view: dict) -> bool:
    return any(name in _obj(view.get("extensions")) for name in _COMPRESSION)


def _plan(asset: GltfAsset, threshold: float, *, write: bool) -> list[ChannelReport]:
    """Work out the repair of every rotation channel; negate the keys if ``write``.

    Every channel is read and checked before any byte changes, so an error leaves the
    asset as it was.
    """
    document, path = asset.document, str(asset.path)
    uses, others = _rotation_uses(asset)
    users = _accessor_users(document, path)
    for index, where in others:
        if index in uses:
            users.setdefault(index, []).append(where)
    reports: list[ChannelReport] = []
    pending: list[tuple[Accessor, np.ndarray]] = []
    for index, use in uses.items():
        accessor = use.accessor
        where = f"/accessors/{index}"
        interpolation = use.interpolation
        if interpolation == "mixed":
            first = use.channels[0]
            raise GltfError(f"the accessor is the output of rotation samplers with different "
                            f"interpolations (animation {first[0]} and others): not repaired",
                            path=path, where=where)
        values = decode(stored_values(asset.buffers, accessor), accessor.component_type,
                        accessor.normalized)
        try:
            found = _key_repair(values, interpolation, threshold)
        except ValueError as exc:
            raise GltfError(f"rotation keys: {exc}", path=path, where=where) from None
        flips, quat = found.flips, found.before
        keys = len(quat)
        channel_times = {}
        for a, c, s, _node, input_ in use.channels:
            swhere = f"/animations/{a}/samplers/{s}"
            times = _times(asset, input_, swhere + "/input")
            if len(times) != keys:
                per = " (3 elements per key for CUBICSPLINE)" if interpolation == "CUBICSPLINE" \
                    else ""
                raise GltfError(f"the output accessor {index} has {accessor.count} elements for "
                                f"{len(times)} key times{per}", path=path, where=swhere)
            channel_times[(a, c)] = times
        if flips.any():
            if users.get(index):
                raise GltfError(f"rotation keys to negate are also read as "
                                f"{users[index][0]}: not repaired", path=path, where=where)
            elements = _elements(flips, interpolation)
            pending.append((accessor, elements))
        moves = found.moves
        repaired = np.flatnonzero(found.repaired_steps)
        jumps = tuple((int(k), float(moves[k])) for k in np.flatnonzero(found.jumps))
        wide = tuple((int(k), float(moves[k])) for k in np.flatnonzero(moves >= WIDE_STEP_DEG))
        for a, c, s, node, _input in use.channels:
            name = f"{_label(document, 'animations', a)}/{_label(document, 'nodes', node)}"
            reports.append(ChannelReport(
                name=name, animation=a, channel=c, sampler=s, node=node,
                interpolation=interpolation, accessor=index,
                component_type=COMPONENT_TYPES[accessor.component_type][1], keys=keys,
                times=tuple(channel_times[(a, c)].tolist()),
                flip_keys=tuple(np.flatnonzero(flips).tolist()),
                repaired_steps=tuple(repaired.tolist()), real_jumps=jumps, wide_steps=wide,
                worst_step_before=float(found.sweep_before.max(initial=0.0)),
                worst_step_after=float(found.sweep_after.max(initial=0.0)), quat=quat))
    if pending:
        _check_overlaps(asset, pending)
    if write:
        for accessor, elements in pending:
            negate_elements(asset.buffers, accessor, elements)
            _update_bounds(asset, accessor)
    reports.sort(key=lambda r: (r.animation, r.channel))
    return reports


def _elements(flips: np.ndarray, interpolation: str) -> np.ndarray:
    keys = np.flatnonzero(flips)
    if interpolation != "CUBICSPLINE":
        return keys
    return (3 * keys[:, None] + np.arange(3)[None, :]).ravel()


def _written_bytes(accessor: Accessor, elements: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """Per buffer, the byte positions :func:`negate_elements` writes for ``elements``."""
    out = []
    rest = elements
    if accessor.sparse_values is not None:
        indices = cast(np.ndarray, accessor.sparse_indices)  # set with the sparse values
        position = np.searchsorted(indices, elements)
        position = np.minimum(position, len(indices) - 1)
        hit = indices[position] == elements
        out.append((accessor.sparse_values.buffer,
                    accessor.sparse_values.byte_indices(position[hit]).ravel()))
        rest = elements[~hit]
    if rest.size and accessor.base is not None:
        out.append((accessor.base.buffer, accessor.base.byte_indices(rest).ravel()))
    return out


def _check_overlaps(asset: GltfAsset, pending) -> None:
    path = str(asset.path)
    for accessor, _ in pending:
        spec = asset.document["accessors"][accessor.index]
        sparse = _obj(spec.get("sparse"))
        for view in (spec.get("bufferView"), _obj(sparse.get("values")).get("bufferView")):
            if _index(view) is not None and _compressed(asset.document["bufferViews"][view]):
                raise GltfError(f"the rotation keys are in bufferView {view}, which is "
                                "compressed: not repaired", path=path,
                                where=f"/accessors/{accessor.index}")
    protected = _protected(asset, {accessor.index for accessor, _ in pending})
    seen: dict[int, list[np.ndarray]] = {}
    for accessor, elements in pending:
        where = f"/accessors/{accessor.index}"
        for buffer, positions in _written_bytes(accessor, elements):
            for layout, name in protected:
                if layout.buffer == buffer and _in_layout(layout, positions).any():
                    raise GltfError(f"rotation keys to negate share their bytes with {name}: "
                                    "not repaired", path=path, where=where)
            for other in seen.get(buffer, []):
                if np.intersect1d(other, positions).size:
                    raise GltfError("rotation keys to negate share their bytes with another "
                                    "rotation output: not repaired", path=path, where=where)
            seen.setdefault(buffer, []).append(positions)


def _update_bounds(asset: GltfAsset, accessor: Accessor) -> None:
    """Recompute a repaired accessor's declared ``min``/``max`` (stored values, per component)."""
    spec = asset.document["accessors"][accessor.index]
    if "min" not in spec and "max" not in spec:
        return
    values = stored_values(asset.buffers, accessor)
    cast = float if accessor.component_type == 5126 else int
    for key, reduce in (("min", np.min), ("max", np.max)):
        if key in spec:
            new = [cast(v) for v in reduce(values, axis=0).tolist()]
            asset.set_json_value(spec, key, new)


def _check_threshold(threshold) -> float:
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float, np.integer,
                                                                 np.floating)):
        raise TypeError(f"threshold: expected a number of degrees, got {type(threshold).__name__}")
    if not np.isfinite(threshold) or threshold <= 0:
        raise ValueError(f"threshold: expected a positive number of degrees, got {threshold!r}")
    return float(threshold)


def repair_asset(asset: GltfAsset, *, threshold: float = REAL_JUMP_DEG,
                 dry_run: bool = False) -> GltfReport:
    """Make the rotation channels of an asset read by :func:`read_gltf` sign-continuous.

    The keys are negated in the asset's buffers (in memory); write it with
    :func:`write_gltf`. All channels are read and checked before anything changes.

    Parameters
    ----------
    asset : GltfAsset
    threshold : float, optional
        Degrees: a one-key rotation change above it is reported as a real jump.
    dry_run : bool, optional
        Report only; change nothing.

    Returns
    -------
    GltfReport

    Raises
    ------
    GltfError
        A malformed animation, sampler or accessor, a zero or non-finite key, or keys that
        need negating where the bytes are also read as something else (the message says
        which, and that the file was not repaired).

    Examples
    --------
    >>> import base64, json, os, struct, tempfile
    >>> keys = struct.pack("<8f", 0, 0, 0, 1, 0, 0, -0.1, -0.995)
    >>> times = struct.pack("<2f", 0, 1)
    >>> data = keys + times
    >>> doc = {"asset": {"version": "2.0"}, "nodes": [{"name": "Lid"}],
    ...        "buffers": [{"byteLength": 40, "uri": "data:application/octet-stream;base64,"
    ...                     + base64.b64encode(data).decode()}],
    ...        "bufferViews": [{"buffer": 0, "byteLength": 32}, {"buffer": 0,
    ...                        "byteOffset": 32, "byteLength": 8}],
    ...        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 2,
    ...                       "type": "VEC4"}, {"bufferView": 1, "componentType": 5126,
    ...                       "count": 2, "type": "SCALAR", "min": [0], "max": [1]}],
    ...        "animations": [{"name": "Open", "samplers": [{"input": 1, "output": 0}],
    ...                        "channels": [{"sampler": 0, "target": {"node": 0,
    ...                                      "path": "rotation"}}]}]}
    >>> path = os.path.join(tempfile.mkdtemp(), "lid.gltf")
    >>> with open(path, "w") as file:
    ...     _ = file.write(json.dumps(doc))
    >>> asset = read_gltf(path)
    >>> report = repair_asset(asset)
    >>> report.channels[0].name, report.channels[0].flip_keys
    ('Open/Lid', (1,))
    >>> struct.unpack_from("<4f", asset.buffers[0].data, 16)[2:]
    (0.10000000149011612, 0.9950000047683716)
    """
    threshold = _check_threshold(threshold)
    if not isinstance(asset, GltfAsset):
        raise TypeError(f"asset: expected a GltfAsset, got {type(asset).__name__}")
    channels = _plan(asset, threshold, write=not dry_run)
    return GltfReport(str(asset.path), asset.container, tuple(channels), threshold)


def check_file(path: str | os.PathLike[str], *, threshold: float = REAL_JUMP_DEG) -> GltfReport:
    """Report what :func:`repair_file` would change in a ``.gltf`` or ``.glb`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The file (GLB or JSON by its content).
    threshold : float, optional
        Degrees: a one-key rotation change above it is reported as a real jump.

    Returns
    -------
    GltfReport
        ``needs_fix`` is what ``eulerfilter check`` exits 1 for.

    Raises
    ------
    OSError
        The file or one of its buffer files cannot be read.
    GltfError
        Not glTF 2.0, a malformed animation, or keys that :func:`repair_file` could not
        repair where they live.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "empty.gltf")
    >>> with open(path, "w") as file:
    ...     _ = file.write('{"asset": {"version": "2.0"}}')
    >>> report = check_file(path)
    >>> report.needs_fix, report.channels
    (False, ())
    """
    threshold = _check_threshold(threshold)
    asset = read_gltf(path)
    return GltfReport(str(path), asset.container,
                      tuple(_plan(asset, threshold, write=False)), threshold)


def _inside(folder: Path, file: Path) -> bool:
    folder = Path(os.path.normpath(os.path.abspath(folder)))
    file = Path(os.path.normpath(os.path.abspath(file)))
    return folder in file.parents


def _same(first: Path, second: Path) -> bool:
    try:
        return os.path.samefile(first, second)
    except OSError:
        return os.path.realpath(first) == os.path.realpath(second)


def _buffer_targets(asset: GltfAsset, target: Path, in_place: bool) -> dict[int, Path]:
    """Where each external buffer of the output goes; new URIs set in the document."""
    files = [b for b in asset.buffers if b.kind == "file"]
    out: dict[int, Path] = {}
    # A "file" buffer has its uri and its path.
    inputs = [cast(Path, b.path) for b in files]
    for buffer in files:
        if in_place:
            if buffer.changed:
                out[buffer.index] = cast(Path, buffer.path)
            continue
        place = buffer_file(target, cast(str, buffer.uri))
        clash = any(_same(place, p) for p in inputs) or any(_same(place, p)
                                                            for p in out.values())
        if clash or not _inside(target.parent, place) or _same(place, target):
            suffix = "" if len(files) == 1 else f"_{buffer.index}"
            name = f"{target.stem}{suffix}.bin"
            place = target.parent / name
            if any(_same(place, p) for p in inputs) or _same(place, target):
                raise GltfError(f"the output's buffer file {name} would replace an input file; "
                                "name another output", path=str(target))
            buffer_spec = asset.document["buffers"][buffer.index]
            asset.set_json_value(buffer_spec, "uri", urllib.parse.quote(name))
        out[buffer.index] = place
    return out


def _relative_images(asset: GltfAsset) -> tuple[str, ...]:
    uris = []
    for image in asset.document.get("images", []) or []:
        uri = image.get("uri") if isinstance(image, dict) else None
        if isinstance(uri, str) and not uri.startswith("data:") and ":" not in uri.split(
                "/", 1)[0] and not uri.startswith("/"):
            uris.append(uri)
    return tuple(uris)


def repair_file(path_in: str | os.PathLike[str], path_out: str | os.PathLike[str], *,
                threshold: float = REAL_JUMP_DEG) -> GltfReport:
    """Repair the rotation channels of a glTF file and write it to ``path_out`` atomically.

    ``path_out`` gets the container read (JSON ``.gltf`` or binary ``.glb``). External
    buffer files (``"uri": "scene.bin"``) are written beside the output under their own
    name; where that would replace an input file or leave the output's folder, the output's
    buffer is named ``<output stem>.bin`` instead (and its ``uri`` changes). Each file is
    written to a temporary file and renamed into place, the buffers before the JSON. The
    input is only read, unless ``path_out`` is the same file: then only what changed is
    replaced, and nothing at all when nothing changes. On any error nothing is written.

    Parameters
    ----------
    path_in, path_out : str or os.PathLike
        They may be the same file (in-place repair).
    threshold : float, optional
        Degrees: a one-key rotation change above it is reported as a real jump.

    Returns
    -------
    GltfReport
        ``output`` is ``str(path_out)`` (None for an in-place repair with nothing to
        change); ``buffer_files`` lists the buffer files written.

    Raises
    ------
    OSError
        A file cannot be read, or the output cannot be written.
    GltfError
        As for :func:`repair_asset`; also an output named ``.glb`` for a JSON glTF input,
        or ``.gltf`` for a GLB input.

    Examples
    --------
    >>> import os, pathlib, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> with open(os.path.join(folder, "a.gltf"), "w") as file:
    ...     _ = file.write('{"asset": {"version": "2.0"}}')
    >>> report = repair_file(os.path.join(folder, "a.gltf"), os.path.join(folder, "b.gltf"))
    >>> report.needs_fix, pathlib.Path(folder, "b.gltf").read_text()
    (False, '{"asset": {"version": "2.0"}}')
    """
    threshold = _check_threshold(threshold)
    source, target = Path(path_in), Path(path_out)
    asset = read_gltf(source)
    wanted = {"glb": ".gltf", "gltf": ".glb"}[asset.container]
    if target.suffix.lower() == wanted:
        kind = "GLB" if asset.container == "glb" else "JSON glTF"
        keep = ".glb" if asset.container == "glb" else ".gltf"
        raise GltfError(f"the input is {kind}, and the output keeps its container: expected "
                        f"a {keep} output, got {target.suffix}", path=str(target))
    channels = tuple(_plan(asset, threshold, write=True))
    in_place = target.exists() and _same(source, target)
    changed = asset.document_changed or any(b.changed for b in asset.buffers)
    if in_place and not changed:
        return GltfReport(str(source), asset.container, channels, threshold)
    buffers = _buffer_targets(asset, target, in_place)
    moved: tuple[str, ...] = ()
    if not in_place and not _same(source.parent, target.parent):
        moved = _relative_images(asset)
    if target.parent.is_dir():  # buffer files in sub-folders of the output's folder
        for place in buffers.values():
            if place.parent != target.parent and _inside(target.parent, place):
                place.parent.mkdir(parents=True, exist_ok=True)
    # In place, a .gltf whose JSON does not change keeps its file: only the .bin is replaced.
    unchanged = in_place and asset.container == "gltf" and json_text(asset) == asset.raw
    write_gltf(asset, target, buffer_files=buffers, write_document=not unchanged)
    return GltfReport(str(source), asset.container, channels, threshold, output=str(target),
                      buffer_files=tuple(str(p) for p in buffers.values()),
                      moved_relative_paths=moved)
