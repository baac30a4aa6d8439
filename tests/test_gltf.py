"""eulerfilter.gltf: glTF 2.0 rotation channels made sign-continuous, every other byte kept.

The files are synthetic (tests/gltf_synth.py builds them byte by byte) and are read back by
an independent reader there, not by eulerfilter's.
"""

from __future__ import annotations

import json
import os
import struct

import numpy as np
import pytest
from gltf_synth import (
    BYTE,
    FLOAT,
    SHORT,
    UNSIGNED_BYTE,
    Asset,
    cubic,
    decoded,
    elements,
    load,
    quantize,
    shepperd,
    simple,
    spin,
)

from eulerfilter.commands.report import summarize_gltf
from eulerfilter.gltf import GltfError, check_file, key_signs, read_gltf, repair_file

CONTAINERS = ["glb", "gltf", "data"]
INTERPOLATIONS = ["LINEAR", "STEP", "CUBICSPLINE"]
COMPONENTS = {"FLOAT": FLOAT, "BYTE": BYTE, "SHORT": SHORT}


def flipped_keys(keys: int = 40, degrees: float | None = None) -> np.ndarray:
    """A smooth spin re-signed as a matrix-based converter would: sign flips in it."""
    if degrees is None:  # turn far enough for the largest component to change sign
        degrees = min(60.0, 800.0 / keys)
    quat = shepperd(spin(keys, degrees))
    assert (np.sum(quat[1:] * quat[:-1], axis=1) < 0).sum() >= 1  # the test means something
    return quat


def suffix(container: str) -> str:
    return ".glb" if container == "glb" else ".gltf"


def stored_for(quat: np.ndarray, component: int, interpolation: str) -> np.ndarray:
    values = quantize(quat, component)
    if interpolation == "CUBICSPLINE":
        tangents = quantize(np.gradient(quat, axis=0) * 0.1, component)
        values = np.stack([tangents, values, tangents], axis=1).reshape(-1, 4)
    return values


def key_values(stored: np.ndarray, interpolation: str) -> np.ndarray:
    return stored[1::3] if interpolation == "CUBICSPLINE" else stored


# -- the repair: signs, exact negation, tangents, nothing else -------------------------------

@pytest.mark.parametrize("container", CONTAINERS)
@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("component", COMPONENTS.values(), ids=COMPONENTS.keys())
def test_repair_makes_keys_sign_continuous_and_negates_exactly(tmp_path, container,
                                                               interpolation, component):
    stored = stored_for(flipped_keys(), component, interpolation)
    source = simple(tmp_path / ("in" + suffix(container)), stored, component=component,
                    interpolation=interpolation, container=container)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    target = out_dir / ("out" + suffix(container))
    report = repair_file(source, target)
    assert report.needs_fix and report.output == str(target)
    after = elements(target, 0)
    assert after.dtype == stored.dtype and after.shape == stored.shape
    values = decoded(key_values(after, interpolation))
    dots = np.sum(values[1:] * values[:-1], axis=1)
    assert (dots >= 0).all()
    # Each element is the stored one or its exact negation (the rotation is kept exactly);
    # for CUBICSPLINE the tangents go with their value.
    flips = np.zeros(len(values), dtype=bool)
    flips[list(report.channels[0].flip_keys)] = True
    per_element = np.repeat(flips, 3) if interpolation == "CUBICSPLINE" else flips
    expected = stored.copy()
    if component == FLOAT:
        expected[per_element] = -expected[per_element]
    else:
        wide = -expected[per_element].astype(np.int64)
        expected[per_element] = np.minimum(wide, np.iinfo(stored.dtype).max)
    np.testing.assert_array_equal(after, expected)
    rotations_before = decoded(key_values(stored, interpolation))
    rotations_after = values * np.where(flips, -1, 1)[:, None]
    np.testing.assert_allclose(rotations_after, rotations_before, rtol=0, atol=1e-6)


