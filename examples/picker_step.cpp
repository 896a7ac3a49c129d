// A cell controller's picking loop with binpick::pipeline::Picker (docs/library.md, "From C++"). The
// tests build it against the installed package and run it on the demo's captures
// (tests/consumer). Usage: picker_step DATA_DIR STATE_DIR (DATA_DIR: the installed
// share/binpick; STATE_DIR: where the state is kept between runs).
#include <iostream>
#include <string>
#include <vector>

#include <binpick/error.hpp>
#include <binpick/io/pcd_io.hpp>
#include <binpick/pipeline/cell_setup.hpp>
#include <binpick/pipeline/picker.hpp>

int main(int argc, char** argv) try {
  if (argc != 3) {
    std::cerr << "usage: picker_step DATA_DIR STATE_DIR\n";
    return 2;
  }
  const std::string data = argv[1], state = argv[2];
  const auto cell = binpick::pipeline::load_cell(data + "/cells/default.yaml");  // the gripper from its URDF
  binpick::pipeline::Picker picker(cell, binpick::pipeline::cell_views(cell),
                                   binpick::planning::SweptVolumeDiscriminator::load(data + "/models/part_agnostic.json"));
  picker.load(state);  // resume where a saved Picker stopped (no state there: a fresh start)
  std::vector<int> taken;  // the ids (of the last step's detections) of the objects taken since
  for (int k = 0; k < 4; ++k) {
    // The capture: camera-frame points in metres (NaN: no return), and where it was taken.
    const auto capture = binpick::io::load_capture(data + "/sequences/demo/frame_00" + std::to_string(k) + ".pcd");
    const auto step = picker.step(capture.points, capture.T_world_camera, taken);
    taken.clear();
    for (const auto& warning : step.warnings) std::cerr << "warning: " << warning << "\n";
    std::cout << "step " << step.step << ": " << step.recognition.objects.size() << " objects";
    if (step.grasp && step.grasp->found()) {
      // candidates: the chosen grasp first, then the ranked alternatives, then the rejected ones.
      const auto& chosen = step.grasp->candidates.front();
      std::cout << "; grasp object " << chosen.object_id << ", opening " << chosen.opening << " m, joints [rad]";
      for (Eigen::Index i = 0; i < chosen.q.size(); ++i)
        std::cout << " " << step.joint_names[static_cast<std::size_t>(i)] << " " << chosen.q[i];
      // ... the robot moves to chosen.q, closes the gripper, lifts; then tells how it went:
      const bool held = true;
      picker.report_pick(step, held);
      if (held) taken.push_back(chosen.object_id);
    } else if (step.drag && step.drag->found()) {
      std::cout << "; no grasp: drag object " << step.drag->object_id << " by " << step.drag->distance << " m";
    }
    std::cout << "\n";
    picker.save(state);  // atomic: a crash leaves the last complete state
  }
  return 0;
} catch (const binpick::InputError& e) {  // bad input: names the file (or parameter) and field
  std::cerr << "error: " << e.what() << "\n";
  return 2;
} catch (const std::exception& e) {
  std::cerr << "error: " << e.what() << "\n";
  return 1;
}
