// A downstream project: built against the installed binpick with Eigen's headers only (no
// PCL or OpenCV on its include path), it runs a whole picking step on the
// installed demo capture and exits 0 when the step recognizes objects.
// Usage: consumer DATA_DIR (the installed share/binpick)
#include <iostream>

// PCL's and OpenCV's headers are outside the compiler's default paths on Debian (pcl-1.13/,
// opencv4/): only a dependency that leaked into binpick's interface would put them on it.
#if __has_include(<pcl/point_types.h>) || __has_include(<opencv2/core.hpp>)
#error "PCL's or OpenCV's headers are on the consumer's include path: binpick's interface leaks them"
#endif

#include <binpick/geometry/industrial_parts.hpp>
#include <binpick/geometry/polyhedron.hpp>
#include <binpick/io/cell_config.hpp>
#include <binpick/io/pcd_io.hpp>
#include <binpick/pipeline/cell_setup.hpp>
#include <binpick/pipeline/picker.hpp>
#include <binpick/version.hpp>
#ifdef WITH_SIM
#include <binpick/sim/bin_physics.hpp>
#endif

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: consumer DATA_DIR\n";
    return 2;
  }
  const std::string demo = std::string(argv[1]) + "/sequences/demo/";
  const auto sphere = binpick::geometry::icosphere(1);
  const auto bolt = binpick::geometry::make_part("hex_bolt");
  int capacity = 1;
#ifdef WITH_SIM
  binpick::geometry::ObjectModel model;
  model.name = bolt.name;
  model.mesh = bolt.mesh;
  model.collision = bolt.primitives;
  model.density = 7800;
  capacity = binpick::sim::BinPhysics(binpick::geometry::Bin{}, binpick::geometry::Table{}, model).capacity();
#endif
  // A picking step on the demo's first capture, as a cell controller runs one.
  const auto cell = binpick::io::load_cell_config(demo + "cell.yaml");
  binpick::pipeline::Picker picker(cell, binpick::pipeline::cell_views(cell));
  const auto capture = binpick::io::load_capture(demo + "frame_000.pcd");
  const auto step = picker.step(capture.points, capture.T_world_camera);
  std::cout << "binpick " << binpick::kVersion << ": " << sphere.vertices.size() << " view directions, capacity "
            << capacity << ", " << step.recognition.objects.size() << " objects recognized in the demo capture\n";
  return sphere.vertices.size() == 42 && bolt.mesh.is_watertight() && capacity > 0 && step.recognition.objects.size() >= 5 ? 0 : 1;
}