@pytest.mark.parametrize("container", CONTAINERS)
def test_only_rotation_bytes_change_and_json_is_kept(tmp_path, container):
    asset = Asset()
    hips, arm = asset.node("Hips"), asset.node("Arm")
    times = asset.times(40)
    asset.rotation(hips, asset.keys(flipped_keys()), times)
    translation = asset.accessor(asset.view(np.arange(120, dtype="<f4").tobytes()), FLOAT, 40,
                                 "VEC3")
    asset.doc["animations"][0]["samplers"].append({"input": times, "output": translation})
    asset.doc["animations"][0]["channels"].append(
        {"sampler": 1, "target": {"node": arm, "path": "translation"}})
    asset.view(b"\x89PNG not really an image....")  # bytes no accessor reads
    source = (asset.write_glb if container == "glb" else
              lambda p: asset.write_gltf(p, embed=container == "data"))(
        tmp_path / ("in" + suffix(container)))
    (tmp_path / "out").mkdir()
    target = tmp_path / "out" / ("out" + suffix(container))
    repair_file(source, target)
    doc_in, [bin_in] = load(source)
    doc_out, [bin_out] = load(target)
    if container == "data":
        doc_in["buffers"][0].pop("uri"), doc_out["buffers"][0].pop("uri")
    assert doc_out == doc_in
    assert len(bin_out) == len(bin_in)
    rotation_view = doc_in["bufferViews"][doc_in["accessors"][1]["bufferView"]]
    start = rotation_view.get("byteOffset", 0)
    end = start + rotation_view["byteLength"]
    assert bin_out[:start] == bin_in[:start] and bin_out[end:] == bin_in[end:]
    assert bin_out[start:end] != bin_in[start:end]
    if container != "data":  # the JSON text itself is untouched
        raw_in, raw_out = source.read_bytes(), target.read_bytes()
        assert (raw_out == raw_in) if container == "gltf" else (raw_out[:20] == raw_in[:20])


@pytest.mark.parametrize("container", CONTAINERS)
def test_nothing_to_repair_gives_byte_identical_files(tmp_path, container):
    source = simple(tmp_path / ("in" + suffix(container)), spin(30).astype("<f4"),
                    container=container)
    (tmp_path / "out").mkdir()
    target = tmp_path / "out" / source.name
    report = repair_file(source, target)
    assert not report.needs_fix
    assert target.read_bytes() == source.read_bytes()
    if container == "gltf":
        assert (tmp_path / "out" / "in.bin").read_bytes() == (tmp_path / "in.bin").read_bytes()


def test_in_place_with_nothing_to_repair_writes_nothing(tmp_path):
    source = simple(tmp_path / "a.glb", spin(10).astype("<f4"))
    before = os.stat(source)
    report = repair_file(source, source)
    assert report.output is None
    after = os.stat(source)
    assert (after.st_ino, after.st_mtime_ns) == (before.st_ino, before.st_mtime_ns)


def test_in_place_repairs_gltf_and_its_bin(tmp_path):
    source = simple(tmp_path / "a.gltf", flipped_keys().astype("<f4"), container="gltf")
    text, inode = source.read_bytes(), os.stat(source).st_ino
    repair_file(source, source)
    # Only the .bin holds rotation values: the .gltf file itself is not rewritten.
    assert source.read_bytes() == text and os.stat(source).st_ino == inode
    values = decoded(elements(source, 0))
    assert (np.sum(values[1:] * values[:-1], axis=1) >= 0).all()
    assert check_file(source).needs_fix is False


def test_output_beside_input_gets_its_own_bin(tmp_path):
    source = simple(tmp_path / "a.gltf", flipped_keys().astype("<f4"), container="gltf")
    original_bin = (tmp_path / "a.bin").read_bytes()
    report = repair_file(source, tmp_path / "b.gltf")
    assert (tmp_path / "a.bin").read_bytes() == original_bin  # the input is only read
    doc, _ = load(tmp_path / "b.gltf")
    assert doc["buffers"][0]["uri"] == "b.bin"
    assert report.buffer_files == (str(tmp_path / "b.bin"),)
    assert not check_file(tmp_path / "b.gltf").needs_fix


