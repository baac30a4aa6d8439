"""euler_filter on objects and pose bones, every rotation mode, against Blender's evaluation."""

import math

import numpy as np
import pytest
from blender_helpers import (
    ALL_MODES,
    FRAMES,
    angle_between,
    curves,
    intended_matrix,
    intended_seq,
    key_table,
    key_values,
    matrix_of,
    naive_values,
    new_armature,
    new_object,
    owner_matrices,
    seq_to_by_axis,
    step_excess,
)

from eulerfilter.blender import euler_filter

OWNERS = ("object", "bone")


def _setup(scene, mode, owner_kind, seed):
    rng = np.random.default_rng(seed)
    if owner_kind == "object":
        ob = new_object(scene, mode)
        owner, prefix = ob, ""
    else:
        # The filtered bone sits in a chain between bones of other modes (also filtered).
        ob = new_armature(scene, ["ZYX", mode, "QUATERNION"])
        owner, prefix = ob.pose.bones["Bone.1"], 'pose.bones["Bone.1"].'
        for name, other in (("Bone.0", "ZYX"), ("Bone.2", "QUATERNION")):
            key_values(ob.pose.bones[name], other, naive_values(other, rng), group=name)
    naive = naive_values(mode, rng)
    key_values(owner, mode, naive, group=owner.name if owner_kind == "bone" else None)
    return ob, owner, prefix, naive


@pytest.mark.parametrize("owner_kind", OWNERS)
@pytest.mark.parametrize("mode", ALL_MODES)
def test_filter_keeps_every_key_and_makes_each_step_minimal(scene, mode, owner_kind):
    ob, owner, prefix, naive = _setup(scene, mode, owner_kind, seed=sum(map(ord, mode)))
    everything = [(prefix, mode)] if owner_kind == "object" else [
        (f'pose.bones["Bone.{i}"].', m) for i, m in enumerate(["ZYX", mode, "QUATERNION"])]
    changes_before = [key_table(curves(ob, p, m))[1] for p, m in everything]
    _, before = key_table(curves(ob, prefix, mode))
    report = euler_filter(ob)
    frames, after = key_table(curves(ob, prefix, mode))
    changes_after = [key_table(curves(ob, p, m))[1] for p, m in everything]
    np.testing.assert_array_equal(frames, FRAMES)
    errors = [angle_between(matrix_of(b, mode), matrix_of(a, mode))
              for b, a in zip(before, after, strict=True)]
    assert max(errors) < 1e-5
    assert report.keys_changed == sum(
        np.count_nonzero(a != b) for a, b in zip(changes_after, changes_before, strict=True))
    assert report.rotations == len(everything)
    assert report.keys_added == 0 and report.skipped == []
    if mode == "QUATERNION":
        dots = np.einsum("ij,ij->i", after[1:], after[:-1])
        assert dots.min() >= 0  # the nearer of q and -q at every step
        assert np.einsum("ij,ij->i", before[1:], before[:-1]).min() < 0
    else:
        assert step_excess(after, mode).max() < 1e-4
        assert step_excess(before, mode).max() > 1.0  # the naive keys were not minimal


@pytest.mark.parametrize("owner_kind", OWNERS)
@pytest.mark.parametrize("mode", ALL_MODES)
def test_filtered_curves_follow_the_motion_between_keys(scene, mode, owner_kind):
    ob, owner, _, _ = _setup(scene, mode, owner_kind, seed=7 + sum(map(ord, mode)))
    # Not the first and last segments: Blender clamps the end keys' auto handles flat.
    subframes = FRAMES[1:-2] + 0.5
    motion_mode = "ZXY" if mode == "QUATERNION" else mode
    intended = [intended_matrix(t, motion_mode) for t in subframes]
    naive_errors = [angle_between(m, e) for m, e in
                    zip(owner_matrices(owner, scene, subframes), intended, strict=True)]
    euler_filter(ob)
    errors = [angle_between(m, e) for m, e in
              zip(owner_matrices(owner, scene, subframes), intended, strict=True)]
    assert max(naive_errors) > math.radians(30)  # naive curves take detours between keys
    assert max(errors) < math.radians(1.0)


@pytest.mark.parametrize("mode", [m for m in ALL_MODES if m != "QUATERNION"])
def test_filtered_euler_curves_are_the_intended_curves(scene, mode):
    # The first naive key is Blender's canonical triplet, which is the intended motion's
    # there, so the filter must give back exactly the intended Euler curves (float32 keys).
    ob, _, prefix, naive = _setup(scene, mode, "object", seed=3)
    intended = seq_to_by_axis(intended_seq(FRAMES), mode)
    np.testing.assert_allclose(naive[0], intended[0], atol=1e-6)
    assert np.abs(naive - intended).max() > 3.0
    euler_filter(ob)
    _, after = key_table(curves(ob, prefix, mode))
    np.testing.assert_allclose(after, intended, atol=1e-4)
