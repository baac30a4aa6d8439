"""Malformed glTF files never crash the reader: a GltfError (or OSError), or a correct result.

Hypothesis mutates a valid synthetic GLB (bytes anywhere) and its JSON (any value replaced by
a value of another type or range); whatever comes of it, ``check_file`` and ``repair_file``
either raise :class:`GltfError` naming the file, or succeed and write a file that checks clean.
"""

from __future__ import annotations

import json
import struct

import pytest
from gltf_synth import SHORT, Asset, quantize, shepperd, spin
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eulerfilter.gltf import GltfError, check_file, repair_file


def base_asset() -> tuple[dict, bytes]:
    asset = Asset()
    times = asset.times(12)
    asset.rotation(asset.node("Hips"), asset.keys(shepperd(spin(12, 60.0))), times)
    arm = asset.keys(quantize(shepperd(spin(12, 50.0)), SHORT), SHORT)
    asset.rotation(asset.node("Arm"), arm, times)
    data = asset._finish()
    return dict(asset.doc, buffers=[{"byteLength": len(data)}]), data


DOC, DATA = base_asset()


def glb(doc: dict, data: bytes) -> bytes:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<I4s", len(text), b"JSON") + text
    body += struct.pack("<I4s", len(data), b"BIN\0") + data
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def paths(value, prefix=()):
    if isinstance(value, dict):
        for key, item in value.items():
            yield prefix + (key,)
            yield from paths(item, prefix + (key,))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield prefix + (index,)
            yield from paths(item, prefix + (index,))


PATHS = list(paths(DOC))
ODD_VALUES = st.one_of(st.none(), st.booleans(), st.integers(-3, 70000), st.text(max_size=4),
                       st.floats(allow_nan=True), st.lists(st.integers(-2, 5), max_size=3),
                       st.dictionaries(st.sampled_from(["a", "count", "uri"]), st.integers(),
                                       max_size=2))


def outcome(tmp_path, raw: bytes):
    source = tmp_path / "in.glb"
    source.write_bytes(raw)
    target = tmp_path / "out.glb"
    target.unlink(missing_ok=True)
    try:
        check_file(source)
    except GltfError as error:
        assert str(error).startswith(str(source))
        return
    report = repair_file(source, target)
    assert not check_file(target).needs_fix
    assert len(target.read_bytes()) == len(raw) or report.needs_fix


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[
    HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255)), min_size=1, max_size=6))
def test_mutated_bytes(tmp_path, edits):
    raw = bytearray(glb(DOC, DATA))
    for at, value in edits:
        raw[at % len(raw)] = value
    outcome(tmp_path, bytes(raw))


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[
    HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.sampled_from(PATHS), ODD_VALUES)
def test_mutated_json_values(tmp_path, path, value):
    doc = json.loads(json.dumps(DOC))
    where = doc
    for key in path[:-1]:
        where = where[key]
    where[path[-1]] = value
    outcome(tmp_path, glb(doc, DATA))


def test_the_base_file_is_repaired(tmp_path):
    source = tmp_path / "in.glb"
    source.write_bytes(glb(DOC, DATA))
    assert check_file(source).needs_fix
    repair_file(source, tmp_path / "out.glb")
    assert not check_file(tmp_path / "out.glb").needs_fix