def test_cubicspline_tangents_flip_with_their_value(tmp_path):
    # The author's curve is smooth; a converter re-signed each key with its tangents.
    smooth = spin(20, 40.0)
    signs = np.sign(np.sum(shepperd(smooth) * smooth, axis=1))
    assert (signs < 0).any() and (signs > 0).any()
    stored = (cubic(smooth).reshape(-1, 3, 4) * signs[:, None, None]).reshape(-1, 4)
    stored = stored.astype("<f4")
    source = simple(tmp_path / "a.glb", stored, interpolation="CUBICSPLINE")
    repair_file(source, tmp_path / "b.glb")
    after = elements(tmp_path / "b.glb", 0).reshape(-1, 3, 4)
    before = stored.reshape(-1, 3, 4)
    sign = np.sign(after[:, 1, 3] * before[:, 1, 3])
    np.testing.assert_array_equal(after, before * sign[:, None, None])
    assert (sign < 0).any()
    # The Hermite segment between keys stays away from zero once the signs agree.
    values, tangents_out, tangents_in = after[:, 1], after[:, 2], after[:, 0]
    t = np.linspace(0, 1, 11)[:, None, None]
    p0, m0, p1, m1 = values[:-1], tangents_out[:-1], values[1:], tangents_in[1:]
    curve = ((2 * t**3 - 3 * t**2 + 1) * p0 + (t**3 - 2 * t**2 + t) * m0
             + (-2 * t**3 + 3 * t**2) * p1 + (t**3 - t**2) * m1)
    assert np.linalg.norm(curve, axis=-1).min() > 0.9


def test_min_and_max_follow_the_negated_values(tmp_path):
    source = simple(tmp_path / "a.glb", flipped_keys().astype("<f4"), bounds=True)
    repair_file(source, tmp_path / "b.glb")
    doc, _ = load(tmp_path / "b.glb")
    values = elements(tmp_path / "b.glb", 0)
    assert doc["accessors"][0]["min"] == [float(v) for v in values.min(axis=0)]
    assert doc["accessors"][0]["max"] == [float(v) for v in values.max(axis=0)]


def test_byte_minus_128_negates_to_127():
    flips, _ = key_signs(np.array([[0, 0, 0, 1.0], [0, 0, 0, -1.0]]), "LINEAR")
    assert flips.tolist() == [False, True]
    from eulerfilter.gltf import negate
    np.testing.assert_array_equal(negate(np.array([-128, -127, 0, 127], dtype=np.int8)),
                                  [127, 127, 0, -127])


def test_interleaved_rotation_keys_repaired_where_they_live(tmp_path):
    asset = Asset()
    hips, arm = asset.node("Hips"), asset.node("Arm")
    first, second = flipped_keys(20).astype("<f4"), flipped_keys(20, 31.0).astype("<f4")
    interleaved = np.hstack([first, second])  # 32-byte elements, two accessors in one view
    view = asset.view(interleaved.tobytes(), stride=32)
    a = asset.accessor(view, FLOAT, 20, "VEC4", normalized=False)
    b = asset.accessor(view, FLOAT, 20, "VEC4", offset=16)
    times = asset.times(20)
    asset.rotation(hips, a, times)
    asset.rotation(arm, b, times)
    source = asset.write_glb(tmp_path / "a.glb")
    report = repair_file(source, tmp_path / "b.glb")
    assert [bool(c.flip_keys) for c in report.channels] == [True, True]
    for index, stored in ((a, first), (b, second)):
        values = elements(tmp_path / "b.glb", index)
        assert (np.sum(values[1:] * values[:-1], axis=1) >= 0).all()
        np.testing.assert_array_equal(np.abs(values), np.abs(stored))


