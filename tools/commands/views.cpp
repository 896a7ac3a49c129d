// binpick views: the ViewDatabase of an object, rendered or from recorded scans.
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/io/scan_list.hpp"
#include "binpick/perception/view_database.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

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

int run_views(const ViewsOptions& o) {
  const auto cell = pipeline::load_cell(o.cell, false);  // views need no robot
  perception::ViewDatabaseParams params;
  params.distance = o.distance;
  params.intrinsics = cell.sensor.camera.intrinsics;
  params.noise = o.noise;
  params.noise_model = cell.sensor.camera.noise;
  params.descriptors.our_cvfh = o.our_cvfh;
  params.num_threads = o.threads;
  perception::ViewDatabase db;
  if (o.scans) {
    std::vector<perception::RecordedView> views;
    for (const auto& scan : io::load_scan_list(*o.scans, cell.limits)) {
      perception::RecordedView view;
      view.T_camera_object = scan.T_camera_object;
      view.points = scan.capture.points;
      views.push_back(std::move(view));
    }
    db = perception::ViewDatabase::from_recorded(views, params);
  } else {
    io::ObjectConfig object = cell.object;
    if (o.object) {
      if (!fs::is_regular_file(*o.object)) throw InputError(o.object->string(), "--object", "mesh file not found");
      object = io::ObjectConfig{};
      object.mesh = fs::absolute(*o.object);
      object.scale = o.object_scale;
    }
    const auto model = io::load_object_model(object, cell.limits);
    print_warnings(model.warnings);
    db = perception::ViewDatabase::from_object(model, perception::scaled_to_object(params, model.mesh));
  }
  db.save(o.out);
  std::size_t descriptors = 0;
  for (const auto& v : db.views()) descriptors += v.descriptors.size();
  std::cout << "wrote " << o.out.string() << ": " << db.views().size() << " views, " << descriptors
            << " descriptors, " << db.model_points().size() << " model points, object diameter "
            << db.object_diameter() << " m\n";
  return 0;
}

}  // namespace

Command add_views(CLI::App& app) {
  auto o = std::make_shared<ViewsOptions>();
  CLI::App* cmd = app.add_subcommand("views", summary_of("views"));
  cmd->add_option("--cell", o->cell, "cell configuration (YAML): object, sensor intrinsics and noise")->required();
  cmd->add_option("--out", o->out, "output file (.views)")->required();
  cmd->add_option("--object", o->object, "object mesh file instead of the cell's object");
  cmd->add_option("--object-scale", o->object_scale, "unit scale of --object (0.001 for millimetres)")->check(CLI::PositiveNumber);
  cmd->add_option("--scans", o->scans, "recorded views (JSON list of PCD files with T_camera_object) instead of rendering");
  cmd->add_option("--distance", o->distance, "camera distance to the object centre [m] for rendered views")->check(CLI::PositiveNumber);
  cmd->add_flag("--our-cvfh", o->our_cvfh, "OUR-CVFH descriptors instead of CVFH");
  cmd->add_flag("--noise", o->noise, "render the views with the cell's sensor noise");
  cmd->add_option("--threads", o->threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_views(*o); }};
}

}  // namespace binpick::cli
