"""A cell controller's picking loop from Python (docs/library.md, "From Python"); the tests run it on
the demo's captures.

    PYTHONPATH=build/python python3 examples/picker_step.py DATA_DIR STATE_DIR
"""
import sys

import binpick

data, state = sys.argv[1], sys.argv[2]
cell = binpick.load_cell(f"{data}/cells/default.yaml")
model = binpick.SweptVolumeDiscriminator.load(f"{data}/models/part_agnostic.json")
picker = binpick.Picker(cell, binpick.ViewDatabase.from_cell(cell), model)
picker.load(state)  # resume where a saved Picker stopped (no state there: a fresh start)
taken = []  # the ids (of the last step's detections) of the objects taken since
for k in range(4):
    # The capture: camera-frame points in metres (NaN: no return), and where it was taken.
    points, T_world_camera = binpick.load_capture(f"{data}/sequences/demo/frame_00{k}.pcd")
    result = picker.step(points, T_world_camera, taken)
    taken = []
    for warning in result.warnings:
        print("warning:", warning, file=sys.stderr)
    line = f"step {result.step}: {len(result.detections)} objects"
    grasp = result.report.get("grasp", {})
    if grasp.get("found"):
        chosen = grasp["chosen"]  # grasp["alternatives"]: the ranked rest, then the rejected ones
        joints = " ".join(f"{name} {q:.3f}" for name, q in chosen["joints"].items())
        line += f"; grasp object {chosen['object_id']}, opening {chosen['opening']:.3f} m, joints [rad] {joints}"
        # ... the robot moves there, closes the gripper, lifts; then tells how it went:
        held = True
        picker.report_pick(result, held)
        if held:
            taken.append(chosen["object_id"])
    elif result.report.get("drag", {}).get("found"):
        drag = result.report["drag"]
        line += f"; no grasp: drag object {drag['object_id']} by {drag['distance']:.3f} m"
    print(line)
    picker.save(state)  # atomic: a crash leaves the last complete state
