"""binpick's Python package against the reference it must agree with: the `binpick step`
command on the same frames (the same code path, so the same detections, ids and poses), the
PCD files' own contents, and the errors of the C++ library."""
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

import binpick

SOURCE = Path(os.environ.get("BINPICK_SOURCE_DIR", Path(__file__).resolve().parents[2]))
DEMO = SOURCE / "data" / "sequences" / "demo"
CLI = os.environ.get("BINPICK_CLI", str(SOURCE / "build" / "binpick"))


@pytest.fixture(scope="module")
def cell():
    return binpick.load_cell(DEMO / "cell.yaml")


@pytest.fixture(scope="module")
def views(cell):
    return binpick.ViewDatabase.from_cell(cell)


def test_capture_is_organized_float32_with_its_viewpoint():
    points, T_world_camera = binpick.load_capture(DEMO / "frame_000.pcd")
    assert points.dtype == np.float32 and points.shape == (480, 640, 3)
    assert T_world_camera.shape == (4, 4)
    # The demo's camera looks straight down from 0.7 m (the file's VIEWPOINT).
    np.testing.assert_allclose(T_world_camera[:3, 3], [0, 0, 0.7], atol=1e-6)
    np.testing.assert_allclose(T_world_camera[:3, 2], [0, 0, -1], atol=1e-6)
    assert np.isnan(points).any() and np.isfinite(points).any()


def test_steps_match_the_cli_on_the_same_frames(cell, views, tmp_path):
    views_file = tmp_path / "demo.views"
    views.save(views_file)
    picker = binpick.Picker(cell, views)
    state = tmp_path / "state"
    for k in range(3):
        frame = DEMO / f"frame_{k:03d}.pcd"
        points, T_world_camera = binpick.load_capture(frame)
        result = picker.step(points, T_world_camera)
        out = tmp_path / f"step_{k}.json"
        subprocess.run([CLI, "step", "--cell", str(DEMO / "cell.yaml"), "--views", str(views_file),
                        "--cloud", str(frame), "--state", str(state), "--out", str(out)],
                       check=True, capture_output=True)
        expected = json.loads(out.read_text())
        assert result.step == expected["step"] == k
        assert result.incremental == (k > 0)
        assert [d["id"] for d in result.detections] == [d["id"] for d in expected["detections"]]
        for ours, theirs in zip(result.detections, expected["detections"]):
            np.testing.assert_allclose(ours["T_world_object"], np.array(theirs["T_world_object"]), atol=1e-9)
            assert ours["reused"] == theirs["reused"]
            assert ours["pose_sigma_m"] == pytest.approx(theirs["pose_sigma_m"], abs=1e-12)
            assert ours["ambiguous"] == theirs["ambiguous"] == (len(ours["alternatives"]) > 0)
        assert result.report["detections"] == expected["detections"]
    assert picker.steps == 3
    assert len(result.detections) > 0


def test_a_flat_cloud_and_a_saved_state_resume(cell, views, tmp_path):
    points, T_world_camera = binpick.load_capture(DEMO / "frame_000.pcd")
    picker = binpick.Picker(cell, views)
    first = picker.step(points.reshape(-1, 3), T_world_camera)  # N x 3 is the same capture
    picker.save(tmp_path)
    picker.save_picture(first, tmp_path / "step.png")
    assert (tmp_path / "state.bin").is_file() and (tmp_path / "step.png").stat().st_size > 0
    again = binpick.Picker(cell, views)
    again.load(tmp_path)
    later, T_later = binpick.load_capture(DEMO / "frame_001.pcd")
    a, b = picker.step(later, T_later), again.step(later, T_later)
    assert a.step == b.step == 1
    assert [d["id"] for d in a.detections] == [d["id"] for d in b.detections]
    for x, y in zip(a.detections, b.detections):
        np.testing.assert_array_equal(x["T_world_object"], y["T_world_object"])
        assert x["reused"] == y["reused"]


