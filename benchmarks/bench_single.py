"""One rotation at a time: the per-call cost of the scalar path and EulerFilter, beside scipy.

Run: ``python benchmarks/bench_single.py [--frames 2000] [--repeats 5] [--seq xyz]``.

Every method converts the same smooth motion (a random walk of the rotation vector), one
quaternion per call, the way a UI, a physics step or a live stream calls it. Times are
microseconds per call (best of ``--repeats`` passes over ``--frames`` calls), side by side in
one run, with the ratio to scipy's single ``Rotation.from_quat(q).as_euler(seq)``:

- scipy ``Rotation.from_quat(q).as_euler(seq)`` (canonical, discontinuous);
- ``quat_to_euler(q, seq)`` and ``quat_to_euler(q, seq, reference=r)`` on one quaternion;
- ``closest_euler(x, seq, reference=r)`` on one triplet;
- ``EulerFilter.update(q)``: the continuous triplet, one frame;
- ``EulerFilter.update`` of a (50, 4) array: 50 bones at once, per bone-frame (compiled
  where numba imports and is on: ``EULERFILTER_NO_COMPILED=1`` times the NumPy path,
  ``=0`` the compiled one; unset, a filter takes it once loaded in the process or once its
  stream has spent about a second on the NumPy path; the header says which was asked);
- ``EulerFilter.update(q)`` with ``bounds`` of +-pi per angle (each step
  ``closest_euler(..., bounds=)``; scalar while the stream stays inside the bounds);
- ``EulerFilter.update_euler(x)``: the same stream as canonical triplets;
- Blender's ``mathutils`` ``Quaternion.to_euler(order, compat)``, where it is installed and
  works (a C function in float32).

A second table gives each method's accuracy at and near gimbal lock: the largest rotation
error (radians) of its triplet, at distances 0 .. 1 rad from lock.

mathutils on Python 3.11: 5.1 does not build (it needs the 3.13 C API) and 3.3 from PyPI
builds with big-endian order codes, so it rejects every order; this builds a working one:
``CFLAGS="-O2 -D__LITTLE_ENDIAN__" pip install --no-binary mathutils mathutils==3.3.0``.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import time

import numpy as np
from scipy.spatial.transform import Rotation

from eulerfilter import EulerFilter, _compiled, closest_euler, quat_to_euler

BONES = 50
LOCK_DISTANCES = [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3, 0.1, 1.0]

try:
    import mathutils
except ImportError:  # optional: pip install mathutils (needs a Python it builds for)
    mathutils = None


def smooth_motion(count: int, seed: int = 0) -> np.ndarray:
    """Scalar-last quaternions of a random walk of the rotation vector (0.05 rad per step)."""
    rng = np.random.default_rng(seed)
    rotvec = np.cumsum(rng.normal(0.0, 0.05, (count, 3)), axis=0)
    return Rotation.from_rotvec(rotvec).as_quat()


def per_call(methods, repeats: int) -> list[float]:
    """Best time per call (seconds) of each ``(function, items)``, calling ``function(item)``.

    The methods take turns within each repeat, so that a busy moment on a shared machine
    falls on all of them alike rather than on whichever ran then.
    """
    best = [float("inf")] * len(methods)
    for _ in range(repeats):
        for n, (function, items) in enumerate(methods):
            start = time.perf_counter()
            for item in items:
                function(item)
            best[n] = min(best[n], (time.perf_counter() - start) / len(items))
    return best


def mathutils_order(seq: str) -> str | None:
    """Blender's order for an extrinsic Tait-Bryan ``seq`` ("xyz" -> "XYZ"), else None."""
    if seq.islower() and len(set(seq)) == 3:
        return seq.upper()
    return None


def mathutils_call(seq: str, *, chained: bool = True):
    """Return ``(label, function(quat) -> angles in seq order)`` or ``(reason, None)``.

    ``chained``: each call's ``compat`` is the previous result, as in a stream; otherwise
    ``(0, 0, 0)``, so that float32 angles do not drift to many turns over unrelated rotations
    (what the accuracy table wants).
    """
    order = mathutils_order(seq)
    if mathutils is None:
        return "mathutils: not installed", None
    if order is None:
        return f"mathutils: no Blender order for {seq!r}", None
    compat = mathutils.Euler((0.0, 0.0, 0.0))
    axis = ["xyz".index(letter) for letter in seq]  # Blender stores (rx, ry, rz)

    def to_euler(quat):
        nonlocal compat
        x, y, z, w = quat
        result = mathutils.Quaternion((w, x, y, z)).to_euler(order, compat)
        if chained:
            compat = result
        return [result[i] for i in axis]

    try:
        to_euler([0.0, 0.0, 0.0, 1.0])
    except (TypeError, ValueError) as exc:  # mathutils 3.3 on Python 3.11 rejects any order
        version = importlib.metadata.version("mathutils")
        return f"mathutils {version}: installed but to_euler(order, compat) fails: {exc}", None
    return "mathutils `to_euler(order, compat)` (float32, C)", to_euler


