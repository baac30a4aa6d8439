"""The Blender mode -> eulerfilter sequence mapping, checked against Blender's mathutils."""

import subprocess
import sys

import numpy as np
import pytest
from blender_helpers import EULER_MODES
from hypothesis import given, settings
from hypothesis import strategies as st
from mathutils import Euler

import eulerfilter
from eulerfilter.blender import mode_to_seq
from eulerfilter.blender.modes import axis_to_seq_order, middle_axis, seq_to_axis_order

angles = st.lists(st.floats(-10, 10), min_size=3, max_size=3)


@pytest.mark.parametrize("mode", EULER_MODES)
@settings(max_examples=50, deadline=None)
@given(values=angles)
def test_mode_is_the_lowercase_sequence_with_angles_permuted(mode, values):
    blender = np.array(Euler(values, mode).to_matrix())
    ours = eulerfilter.euler_to_matrix(axis_to_seq_order(values, mode), mode_to_seq(mode))
    np.testing.assert_allclose(ours, blender, atol=1e-6)  # mathutils computes in float32


@pytest.mark.parametrize(("mode", "seq", "order"), [
    ("XYZ", "xyz", [0, 1, 2]), ("XZY", "xzy", [0, 2, 1]), ("YXZ", "yxz", [1, 0, 2]),
    ("YZX", "yzx", [1, 2, 0]), ("ZXY", "zxy", [2, 0, 1]), ("ZYX", "zyx", [2, 1, 0]),
])
def test_mapping_by_hand(mode, seq, order):
    assert mode_to_seq(mode) == seq
    by_axis = np.array([10.0, 20.0, 30.0])
    np.testing.assert_array_equal(axis_to_seq_order(by_axis, mode), by_axis[order])
    np.testing.assert_array_equal(seq_to_axis_order(by_axis[order], mode), by_axis)
    assert middle_axis(mode) == order[1]


@pytest.mark.parametrize("bad", ["xyz", "XYX", "QUATERNION", "AXIS_ANGLE", ""])
def test_bad_euler_mode_is_named(bad):
    with pytest.raises(ValueError, match=rf"mode: expected one of XYZ, .*got {bad!r}"):
        mode_to_seq(bad)


def test_mode_must_be_a_string():
    with pytest.raises(TypeError, match="mode: expected a rotation mode string, got int"):
        mode_to_seq(3)


@pytest.mark.parametrize("module", ["eulerfilter", "eulerfilter.blender"])
def test_importing_does_not_import_bpy(module):
    code = f"import sys, {module}; print('bpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"
