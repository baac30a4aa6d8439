"""`fix` is idempotent: the repaired file is its own repair, byte for byte, also where rounding to
the token's style meets a gimbal lock or a tie; and `format_bvh` / `repair` refuse bad input.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eulerfilter import euler_to_quat
from eulerfilter.bvh import BvhError, JointSpec, format_bvh, parse_bvh, repair
from eulerfilter.bvh.repair import ROTATION_TOL_DEG, rotation_distance

ORDERS = ["".join(p) for p in itertools.permutations("XYZ")]


def one_joint(rows, order="ZYX") -> str:
    channels = " ".join(f"{axis}rotation" for axis in order)
    return ("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n" f" CHANNELS 3 {channels}\n}}\n"
            f"MOTION\nFrames: {len(rows)}\nFrame Time: 0.1\n" + "".join(r + "\n" for r in rows))


def assert_fixed_point(text: str, seq: str) -> None:
    """repair(x) keeps each rotation, and repair(repair(x)) == repair(x) byte for byte."""
    motion = parse_bvh(text)
    result = repair(motion)
    output = parse_bvh(result.data)
    np.testing.assert_array_equal(output.values, result.motion.values)
    moved = rotation_distance(euler_to_quat(motion.values, seq, degrees=True),
                              euler_to_quat(output.values, seq, degrees=True))
    assert moved.max() <= ROTATION_TOL_DEG * (1 + 1e-9)
    again = repair(output)
    assert not again.needs_fix, again.data.decode()
    assert again.data == result.data


def test_the_reported_lock_with_integer_tokens_is_fixed_once():
    text = one_joint(["-91.106188 13.064686 90", "90 90 -10.713526", "90 90 90"])
    assert_fixed_point(text, "ZYX")
    result = repair(parse_bvh(text))
    rows = [line.split() for line in result.data.decode().splitlines()[-2:]]
    # The exact middle angle keeps its integer token; the outer angles of the locked frames move
    # along the lock (a - c fixed mod 360 at Y = +90 in ZYX) by the least L1 distance.
    assert [row[1] for row in rows] == ["90", "90"]
    (a1, _, c1), (a2, _, c2) = ([float(v) for v in row] for row in rows)
    assert ((a1 - c1) - (90 + 10.713526) + 180) % 360 - 180 == pytest.approx(0, abs=1e-5)
    assert ((a2 - c2) + 180) % 360 - 180 == pytest.approx(0, abs=1e-5)
    residual = ((a2 - c2) - (a1 - c1) + 180) % 360 - 180  # change of the fixed combination
    assert abs(a2 - a1) + abs(c2 - c1) == pytest.approx(abs(residual), abs=1e-4)


@pytest.mark.parametrize("rows", [
    ["0 0 0", "0 0 180", "0 0 0"],  # steps of exactly half a turn: ties
    ["0 0 0", "180 0 0", "0 0 180", "180 0 180"],
    ["0 90 0", "179 90 -1", "-179 90 1"],
    ["10 -90 10", "-170 -90 -170", "90 -90 90"],
    ["0 0 -0.000172", "0 0 179.999829", "0 0 -0.000171", "0 0 -0.00017"],
])
def test_ties_and_locks_repair_to_a_fixed_point(rows):
    assert_fixed_point(one_joint(rows), "ZYX")


@st.composite
def lock_motions(draw):
    """Short curves whose middle angle sits at, near or away from lock, each token in its own
    style (integers beside six decimals, as exporters write them)."""
    order = draw(st.sampled_from(ORDERS))
    frames = draw(st.integers(2, 6))
    rows = []
    for _ in range(frames):
        middle = draw(st.one_of(
            st.sampled_from([90.0, -90.0, 90.0, -90.0, 270.0, 89.0, -91.0]),
            st.floats(-92, -88), st.floats(88, 92), st.floats(-180, 180),
        ))
        outer = [draw(st.one_of(st.integers(-4, 4).map(lambda k: 90.0 * k),
                                st.integers(-360, 360).map(float),
                                st.floats(-360, 360).map(lambda v: round(v, 6))))
                 for _ in range(2)]
        triplet = [outer[0], middle, outer[1]]
        styles = [draw(st.sampled_from([0, 0, 1, 6])) for _ in range(3)]
        rows.append(" ".join(f"{value:.{d}f}" for value, d in zip(triplet, styles,
                                                                   strict=True)))
    return one_joint(rows, order), order


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(lock_motions())
def test_repair_is_idempotent_at_locks_with_coarse_tokens(case):
    text, order = case
    assert_fixed_point(text, order)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(order=st.sampled_from(ORDERS), seed=st.integers(0, 2**32 - 1),
       decimals=st.integers(0, 6))
def test_repair_is_idempotent_on_flipped_smooth_motions(order, seed, decimals):
    rng = np.random.default_rng(seed)
    frames = 60
    curve = np.cumsum(rng.normal(0, 4, size=(frames, 3)), axis=0)
    curve[:, 1] = np.clip(curve[:, 1], -95, 95)  # through the lock, too
    flips = rng.random(frames) < 0.2
    curve[flips] = curve[flips] + [180.0, 0.0, 180.0]
    curve[flips, 1] = 180.0 - curve[flips, 1]
    curve = (curve + 180.0) % 360.0 - 180.0
    spec = [JointSpec("A", None, (0, 0, 0), tuple(f"{a}rotation" for a in order))]
    assert_fixed_point(format_bvh(spec, curve, 0.1, decimals=decimals), order)


# -- bad input to repair and format_bvh --------------------------------------------------------
@pytest.mark.parametrize("motion", [None, "HIERARCHY", b"", 3])
def test_repair_of_anything_but_a_motion_is_a_type_error(motion):
    with pytest.raises(TypeError, match="motion: expected a Motion"):
        repair(motion)


ROT = ("Zrotation", "Xrotation", "Yrotation")


@pytest.mark.parametrize(("joints", "values", "words"), [
    ([JointSpec("A", None, (np.nan, 0, 0), ROT)], [[0, 0, 0]], "finite"),
    ([JointSpec("A", None, (0, 0, np.inf), ROT)], [[0, 0, 0]], "finite"),
    ([JointSpec("A", None, (0, 0, 0), ROT, end_site=(0, np.nan, 0))], [[0, 0, 0]], "End Site"),
    ([JointSpec("A", None, (0, 0), ROT)], [[0, 0, 0]], "(x, y, z)"),
    ([JointSpec("A", None, (0, 0, 0), ROT)], [[1e8 + 1, 0, 0]], "outside +-1e+08"),
    ([JointSpec("A", None, (0, 0, 0), ROT)], [[0, 0, -1e300]], "outside +-1e+08"),
    ([JointSpec("A", None, (0, 0, 0), ())], np.zeros((1, 0)), "at least one channel"),
    ([JointSpec("A  B", None, (0, 0, 0), ROT)], [[0, 0, 0]], "single spaces"),
    ([JointSpec("A\tB", None, (0, 0, 0), ROT)], [[0, 0, 0]], "single spaces"),
    ([JointSpec(" A", None, (0, 0, 0), ROT)], [[0, 0, 0]], "single spaces"),
    ([JointSpec("A{", None, (0, 0, 0), ROT)], [[0, 0, 0]], "braces"),
    ([JointSpec("", None, (0, 0, 0), ROT)], [[0, 0, 0]], "single spaces"),
    ([JointSpec(7, None, (0, 0, 0), ROT)], [[0, 0, 0]], "str name"),
    ([JointSpec("A", None, (0, 0, 0), ("Zrotation", "zrotation"))], [[0, 0]], "twice"),
])
def test_format_bvh_refuses_what_parse_bvh_would_refuse(joints, values, words):
    with pytest.raises(BvhError, match=words.replace("(", r"\(").replace(")", r"\)")
                       .replace("+", r"\+")):
        format_bvh(joints, values, 0.1)


@pytest.mark.parametrize(("decimals", "error"), [(10**6, ValueError), (21, ValueError),
                                                 (-1, ValueError), (2.5, TypeError),
                                                 (True, TypeError), ("6", TypeError)])
def test_format_bvh_refuses_absurd_decimals(decimals, error):
    with pytest.raises(error, match="decimals"):
        format_bvh([JointSpec("A", None, (0, 0, 0), ROT)], [[0, 0, 0]], 0.1, decimals=decimals)


@pytest.mark.parametrize(("values", "error"), [([["0", "1", "2"]], TypeError),
                                               ([[None, 0, 0]], TypeError)])
def test_format_bvh_refuses_tables_that_are_not_numbers(values, error):
    with pytest.raises(error, match="values"):
        format_bvh([JointSpec("A", None, (0, 0, 0), ROT)], values, 0.1)


NAME_CHARS = st.characters(codec="utf-8", exclude_characters="{}")


@settings(max_examples=150, deadline=None)
@given(name=st.text(NAME_CHARS, min_size=0, max_size=8),
       offset=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=3, max_size=3),
       value=st.floats(allow_nan=True, allow_infinity=True),
       decimals=st.integers(0, 20))
def test_whatever_format_bvh_writes_parse_bvh_reads_back(name, offset, value, decimals):
    spec = [JointSpec(name, None, tuple(offset), ("Xposition", "Zrotation"))]
    try:
        text = format_bvh(spec, [[1.5, value]], 0.1, decimals=decimals)
    except BvhError:
        return
    motion = parse_bvh(text)
    assert motion.joints[0].name == name
    assert motion.joints[0].offset == tuple(float(f"{x + 0.0:.{decimals}f}") for x in offset)
    assert motion.values[0, 1] == float(f"{value + 0.0:.{decimals}f}")