def lock_quats(seq: str, distance: float, count: int = 200) -> np.ndarray:
    """Quaternions whose middle angle is ``distance`` from gimbal lock (either lock)."""
    rng = np.random.default_rng(1)
    angles = rng.uniform(-np.pi, np.pi, (count, 3))
    proper = seq[0].lower() == seq[2].lower()
    lock = rng.choice([0.0, np.pi] if proper else [-np.pi / 2, np.pi / 2], count)
    angles[:, 1] = lock + rng.choice([-1.0, 1.0], count) * distance
    return Rotation.from_euler(seq, angles).as_quat()


def rotation_error(angles: np.ndarray, quat: np.ndarray, seq: str) -> float:
    """Largest angle (radians) between the rotations of ``angles`` and ``quat``."""
    delta = Rotation.from_euler(seq, angles).inv() * Rotation.from_quat(quat)
    return float(delta.magnitude().max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seq", default="xyz")
    args = parser.parse_args()
    seq, repeats = args.seq, args.repeats
    quat = smooth_motion(args.frames)
    singles = list(quat)  # 1-D float64 arrays, as a stream hands them over
    reference = quat_to_euler(quat, seq) + 0.01
    pairs = list(zip(singles, reference, strict=True))
    canonical = list(quat_to_euler(quat, seq))
    bones = np.stack([smooth_motion(args.frames // 10, seed) for seed in range(BONES)], axis=1)

    stream, rig = EulerFilter(seq), EulerFilter(seq)
    limited = EulerFilter(seq, bounds=[[-np.pi, np.pi]] * 3)
    triplets = EulerFilter(seq)
    label, blender = mathutils_call(seq)
    methods = [
        ("scipy `Rotation.from_quat(q).as_euler(seq)`",
         lambda q: Rotation.from_quat(q).as_euler(seq), singles, None),
        ("`quat_to_euler(q, seq)`", lambda q: quat_to_euler(q, seq), singles, None),
        ("`quat_to_euler(q, seq, reference=r)`",
         lambda p: quat_to_euler(p[0], seq, reference=p[1]), pairs, 1.0),
        ("`closest_euler(x, seq, reference=r)`",
         lambda p: closest_euler(p[0], seq, reference=p[1]),
         list(zip(canonical, reference, strict=True)), None),
        ("`EulerFilter.update(q)`", stream.update, singles, 0.1),  # issue 21's goals
        (f"`EulerFilter.update` of ({BONES}, 4), per bone-frame", rig.update, list(bones), 0.05),
        ("`EulerFilter.update(q)` with `bounds`", limited.update, singles, None),
        ("`EulerFilter.update_euler(x)`", triplets.update_euler, canonical, None),
    ]
    if blender is not None:
        methods.append((label, blender, singles, None))
    times = per_call([(function, items) for _, function, items, _ in methods], repeats)
    times[5] /= BONES
    scipy_time = times[0]
    rows = [(name, seconds, goal)
            for (name, _, _, goal), seconds in zip(methods, times, strict=True)]

    setting = os.environ.get(_compiled.SWITCH, "")
    path = {"": "default", "0": "compiled ([fast])"}.get(setting, "NumPy")
    print(f"sequence {seq!r}, {args.frames} calls, best of {repeats}, {path} path; "
          "ratio = time / scipy single")
    print()
    print("| method | us per call | ratio to scipy | goal |")
    print("|---|---:|---:|---|")
    for name, seconds, goal in rows:
        ratio = seconds / scipy_time
        verdict = ""
        if goal is not None:
            verdict = f"<= {goal:g}x: {'met' if ratio <= goal else 'missed'}"
        print(f"| {name} | {seconds * 1e6:.2f} | {ratio:.2f}x | {verdict} |")
    if blender is None:
        print()
        print(label)

    print()
    print("Rotation error (rad, largest of 200 rotations) at a distance from gimbal lock:")
    print()
    columns = [("scipy as_euler", lambda q: Rotation.from_quat(q).as_euler(seq)),
               ("eulerfilter quat_to_euler", lambda q: quat_to_euler(q, seq)),
               ("EulerFilter.update", lambda q: run_filter(q, seq))]
    if blender is not None:
        _, single = mathutils_call(seq, chained=False)
        columns.append(("mathutils to_euler", lambda q: np.array([single(r) for r in q])))
    print("| distance | " + " | ".join(name for name, _ in columns) + " |")
    print("|---:|" + "---:|" * len(columns))
    for distance in LOCK_DISTANCES:
        q = lock_quats(seq, distance)
        errors = []
        for _, convert in columns:
            errors.append(f"{rotation_error(convert(q), q, seq):.1e}")
        print(f"| {distance:g} | " + " | ".join(errors) + " |")


def run_filter(quat: np.ndarray, seq: str) -> np.ndarray:
    """A filter fed one quaternion per call."""
    stream = EulerFilter(seq)
    return np.array([stream.update(q) for q in quat])


if __name__ == "__main__":
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy's gimbal-lock warning
        main()
