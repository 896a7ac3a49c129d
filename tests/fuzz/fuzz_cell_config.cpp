// Cell YAML -> CellConfig: every input either loads or is an InputError.
#include "binpick/error.hpp"
#include "binpick/io/cell_config.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = binpick::fuzz::write_file("cell.yaml", binpick::fuzz::as_string(data, size));
  try {
    binpick::io::load_cell_config(path);
  } catch (const binpick::InputError&) {
  }
  return 0;
}
