// Reads the installed demo's cell and first capture through binpick::io alone.
// Usage: io_consumer DATA_DIR (the installed share/binpick)
#include <iostream>

#include <binpick/io/cell_config.hpp>
#include <binpick/io/pcd_io.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: io_consumer DATA_DIR\n";
    return 2;
  }
  const std::string demo = std::string(argv[1]) + "/sequences/demo/";
  const auto cell = binpick::io::load_cell_config(demo + "cell.yaml");
  const auto capture = binpick::io::load_capture(demo + "frame_000.pcd");
  std::cout << "binpick::io: " << capture.width << " x " << capture.height << " capture, bin "
            << cell.bin.inner_size.transpose() << " m\n";
  return capture.organized() && capture.points.size() == std::size_t{capture.width} * capture.height ? 0 : 1;
}
