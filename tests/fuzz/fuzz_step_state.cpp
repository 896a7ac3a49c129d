// `binpick step`'s state folder -> StepState, and its occupancy bytes -> OccupancyMap. The
// first byte picks the file: odd, the input as it is; even, the rest as the payload of a
// well-formed header and checksum.
#include "binpick/error.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/pipeline/step_state.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string rest = binpick::fuzz::as_string(data + 1, size - 1);
  constexpr char kMagic[9] = "BPSTATE\0";  // src/pipeline/step_state.cpp
  binpick::fuzz::write_file("state.bin", data[0] % 2 ? rest : binpick::fuzz::checksummed(kMagic, binpick::pipeline::kStepStateVersion, rest));
  try {
    const auto state = binpick::pipeline::load_step_state(binpick::fuzz::scratch_dir());
    if (state && !state->occupancy.empty())
      binpick::planning::OccupancyMap::from_bytes(binpick::geometry::Bin{}, {state->occupancy_resolution}, state->occupancy);
  } catch (const binpick::InputError&) {
  }
  return 0;
}
