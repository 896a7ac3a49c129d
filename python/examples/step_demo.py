"""One picking step on binpick's bundled demo capture, from Python: the detections printed,
and drawn over a top view of the capture when matplotlib is installed.

    PYTHONPATH=build/python python3 python/examples/step_demo.py [detections.png]
"""
import sys
from pathlib import Path

import numpy as np

import binpick

demo = Path(__file__).resolve().parents[2] / "data" / "sequences" / "demo"
cell = binpick.load_cell(demo / "cell.yaml")
picker = binpick.Picker(cell, binpick.ViewDatabase.from_cell(cell))  # renders the object's views (~0.5 s)
points, T_world_camera = binpick.load_capture(demo / "frame_000.pcd")
result = picker.step(points, T_world_camera)

print(f"step {result.step}: {len(result.detections)} detections in "
      f"{result.report['timings_s']['total']:.2f} s")
for d in result.detections:
    x, y, z = d["T_world_object"][:3, 3]
    print(f"  object {d['id']}: at ({x:+.3f}, {y:+.3f}, {z:+.3f}) m, score {d['score']:.2f}")

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(0)  # no matplotlib: the printout is all
flat = points.reshape(-1, 3)
flat = flat[np.isfinite(flat).all(axis=1)]
world = flat @ T_world_camera[:3, :3].T + T_world_camera[:3, 3]
fig, ax = plt.subplots(figsize=(6, 5))
ax.scatter(world[::5, 0], world[::5, 1], c=world[::5, 2], s=1, cmap="viridis", rasterized=True)
for d in result.detections:
    x, y = d["T_world_object"][:2, 3]
    ax.plot(x, y, "r+", markersize=12)
    ax.annotate(str(d["id"]), (x, y), color="red", xytext=(4, 4), textcoords="offset points")
centres = np.array([d["T_world_object"][:2, 3] for d in result.detections]).reshape(-1, 2)
if len(centres):  # the objects, not the table around the bin
    ax.set_xlim(centres[:, 0].min() - 0.08, centres[:, 0].max() + 0.08)
    ax.set_ylim(centres[:, 1].min() - 0.08, centres[:, 1].max() + 0.08)
ax.set_aspect("equal")
ax.set_xlabel("x [m]")
ax.set_ylabel("y [m]")
ax.set_title("binpick: detections over the capture (top view)")
out = sys.argv[1] if len(sys.argv) > 1 else "detections.png"
fig.savefig(out, dpi=90)
print(f"wrote {out}")