def test_sparse_keys_are_negated_in_the_sparse_values(tmp_path):
    asset = Asset()
    node = asset.node("Hips")
    base = spin(20).astype("<f4")
    replaced = np.array([5, 6, 12], dtype="<u2")
    values = (-base[replaced]).astype("<f4")  # the substituted keys carry the wrong sign
    base_view = asset.view(base.tobytes())
    index_view = asset.view(replaced.tobytes())
    value_view = asset.view(values.tobytes())
    sparse = {"count": 3, "indices": {"bufferView": index_view, "componentType": 5123},
              "values": {"bufferView": value_view}}
    output = asset.accessor(base_view, FLOAT, 20, "VEC4", sparse=sparse)
    asset.rotation(node, output, asset.times(20))
    source = asset.write_glb(tmp_path / "a.glb")
    report = repair_file(source, tmp_path / "b.glb")
    assert report.channels[0].flip_keys == (5, 6, 12)
    np.testing.assert_array_equal(elements(tmp_path / "b.glb", output), base)
    doc, [data] = load(tmp_path / "b.glb")
    _, [data_in] = load(source)
    start = doc["bufferViews"][value_view].get("byteOffset", 0)
    assert data[:start] == data_in[:start]  # the base view is untouched


def test_accessor_shared_by_two_rotation_channels_is_repaired_once(tmp_path):
    asset = Asset()
    output = asset.keys(flipped_keys())
    times = asset.times(40)
    asset.rotation(asset.node("Hips"), output, times)
    asset.rotation(asset.node("Spine"), output, times, animation="Other")
    source = asset.write_glb(tmp_path / "a.glb")
    report = repair_file(source, tmp_path / "b.glb")
    assert [c.name for c in report.channels] == ["Take/Hips", "Other/Spine"]
    assert report.channels[0].flip_keys == report.channels[1].flip_keys != ()
    values = elements(tmp_path / "b.glb", output)
    assert (np.sum(values[1:] * values[:-1], axis=1) >= 0).all()


# -- what cannot be repaired where it lives: a clear error, nothing written -------------------

def shared_with_mesh(tmp_path):
    asset = Asset()
    output = asset.keys(flipped_keys(12))
    position = asset.accessor(asset.view(np.zeros((12, 3), "<f4").tobytes()), FLOAT, 12, "VEC3",
                              bounds=np.zeros((12, 3)))
    asset.doc["meshes"] = [{"primitives": [{"attributes": {"POSITION": position,
                                                           "COLOR_0": output}}]}]
    asset.rotation(asset.node("Hips"), output, asset.times(12))
    return asset.write_glb(tmp_path / "a.glb")


def overlapping_accessor(tmp_path):
    asset = Asset()
    keys = flipped_keys(12).astype("<f4")
    view = asset.view(keys.tobytes())
    output = asset.accessor(view, FLOAT, 12, "VEC4")
    asset.accessor(view, FLOAT, 12, "VEC4")  # another accessor reading the same bytes
    asset.rotation(asset.node("Hips"), output, asset.times(12))
    return asset.write_glb(tmp_path / "a.glb")


def image_bytes(tmp_path):
    asset = Asset()
    keys = flipped_keys(12).astype("<f4")
    view = asset.view(keys.tobytes())
    output = asset.accessor(view, FLOAT, 12, "VEC4")
    asset.doc["images"] = [{"bufferView": view, "mimeType": "image/png"}]
    asset.rotation(asset.node("Hips"), output, asset.times(12))
    return asset.write_glb(tmp_path / "a.glb")


@pytest.mark.parametrize(("build", "words"), [
    (shared_with_mesh, "also read as /meshes/0/primitives/0/attributes/COLOR_0"),
    (overlapping_accessor, "share their bytes with accessor 1"),
    (image_bytes, "share their bytes with bufferView 0 (/images/0)"),
])
def test_keys_that_live_in_shared_bytes_are_refused(tmp_path, build, words):
    source = build(tmp_path)
    with pytest.raises(GltfError, match="not repaired") as caught:
        repair_file(source, tmp_path / "b.glb")
    assert words in str(caught.value) and str(caught.value).startswith(str(source))
    assert not (tmp_path / "b.glb").exists()
    with pytest.raises(GltfError, match="not repaired"):
        check_file(source)


