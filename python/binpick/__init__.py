"""binpick: iterative visual recognition for learning-based randomized bin-picking.

The vision side of a bin-picking cell (Harada et al., "Iterative Visual Recognition for
Learning Based Randomized Bin-Picking"): recognition of the parts in the bin, incremental
from one capture to the next; the grasp, chosen by a classifier of the points in the
fingers' swept volume; and the sensor pose for the next capture.

Arrays: points are float32, N x 3 or H x W x 3 (an organized capture), in metres, NaN for
no return; poses are 4 x 4 float64 arrays named T_a_b (the pose of frame b in frame a).

    cell = binpick.load_cell("cell.yaml")
    picker = binpick.Picker(cell, binpick.ViewDatabase.from_cell(cell))
    points, T_world_camera = binpick.load_capture("frame.pcd")
    result = picker.step(points, T_world_camera)
    for d in result.detections: print(d["id"], d["T_world_object"][:3, 3])
"""
from ._binpick import (
    __version__,
    Cell,
    CvfhCrhIcpEstimator,
    Error,
    InputError,
    IoError,
    Picker,
    StepResult,
    SweptVolumeDiscriminator,
    ViewDatabase,
    load_capture,
    load_cell,
    simulate,
)



def evaluate(sequence, incremental=False, views=None, threads=2):
    """Recognition of a recorded sequence against its ground truth (as `binpick eval --out`):
    the evaluation document. Its module is loaded at the first call: it brings PCL's
    recognition module for the PCL reference, and with it PCL's io and VTK, which
    `import binpick` does not load."""
    from ._binpick_eval import evaluate as evaluate_sequence

    return evaluate_sequence(sequence, incremental, views, threads)


__all__ = [
    "Cell",
    "CvfhCrhIcpEstimator",
    "Error",
    "InputError",
    "IoError",
    "Picker",
    "StepResult",
    "SweptVolumeDiscriminator",
    "ViewDatabase",
    "evaluate",
    "load_capture",
    "load_cell",
    "simulate",
]
