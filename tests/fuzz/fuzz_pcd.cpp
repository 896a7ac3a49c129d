// The PCD loading path (PCL's reader and binpick's checks): odd first byte, a capture
// (load_capture); even, a ground-truth label image (load_labels).
#include "binpick/error.hpp"
#include "binpick/io/pcd_io.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto path = binpick::fuzz::write_file("input.pcd", binpick::fuzz::as_string(data + 1, size - 1));
  try {
    if (data[0] % 2)
      binpick::io::load_capture(path);
    else
      binpick::io::load_labels(path);
  } catch (const binpick::InputError&) {
  }
  return 0;
}
