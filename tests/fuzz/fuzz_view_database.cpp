// A .views file -> ViewDatabase. The first byte picks the file: odd, the input as it is;
// even, the rest as the payload of a well-formed header and checksum.
#include "binpick/error.hpp"
#include "binpick/perception/view_database.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string rest = binpick::fuzz::as_string(data + 1, size - 1);
  constexpr char kMagic[9] = "BPVIEWS\n";  // src/perception/view_database.cpp
  const auto path = binpick::fuzz::write_file(
      "db.views", data[0] % 2 ? rest : binpick::fuzz::checksummed(kMagic, binpick::perception::kViewDatabaseVersion, rest));
  try {
    binpick::perception::ViewDatabase::load(path);
  } catch (const binpick::InputError&) {
  }
  return 0;
}
