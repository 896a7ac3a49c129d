// A discriminator model file (JSON with OpenCV's model text) -> SweptVolumeDiscriminator,
// and one prediction with it.
#include <vector>

#include "binpick/error.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = binpick::fuzz::write_file("model.json", binpick::fuzz::as_string(data, size));
  try {
    const auto model = binpick::planning::SweptVolumeDiscriminator::load(path);
    model.probability(std::vector<float>(static_cast<std::size_t>(model.feature_size()), 0.5f));
  } catch (const binpick::InputError&) {
  }
  return 0;
}
