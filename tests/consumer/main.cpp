// A downstream project: built against the installed binpick with Eigen's headers only (no
// PCL or OpenCV on its include path), it runs a whole picking step on the
// installed demo capture and exits 0 when the step recognizes objects and the header
// templates work on the controller's own point type.
// Usage: consumer DATA_DIR (the installed share/binpick)
#include <cstdint>
#include <iostream>
#include <vector>

// PCL's and OpenCV's headers are outside the compiler's default paths on Debian (pcl-1.13/,
// opencv4/): only a dependency that leaked into binpick's interface would put them on it.
#if __has_include(<pcl/point_types.h>) || __has_include(<opencv2/core.hpp>)
#error "PCL's or OpenCV's headers are on the consumer's include path: binpick's interface leaks them"
#endif

#include <binpick/eval/discriminator_evaluation.hpp>
#include <binpick/geometry/industrial_parts.hpp>
#include <binpick/geometry/polyhedron.hpp>
#include <binpick/io/cell_config.hpp>
#include <binpick/io/pcd_io.hpp>
#include <binpick/pipeline/cell_setup.hpp>
#include <binpick/perception/nearest_neighbors.hpp>
#include <binpick/pipeline/picker.hpp>
#include <binpick/version.hpp>
#ifdef WITH_SIM
#include <binpick/sim/bin_physics.hpp>
#endif

namespace {

struct ControllerPoint {  // a robot controller's own point type
  float x, y, z;
  std::uint8_t r, g, b;
};

// The kd-tree built from the controller's points (instantiated here, from the installed
// headers) finds each point itself.
bool kd_tree_on_own_points(const std::vector<Eigen::Vector3f>& capture) {
  std::vector<ControllerPoint> points;
  for (const auto& p : capture)
    if (p.allFinite()) points.push_back({p.x(), p.y(), p.z(), 0, 0, 0});
  const binpick::perception::NearestNeighbors tree(points);
  for (std::size_t i = 0; i < points.size(); i += 97)
    if (tree.nearest(binpick::position_of(points[i])).squared_distance != 0) return false;
  return !points.empty() && tree.size() == points.size();
}

}  // namespace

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
  const auto cell = binpick::pipeline::read_cell(demo + "cell.yaml");
  binpick::pipeline::Picker picker(cell, binpick::pipeline::cell_views(cell));
  const auto capture = binpick::io::load_capture(demo + "frame_000.pcd");
  const auto step = picker.step(capture.points, capture.T_world_camera);
  std::cout << "binpick " << binpick::kVersion << ": " << sphere.vertices.size() << " view directions, capacity "
            << capacity << ", " << step.recognition.objects.size() << " objects recognized in the demo capture\n";
  const bool templates = kd_tree_on_own_points(capture.points);
  // The eval component: a ranking with every success above every failure has ROC AUC 1.
  const bool eval = binpick::eval::roc_auc({0.2, 0.9, 0.4, 0.7}, {false, true, false, true}) == 1.0;
  std::cout << "eval component: " << (eval ? "ok" : "FAILED") << "\n";
  std::cout << "kd-tree on the controller's own points: " << (templates ? "ok" : "FAILED") << "\n";
  return sphere.vertices.size() == 42 && bolt.mesh.is_watertight() && capacity > 0 && step.recognition.objects.size() >= 5 &&
                 templates && eval
             ? 0
             : 1;
}
