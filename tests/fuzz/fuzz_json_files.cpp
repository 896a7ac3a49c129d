// The JSON files binpick reads: the first byte picks the reader (sequence.json, a frame's
// ground truth, a camera pose, a detections file, a recorded scan list, a training set).
#include "binpick/error.hpp"
#include "binpick/io/detections_io.hpp"
#include "binpick/io/scan_list.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto path = binpick::fuzz::write_file("input.json", binpick::fuzz::as_string(data + 1, size - 1));
  try {
    switch (data[0] % 6) {
      case 0: binpick::io::load_sequence_info(path); break;
      case 1: binpick::io::load_frame_truth(path); break;
      case 2: binpick::io::load_camera_pose(path); break;
      case 3: binpick::io::load_detections(path); break;
      case 4: binpick::io::load_scan_list(path); break;
      default: binpick::planning::load_training_set(path); break;
    }
  } catch (const binpick::InputError&) {
  }
  return 0;
}
