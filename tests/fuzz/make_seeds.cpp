// Writes the binary and generated seeds of the fuzz corpus (tests/fuzz/corpus/TARGET/): a
// small step state, view database, discriminator model and PCD files, made with binpick's
// own writers. The text seeds (cells, JSON) are plain files in the corpus. Run once by hand
// (tests/fuzz/run.sh --seeds); its output is committed.
// Usage: fuzz_make_seeds CORPUS_DIR
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/perception/view_database.hpp"
#include "binpick/pipeline/step_state.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/planning/swept_volume.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"

namespace fs = std::filesystem;
using binpick::Pose;
using binpick::Vec3;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The seed for the targets that take a selector byte first.
void write_seed(const fs::path& path, const std::string& bytes, int selector = -1) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  if (selector >= 0) out.put(static_cast<char>(selector));
  out << bytes;
}

// A w x h grid of points 4 mm apart at depth z (camera frame), slightly uneven.
std::vector<Eigen::Vector3f> grid_points(int w, int h, float z) {
  std::vector<Eigen::Vector3f> pts;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      pts.emplace_back(0.004f * static_cast<float>(u - w / 2), 0.004f * static_cast<float>(v - h / 2), z + 0.001f * static_cast<float>((u * v) % 3));
  return pts;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path corpus = argv[1], tmp = fs::temp_directory_path() / "binpick-fuzz-seeds";
  fs::create_directories(tmp);

  // PCD: an organized capture with NaN and a VIEWPOINT, and a label image.
  binpick::io::CapturedCloud capture;
  capture.T_world_camera = Pose(Eigen::Translation3d(0, 0, 0.7)) * Eigen::AngleAxisd(M_PI, Vec3::UnitX());
  capture.points = grid_points(8, 6, 0.6f);
  capture.points[5].setConstant(NAN);
  capture.width = 8;
  capture.height = 6;
  binpick::io::save_capture(capture, tmp / "capture.pcd");
  write_seed(corpus / "pcd" / "capture", read(tmp / "capture.pcd"), 1);
  std::vector<int> ids(48, -1);
  for (int i = 10; i < 20; ++i) ids[static_cast<std::size_t>(i)] = 3;
  binpick::io::save_labels(ids, 8, 6, tmp / "labels.pcd");
  write_seed(corpus / "pcd" / "labels", read(tmp / "labels.pcd"), 0);

  // View database: two recorded views of a small plate.
  std::vector<binpick::perception::RecordedView> views(2);
  views[0].points = grid_points(12, 10, 0.5f);
  views[0].T_camera_object = Pose(Eigen::Translation3d(0, 0, 0.5));
  views[1].points = grid_points(10, 12, 0.5f);
  views[1].T_camera_object = Pose(Eigen::Translation3d(0, 0, 0.5)) * Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ());
  binpick::perception::ViewDatabaseParams vp;
  vp.voxel_size = 0.004;
  binpick::perception::ViewDatabase::from_recorded(views, vp).save(tmp / "db.views");
  const std::string db = read(tmp / "db.views");
  write_seed(corpus / "view_database" / "two_views", db.substr(28), 0);  // payload (the target adds header and checksum)
  write_seed(corpus / "view_database" / "two_views_file", db, 1);

  // Step state: two steps, a few merged points, one object, an occupancy map, a failed pick.
  binpick::pipeline::StepState state;
  state.steps = 2;
  state.object_diameter = 0.05;
  state.model_points = 120;
  state.sensor_poses = {capture.T_world_camera, capture.T_world_camera};
  for (const auto& p : grid_points(6, 5, 0.03f)) state.memory.points_world.push_back(p);
  state.memory.labels.assign(state.memory.points_world.size(), 0);
  binpick::perception::TrackedObject object;
  object.id = 0;
  object.detection.segment_id = 0;
  object.detection.T_world_object = Pose(Eigen::Translation3d(0, 0, 0.03));
  state.memory.objects.push_back(object);
  state.memory.next_object_id = 1;
  binpick::geometry::Bin bin;
  binpick::planning::OccupancyMap map(bin, {0.02});
  map.insert(state.memory.points_world, capture.T_world_camera.translation());
  state.occupancy_resolution = 0.02;
  state.occupancy = map.to_bytes();
  state.picks.failure_sites.push_back({Vec3(0, 0, 0.03), 2, true});
  state.picks.failed.emplace_back(0, 3);
  state.picks.stuck.push_back(Vec3(0.1, 0, 0.02));
  state.picks.last_object = 0;
  state.picks.last_grasp = 3;
  state.picks.last_T_world_object = object.detection.T_world_object;
  binpick::pipeline::save_step_state(state, tmp);
  const std::string st = read(binpick::pipeline::step_state_path(tmp));
  write_seed(corpus / "step_state" / "two_steps", st.substr(28), 0);
  write_seed(corpus / "step_state" / "two_steps_file", st, 1);

  // Discriminator models: both classifiers, small, on a separable synthetic rule.
  const binpick::planning::SweptVolume volume(binpick::geometry::GripperGeometry{}, binpick::geometry::Bin{});
  std::vector<binpick::planning::TrainingSample> trials;
  for (int i = 0; i < 40; ++i) {
    binpick::planning::TrainingSample t;
    t.feature.assign(static_cast<std::size_t>(volume.feature_size()), 0.0f);  // the grid's cells, then 7 values
    t.feature[static_cast<std::size_t>(i % volume.cell_count())] = i % 2 ? 0.9f : 0.0f;
    t.feature.back() = 0.1f * static_cast<float>(i % 10);
    t.success = i % 2 == 0;
    trials.push_back(t);
  }
  for (auto kind : {binpick::planning::ClassifierKind::LinearSvm, binpick::planning::ClassifierKind::RandomForest}) {
    binpick::planning::DiscriminatorParams dp;
    dp.kind = kind;
    dp.forest_trees = 3;
    dp.forest_max_depth = 3;
    const auto name = binpick::planning::to_string(kind);
    binpick::planning::SweptVolumeDiscriminator::train(trials, dp, {}).save(tmp / (name + ".json"));
    write_seed(corpus / "discriminator_model" / name, read(tmp / (name + ".json")));
  }
  fs::remove_all(tmp);
  std::printf("seeds written to %s\n", corpus.string().c_str());
  return 0;
}
