"""Draw docs/blender_curves.png: rotation F-curves before and after, as Blender evaluates them.

The bpy module has no UI to screenshot, so this samples the F-curves with Blender's own
``FCurve.evaluate`` (every 0.1 frame) and draws them with matplotlib, in three panels: the
naive keys, after Blender's Graph Editor "Discontinuity (Euler) Filter", and after
``eulerfilter.blender.euler_filter``. The motion is a ZXY rotation: a smooth spin with the
middle angle swinging past 90 degrees, keyed from Blender's canonical conversion.

    .venv-blender-4.5/bin/python blender/draw_curves.py [-o docs/blender_curves.png]
"""

import argparse
import math
from pathlib import Path

import bpy
import matplotlib
import numpy as np
from mathutils import Euler

from eulerfilter._atomic import atomic_output
from eulerfilter.blender import euler_filter

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MODE = "ZXY"
FRAMES = np.arange(1, 97)
ROOT = Path(__file__).resolve().parent.parent


def _intended(t):
    """Return the intended motion, by axis (rx, ry, rz) in mode ZXY."""
    rz = 0.3 + 0.09 * t
    rx = 0.5 + 1.3 * np.sin(0.06 * t)
    ry = 0.8 * np.cos(0.05 * t) - 0.04 * t
    return np.stack([rx, ry, rz], axis=-1)


def _scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    ob = bpy.data.objects.new("Bone-like", None)
    bpy.context.scene.collection.objects.link(ob)
    ob.rotation_mode = MODE
    for t, values in zip(FRAMES, _intended(FRAMES.astype(float)), strict=True):
        ob.rotation_euler = Euler(tuple(values), MODE).to_matrix().to_euler(MODE)
        ob.keyframe_insert("rotation_euler", frame=float(t))
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    for fc in ob.animation_data.action.fcurves:
        fc.select = True
    return ob


def _sample(ob, times):
    fcs = sorted(ob.animation_data.action.fcurves, key=lambda fc: fc.array_index)
    return np.array([[fc.evaluate(float(t)) for fc in fcs] for t in times])


def _pose_error(values):
    """Largest angle (degrees) between the keys' rotation and the intended one."""
    worst = 0.0
    for t, v in zip(FRAMES, values, strict=True):
        want = Euler(tuple(_intended(float(t))), MODE).to_matrix()
        got = Euler(tuple(v), MODE).to_matrix()
        worst = max(worst, (want.transposed() @ got).to_quaternion().angle)
    return math.degrees(worst)


def _blender_filter():
    window = bpy.context.window
    area = window.screen.areas[0]
    area.type = "GRAPH_EDITOR"
    region = next(r for r in area.regions if r.type == "WINDOW")
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.graph.euler_filter()


def main(argv=None):
    """Draw the picture."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default=str(ROOT / "docs" / "blender_curves.png"))
    args = parser.parse_args(argv)
    times = np.arange(FRAMES[0], FRAMES[-1] + 1e-9, 0.1)
    panels = []
    ob = _scene()
    panels.append(("naive keys (canonical conversion)", _sample(ob, times), ob))
    keys = _sample(ob, FRAMES)
    panels[0] = (*panels[0][:2], _pose_error(keys))
    _blender_filter()
    panels.append(("after Blender's Graph Editor Euler filter", _sample(ob, times),
                   _pose_error(_sample(ob, FRAMES))))
    ob = _scene()
    report = euler_filter(ob)
    panels.append((f"after eulerfilter.blender.euler_filter ({report.summary()})",
                   _sample(ob, times), _pose_error(_sample(ob, FRAMES))))

    fig, axes = plt.subplots(3, 1, figsize=(9, 8.5), sharex=True)
    colors = {"X": "tab:red", "Y": "tab:green", "Z": "tab:blue"}
    for ax, (title, values, error) in zip(axes, panels, strict=True):
        for axis, name in enumerate("XYZ"):
            ax.plot(times, np.degrees(values[:, axis]), color=colors[name],
                    label=f"rotation_euler[{axis}] ({name})")
        ax.set_title(f"{title}\nworst pose change at a key: {error:.1f} deg", fontsize=10)
        ax.set_ylabel("degrees")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("frame")
    fig.suptitle(f"Rotation F-curves of a {MODE} object as Blender evaluates them "
                 "(FCurve.evaluate, drawn with matplotlib)", fontsize=11)
    fig.tight_layout()
    out = Path(args.output)
    # The project's one atomic writer: no partial picture, and the mode a new file gets.
    with atomic_output(out, "wb") as file:
        fig.savefig(file, format="png", dpi=90)
    print(out)


if __name__ == "__main__":
    main()