def malformed(tmp_path, case):
    good = simple(tmp_path / "good.glb", flipped_keys(6).astype("<f4"))
    raw = good.read_bytes()
    doc, [data] = load(good)
    if case == "truncated":
        path = tmp_path / "a.glb"
        path.write_bytes(raw[:-7])
        return path
    if case == "json":
        path = tmp_path / "a.gltf"
        path.write_text('{"asset": {"version": "2.0"}, "nodes": [}')
        return path
    if case == "version":
        doc["asset"]["version"] = "1.0"
    if case == "zero":
        data = data[:16] + bytes(16) + data[32:]
    if case == "count":
        doc["accessors"][1]["count"] = 5
        doc["accessors"][1]["max"] = [float(4 / 30)]
    if case == "type":
        doc["accessors"][0]["type"] = "VEC3"
    if case == "range":
        doc["bufferViews"][0]["byteLength"] = 4000
    if case == "missing":
        doc["animations"][0]["samplers"][0]["output"] = 9
    if case == "unsigned":
        doc["accessors"][0]["componentType"] = UNSIGNED_BYTE
    if case == "bin":
        path = tmp_path / "a.gltf"
        doc["buffers"][0]["uri"] = "gone.bin"
        path.write_text(json.dumps(doc))
        return path
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(data),
                                                                         b"BIN\0") + data
    path = tmp_path / "a.glb"
    path.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)
    return path


@pytest.mark.parametrize(("case", "words"), [
    ("truncated", "the GLB header says"),
    ("json", "the JSON does not parse: line 1"),
    ("version", "expected glTF 2.x (asset.version), got '1.0'"),
    ("zero", "/accessors/0: rotation keys: expected a quaternion with norm > 0, got a zero "
             "quaternion at key 1"),
    ("count", "the output accessor 0 has 6 elements for 5 key times"),
    ("type", "a rotation output must be VEC4, got accessor 0 of type VEC3"),
    ("range", "lie outside buffer 0"),
    ("missing", "/accessors/9: the accessor does not exist"),
    ("unsigned", "a rotation output must be FLOAT or a normalized"),
])
def test_malformed_files_give_errors_naming_the_problem(tmp_path, case, words):
    path = malformed(tmp_path, case)
    with pytest.raises(GltfError) as caught:
        check_file(path)
    assert words in str(caught.value)
    assert str(caught.value).startswith(str(path))
    with pytest.raises(GltfError):
        repair_file(path, tmp_path / ("out" + path.suffix))
    assert not (tmp_path / ("out" + path.suffix)).exists()


def test_missing_buffer_file_is_an_os_error_naming_it(tmp_path):
    path = malformed(tmp_path, "bin")
    with pytest.raises(FileNotFoundError) as caught:
        read_gltf(path)
    assert caught.value.filename == str(tmp_path / "gone.bin")


def test_output_keeps_the_container(tmp_path):
    source = simple(tmp_path / "a.glb", flipped_keys(6).astype("<f4"))
    with pytest.raises(GltfError, match="expected a .glb output, got .gltf"):
        repair_file(source, tmp_path / "b.gltf")


# -- the report -------------------------------------------------------------------------------

def test_check_reports_flips_per_animation_and_node_and_wide_steps(tmp_path):
    asset = Asset()
    times = asset.times(8)
    asset.rotation(asset.node("Hips"), asset.keys(flipped_keys(8)), times, animation="Walk")
    # About one axis: 10 degrees a key, but 175 degrees from key 3 to key 4.
    angles = np.deg2rad(np.array([0, 10, 20, 30, 205, 215, 225, 235])) / 2
    wide = np.column_stack([np.zeros(8), np.zeros(8), np.sin(angles), np.cos(angles)])
    asset.rotation(asset.node("Head"), asset.keys(wide), times, animation="Walk")
    source = asset.write_glb(tmp_path / "a.glb")
    report = check_file(source)
    hips, head = report.channels
    assert hips.name == "Walk/Hips" and hips.flip_keys and hips.node == 0
    assert head.name == "Walk/Head" and [k for k, _ in head.wide_steps] == [4]
    assert [k for k, _ in head.real_jumps] == [4]
    summary = summarize_gltf(report, report.file).to_json()
    assert summary["format"] == "gltf" and summary["flips"] == len(hips.flip_keys)


