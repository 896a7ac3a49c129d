// binpick command line: parses arguments, builds Params, calls the library, prints results.
// Exit codes: 0 success, 2 bad input (message names the file and field), 1 any other failure.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include <CLI/CLI.hpp>

#include "binpick/error.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/io/scan_list.hpp"
#include "binpick/perception/view_database.hpp"
#include "binpick/version.hpp"
#ifdef BINPICK_WITH_SIM
#include "binpick/sim/sequence.hpp"
#endif

namespace {

namespace fs = std::filesystem;

void progress(const std::string& line) { std::cerr << "binpick: " << line << std::endl; }

struct PartsOptions {
  fs::path out;
  std::vector<std::string> names;
};

void add_parts(CLI::App& app, PartsOptions& o) {
  CLI::App* cmd = app.add_subcommand("parts", "Write the procedural industrial parts as binary STL files (metres)");
  cmd->add_option("--out", o.out, "output folder (created if missing)")->required();
  cmd->add_option("--name", o.names, "parts to write (default: all)")->check(CLI::IsMember(binpick::geometry::part_names()));
}

int run_parts(const PartsOptions& o) {
  fs::create_directories(o.out);
  const auto names = o.names.empty() ? binpick::geometry::part_names() : o.names;
  for (const auto& name : names) {
    const auto part = binpick::geometry::make_part(name);
    const fs::path path = o.out / (name + ".stl");
    binpick::io::save_stl(part.mesh, path);
    std::cout << "wrote " << path.string() << ": " << part.mesh.triangles.size() << " triangles, diameter "
              << part.mesh.diameter() << " m, " << part.primitives.size() << " collision primitives\n";
  }
  return 0;
}

struct ViewsOptions {
  fs::path cell;
  fs::path out;
  std::optional<fs::path> object;
  double object_scale = 1.0;
  std::optional<fs::path> scans;
  double distance = 0.6;
  bool our_cvfh = false;
  bool noise = false;
  int threads = 2;
};

void add_views(CLI::App& app, ViewsOptions& o) {
  CLI::App* cmd = app.add_subcommand("views", "Build the ViewDatabase: partial views of the object with CVFH and CRH descriptors");
  cmd->add_option("--cell", o.cell, "cell configuration (YAML): object, sensor intrinsics and noise")->required();
  cmd->add_option("--out", o.out, "output file (.views)")->required();
  cmd->add_option("--object", o.object, "object mesh file instead of the cell's object");
  cmd->add_option("--object-scale", o.object_scale, "unit scale of --object (0.001 for millimetres)")->check(CLI::PositiveNumber);
  cmd->add_option("--scans", o.scans, "recorded views (JSON list of PCD files with T_camera_object) instead of rendering");
  cmd->add_option("--distance", o.distance, "camera distance to the object centre [m] for rendered views")->check(CLI::PositiveNumber);
  cmd->add_flag("--our-cvfh", o.our_cvfh, "OUR-CVFH descriptors instead of CVFH");
  cmd->add_flag("--noise", o.noise, "render the views with the cell's sensor noise");
  cmd->add_option("--threads", o.threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
}

int run_views(const ViewsOptions& o) {
  const auto cell = binpick::io::load_cell_config(o.cell);
  binpick::perception::ViewDatabaseParams params;
  params.distance = o.distance;
  params.intrinsics = cell.sensor.camera.intrinsics;
  params.noise = o.noise;
  params.noise_model = cell.sensor.camera.noise;
  params.descriptors.our_cvfh = o.our_cvfh;
  params.num_threads = o.threads;
  binpick::perception::ViewDatabase db;
  if (o.scans) {
    std::vector<binpick::perception::RecordedView> views;
    for (const auto& scan : binpick::io::load_scan_list(*o.scans)) {
      binpick::perception::RecordedView view;
      view.T_camera_object = scan.T_camera_object;
      for (const auto& p : scan.capture.cloud) view.points.push_back(p.getVector3fMap());
      views.push_back(std::move(view));
    }
    db = binpick::perception::ViewDatabase::from_recorded(views, params);
  } else {
    binpick::io::ObjectConfig object = cell.object;
    if (o.object) {
      if (!fs::is_regular_file(*o.object)) throw binpick::InputError(o.object->string(), "--object", "mesh file not found");
      object = binpick::io::ObjectConfig{};
      object.mesh = fs::absolute(*o.object);
      object.scale = o.object_scale;
    }
    db = binpick::perception::ViewDatabase::from_mesh(binpick::io::load_object_model(object).mesh, params);
  }
  db.save(o.out);
  std::size_t descriptors = 0;
  for (const auto& v : db.views()) descriptors += v.descriptors.size();
  std::cout << "wrote " << o.out.string() << ": " << db.views().size() << " views, " << descriptors
            << " descriptors, " << db.model_points().size() << " model points, object diameter "
            << db.object_diameter() << " m\n";
  return 0;
}

#ifdef BINPICK_WITH_SIM
struct SimulateOptions {
  fs::path cell;
  std::optional<fs::path> object;
  double object_scale = 1.0;
  int count = 9;
  int picks = 2;
  std::uint64_t seed = 1;
  fs::path out;
  bool no_noise = false;
  bool force = false;
  int threads = 2;
};

void add_simulate(CLI::App& app, SimulateOptions& o) {
  CLI::App* cmd = app.add_subcommand("simulate", "Drop a pile in the simulated cell, then capture and pick, recording a sequence");
  cmd->add_option("--cell", o.cell, "cell configuration (YAML)")->required();
  cmd->add_option("--object", o.object, "object mesh file (STL, OBJ, PLY, DAE); replaces the cell's object");
  cmd->add_option("--object-scale", o.object_scale, "unit scale of --object (0.001 for millimetres)")->check(CLI::PositiveNumber);
  cmd->add_option("--count", o.count, "objects to drop")->check(CLI::Range(1, 1000));
  cmd->add_option("--picks", o.picks, "picks; the sequence has picks + 1 frames")->check(CLI::Range(0, 1000));
  cmd->add_option("--seed", o.seed, "seed of the drop and the sensor noise");
  cmd->add_option("--out", o.out, "output folder (must not exist unless --force)")->required();
  cmd->add_flag("--no-noise", o.no_noise, "ideal sensor: exact depths, no shadows");
  cmd->add_flag("--force", o.force, "replace an existing output folder");
  cmd->add_option("--threads", o.threads, "rendering threads (0: all cores)")->check(CLI::Range(0, 256));
}

int run_simulate(const SimulateOptions& o) {
  binpick::io::CellConfig cell = binpick::io::load_cell_config(o.cell);
  if (o.object) {
    if (!fs::is_regular_file(*o.object)) throw binpick::InputError(o.object->string(), "--object", "mesh file not found");
    cell.object = binpick::io::ObjectConfig{};
    cell.object.mesh = fs::absolute(*o.object);
    cell.object.scale = o.object_scale;
  }
  binpick::sim::SequenceParams params;
  params.count = o.count;
  params.picks = o.picks;
  params.seed = o.seed;
  params.noise = !o.no_noise;
  params.overwrite = o.force;
  params.num_threads = o.threads;
  params.progress = progress;
  const auto result = binpick::sim::simulate_sequence(cell, params, o.out);
  std::cout << "wrote " << result.frames << " frames to " << result.folder.string() << " (" << result.picks_held << "/"
            << o.picks << " picks held)\n";
  return 0;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"binpick: iterative visual recognition for learning-based randomized bin-picking"};
  app.set_version_flag("--version", std::string("binpick ") + binpick::kVersion);
  app.require_subcommand(1);
  PartsOptions parts;
  add_parts(app, parts);
  ViewsOptions views;
  add_views(app, views);
#ifdef BINPICK_WITH_SIM
  SimulateOptions simulate;
  add_simulate(app, simulate);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    if (app.got_subcommand("parts")) return run_parts(parts);
    if (app.got_subcommand("views")) return run_views(views);
#ifdef BINPICK_WITH_SIM
    if (app.got_subcommand("simulate")) return run_simulate(simulate);
#endif
  } catch (const binpick::InputError& e) {
    std::cerr << "binpick: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "binpick: error: " << e.what() << std::endl;
    return 1;
  }
  return 1;
}