def test_estimator_finds_an_object_from_a_pickers_segment(cell, views):
    points, T_world_camera = binpick.load_capture(DEMO / "frame_000.pcd")
    result = binpick.Picker(cell, views).step(points, T_world_camera)
    target = result.detections[0]["T_world_object"]
    # The capture's points within 2 cm of that object's origin, in the world frame.
    flat = points.reshape(-1, 3)
    flat = flat[np.isfinite(flat).all(axis=1)]
    world = flat @ T_world_camera[:3, :3].T + T_world_camera[:3, 3]
    diameter = views.object_diameter
    segment = world[np.linalg.norm(world - target[:3, 3], axis=1) < 0.5 * diameter].astype(np.float32)
    estimator = binpick.CvfhCrhIcpEstimator(cell, views)
    found = estimator.estimate([segment], T_world_camera)
    assert found, "no detection in the segment of a recognized object"
    # Within 0.1 x the diameter of the Picker's pose (symmetric parts may turn, so positions only).
    assert np.linalg.norm(found[0]["T_world_object"][:3, 3] - target[:3, 3]) < 0.1 * diameter


def test_bad_input_raises_the_librarys_errors(cell, views, tmp_path):
    picker = binpick.Picker(cell, views)
    with pytest.raises(binpick.InputError, match="points_camera"):
        picker.step(np.zeros((10, 2), np.float32), np.eye(4))
    with pytest.raises(binpick.InputError, match="T_world_camera"):
        picker.step(np.zeros((10, 3), np.float32), np.diag([1.0, 1.0, 2.0, 1.0]))
    with pytest.raises(binpick.InputError, match="infinite"):
        picker.step(np.full((4, 3), np.inf, np.float32), np.eye(4))
    with pytest.raises(binpick.InputError, match="not found"):
        binpick.load_capture(tmp_path / "missing.pcd")
    (tmp_path / "bad.yaml").write_text("format_version: 1\nbin: {inner_size: [1, 2]}\n")
    with pytest.raises(binpick.InputError, match="bad.yaml"):
        binpick.load_cell(tmp_path / "bad.yaml")
    with pytest.raises(ValueError):  # InputError is a ValueError
        picker.step(np.zeros((3,), np.float32), np.eye(4))
    with pytest.raises(binpick.InputError, match="no grasp"):
        picker.report_last_pick(False)
    assert issubclass(binpick.IoError, OSError)
    assert picker.steps == 0  # nothing was stepped
    # Views of the demo's object for a cell of another object (the default cell's L-bracket).
    assert views.object == "object"  # the demo's mesh, object.stl
    with pytest.raises(binpick.InputError, match="view database was rendered from object"):
        binpick.Picker(binpick.load_cell(SOURCE / "data" / "cells" / "default.yaml"), views)


def test_a_controllers_float32_pose_is_taken_and_the_correction_told(cell, views):
    points, T_world_camera = binpick.load_capture(DEMO / "frame_000.pcd")
    rounded = T_world_camera.astype(np.float32).astype(np.float64)
    rounded[0, 1] += 1.7e-6
    result = binpick.Picker(cell, views).step(points, rounded)
    assert len(result.warnings) == 1 and "re-orthonormalized" in result.warnings[0]
    assert result.report["warnings"] == result.warnings
    assert result.report["points_in_bin"] > 10000
    with pytest.raises(binpick.InputError, match="from orthonormal"):
        binpick.Picker(cell, views).step(points, np.diag([1.01, 1.01, 1.01, 1.0]))
    with pytest.raises(binpick.InputError, match="millimetres"):
        binpick.Picker(cell, views).step(points * 1000, T_world_camera)


def test_simulate_and_evaluate_a_short_sequence(tmp_path):
    cell = binpick.load_cell(SOURCE / "data" / "cells" / "default.yaml")
    frames, held = binpick.simulate(cell, tmp_path / "seq", count=3, picks=1, seed=4)
    assert frames == 2 and 0 <= held <= 1
    evaluation = binpick.evaluate(tmp_path / "seq")
    assert len(evaluation["frames"]) == 2
    assert 0.0 <= evaluation["total"]["recall_visible"] <= 1.0


def test_import_loads_no_vtk_and_evaluate_raises_the_librarys_errors(tmp_path):
    # In a fresh interpreter: the package itself maps none of VTK's libraries; evaluate()
    # loads its module (PCL's recognition, io, VTK) at its first call, with binpick's errors.
    probe = (
        "import binpick\n"
        "maps = lambda: [l for l in open('/proc/self/maps') if 'libvtk' in l]\n"
        "print(len(maps()))\n"
        "try:\n"
        f"    binpick.evaluate({str(tmp_path / 'missing')!r})\n"
        "except binpick.InputError as e:\n"
        "    print('InputError', 'sequence.json' in str(e))\n"
        "print(len(maps()) > 0)\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[:3] == ["0", "InputError True", "True"], out