def test_animation_pointer_to_a_node_rotation_is_repaired(tmp_path):
    asset = Asset()
    asset.node("Hips")
    output = asset.keys(flipped_keys(20))
    asset.doc["animations"] = [{"samplers": [{"input": asset.times(20), "output": output}],
                                "channels": [{"sampler": 0, "target": {
                                    "path": "pointer", "extensions": {"KHR_animation_pointer": {
                                        "pointer": "/nodes/0/rotation"}}}}]}]
    asset.doc["extensionsUsed"] = ["KHR_animation_pointer"]
    source = asset.write_glb(tmp_path / "a.glb")
    report = repair_file(source, tmp_path / "b.glb")
    assert report.channels[0].name == "#0/Hips" and report.channels[0].flip_keys
    values = elements(tmp_path / "b.glb", output)
    assert (np.sum(values[1:] * values[:-1], axis=1) >= 0).all()


def test_channels_that_are_not_rotations_are_left_alone(tmp_path):
    asset = Asset()
    node = asset.node("Hips")
    weights = asset.keys(flipped_keys(20))  # a VEC4 that is not a rotation
    asset.doc["animations"] = [{"samplers": [{"input": asset.times(20), "output": weights}],
                                "channels": [{"sampler": 0, "target": {"node": node,
                                                                       "path": "scale"}}]}]
    source = asset.write_glb(tmp_path / "a.glb")
    report = repair_file(source, tmp_path / "b.glb")
    assert report.channels == () and (tmp_path / "b.glb").read_bytes() == source.read_bytes()


def test_buffer_in_a_sub_folder_goes_to_the_same_sub_folder_of_the_output(tmp_path):
    source = simple(tmp_path / "a.gltf", flipped_keys().astype("<f4"), container="gltf")
    (tmp_path / "bins").mkdir()
    (tmp_path / "a.bin").rename(tmp_path / "bins" / "a data.bin")
    doc = json.loads(source.read_text())
    doc["buffers"][0]["uri"] = "bins/a%20data.bin"
    source.write_text(json.dumps(doc))
    (tmp_path / "out").mkdir()
    repair_file(source, tmp_path / "out" / "a.gltf")
    assert (tmp_path / "out" / "bins" / "a data.bin").is_file()
    assert json.loads((tmp_path / "out" / "a.gltf").read_text()) == doc
    values = decoded(elements(tmp_path / "out" / "a.gltf", 0))
    assert (np.sum(values[1:] * values[:-1], axis=1) >= 0).all()


def test_buffer_outside_the_output_folder_is_renamed_beside_it(tmp_path):
    (tmp_path / "shots").mkdir()
    source = simple(tmp_path / "shots" / "a.gltf", flipped_keys().astype("<f4"), container="gltf")
    (tmp_path / "shots" / "a.bin").rename(tmp_path / "shared.bin")
    doc = json.loads(source.read_text())
    doc["buffers"][0]["uri"] = "../shared.bin"
    source.write_text(json.dumps(doc))
    (tmp_path / "out").mkdir()
    report = repair_file(source, tmp_path / "out" / "b.gltf")
    assert report.buffer_files == (str(tmp_path / "out" / "b.bin"),)
    assert json.loads((tmp_path / "out" / "b.gltf").read_text())["buffers"][0]["uri"] == "b.bin"
    assert not (tmp_path / "shared.bin").read_bytes() == (tmp_path / "out" / "b.bin").read_bytes()


def test_unsigned_normalized_keys_never_need_a_flip(tmp_path):
    stored = np.abs(quantize(spin(20, 20.0), SHORT)).astype("<u2")
    source = simple(tmp_path / "a.glb", stored, component=5123)
    report = check_file(source)
    assert report.channels[0].component_type == "UNSIGNED_SHORT" and not report.needs_fix
