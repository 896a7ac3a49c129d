// binpick's Python module (_binpick, wrapped by the binpick package): the Picker and the core
// classes with numpy arrays in and out. Points are float32, N x 3 or H x W x 3 (an organized
// capture), camera frame, metres, NaN for no return; poses are 4 x 4 float64 arrays T_a_b.
// The GIL is released while binpick computes, so other Python threads run meanwhile.
// binpick.evaluate lives in a module of its own (binpick_eval_module.cpp): the evaluation
// links PCL's recognition module for the PCL reference, and with it PCL's io and VTK.

#include <cmath>
#include <cstring>
#include <filesystem>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "binpick/error.hpp"
#include "binpick/geometry/point_set.hpp"
#include "binpick/harness/sequence.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/perception/cvfh_crh_icp_estimator.hpp"
#include "binpick/perception/segmentation.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/picker.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"
#include "binpick/rigid_transform.hpp"
#include "binpick/version.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace binpick;

namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// N x 3 or H x W x 3 float32 to points; anything else is an InputError naming `name`.
std::vector<Eigen::Vector3f> to_points(const FloatArray& array, const char* name) {
  const bool shaped = (array.ndim() == 2 || array.ndim() == 3) && array.shape(array.ndim() - 1) == 3;
  if (!shaped) throw InputError("parameter", name, "must be an N x 3 or H x W x 3 array of points");
  std::vector<Eigen::Vector3f> points(static_cast<std::size_t>(array.size() / 3));
  std::memcpy(points.data()->data(), array.data(), points.size() * 3 * sizeof(float));
  for (const auto& p : points)
    if (std::isinf(p.x()) || std::isinf(p.y()) || std::isinf(p.z()))
      throw InputError("parameter", name, "holds an infinite coordinate");
  return points;
}

// A 4 x 4 rigid transform (binpick::rigid_transform: re-orthonormalized up to its tolerance);
// anything else is an InputError naming `name`. `as_given`: checked, but the matrix kept as it
// is, for Picker.step to re-orthonormalize and report.
Pose to_pose(const DoubleArray& array, const char* name, bool as_given = false) {
  if (array.ndim() != 2 || array.shape(0) != 4 || array.shape(1) != 4)
    throw InputError("parameter", name, "must be a 4 x 4 array");
  Mat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = *array.data(r, c);
  const Pose T = rigid_transform(m, "parameter", name);
  return as_given ? Pose(m) : T;
}

DoubleArray to_array(const Pose& T) {
  DoubleArray out({4, 4});
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) *out.mutable_data(r, c) = T.matrix()(r, c);
  return out;
}

py::object parse_json(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// One step's result: the C++ result (for the picture and the robot's feedback) and its report.
struct StepResult {
  pipeline::PickStepResult result;
  std::string report;  // STEP.json
};

py::list detections(const StepResult& s) {
  py::list out;
  for (const auto& t : s.result.recognition.objects) {
    py::dict d;
    d["id"] = t.id;
    d["T_world_object"] = to_array(t.detection.T_world_object);
    d["score"] = t.detection.score;
    d["pose_sigma_m"] = t.detection.pose_sigma;
    d["ambiguous"] = t.detection.ambiguous();
    py::list alternatives;
    for (const auto& T : t.detection.alternatives) alternatives.append(to_array(T));
    d["alternatives"] = alternatives;
    d["reused"] = t.reused;
    d["segment"] = t.detection.segment_id;
    out.append(d);
  }
  return out;
}

std::optional<DoubleArray> next_view(const StepResult& s) {
  if (!s.result.next_view || !s.result.next_view->plan.found()) return std::nullopt;
  const auto& plan = s.result.next_view->plan;
  return to_array(plan.candidates[static_cast<std::size_t>(plan.best)].T_world_camera);
}

// binpick.Error, InputError (a ValueError) and IoError (an OSError), from the library's exceptions.
void define_errors(py::module_& m) {
  // Error first: pybind11 tries the translators registered last first.
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<IoError> io_error(m, "IoError", PyExc_OSError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const IoError& e) {
      PyErr_SetString(io_error.ptr(), e.what());
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
}

// Cells and captures: load_cell, load_capture.
void define_cell(py::module_& m) {
  py::class_<pipeline::Cell>(m, "Cell", "A bin cell: bin, table, sensor, object, robot (a cell YAML file).")
      .def_property_readonly("source", [](const pipeline::Cell& c) { return c.source; })
      .def_property_readonly("T_world_camera", [](const pipeline::Cell& c) { return to_array(c.sensor.T_world_camera); },
                             "the cell's fixed sensor pose")
      .def_property_readonly("has_robot", [](const pipeline::Cell& c) { return c.robot.has_value(); });
  m.def("load_cell", [](const fs::path& path) { return pipeline::load_cell(path); }, py::arg("path"),
        "The cell of a YAML file. Raises InputError naming the file and field for a bad one.");

  m.def(
      "load_capture",
      [](const fs::path& path) {
        const auto capture = io::load_capture(path);
        FloatArray points = capture.organized()
                                ? FloatArray({static_cast<py::ssize_t>(capture.height), static_cast<py::ssize_t>(capture.width), py::ssize_t{3}})
                                : FloatArray({static_cast<py::ssize_t>(capture.points.size()), py::ssize_t{3}});
        std::memcpy(points.mutable_data(), capture.points.data()->data(), capture.points.size() * 3 * sizeof(float));
        return py::make_tuple(points, to_array(capture.T_world_camera));
      },
      py::arg("path"),
      "A PCD capture: (points, T_world_camera), points H x W x 3 float32 when organized (else N x 3), camera "
      "frame, NaN for no return; T_world_camera from the file's VIEWPOINT.");
}

// Recognition: the view database, the grasp discriminator, the estimator.
void define_recognition(py::module_& m) {
  py::class_<perception::ViewDatabase>(m, "ViewDatabase", "Partial views of the object with their CVFH and CRH signatures.")
      .def_static("load", [](const fs::path& path) { return perception::ViewDatabase::load(path); }, py::arg("path"))
      .def_static(
          "from_cell",
          [](const pipeline::Cell& cell, int threads) {
            py::gil_scoped_release release;
            return pipeline::cell_views(cell, threads);
          },
          py::arg("cell"), py::arg("threads") = 2, "Rendered from the cell's object (as `binpick views`).")
      .def("save", &perception::ViewDatabase::save, py::arg("path"))
      .def("__len__", [](const perception::ViewDatabase& v) { return v.views().size(); })
      .def_property_readonly("object_diameter", &perception::ViewDatabase::object_diameter)
      .def_property_readonly(
          "object", [](const perception::ViewDatabase& v) { return v.object().name; },
          "the name of the object the views were rendered from (empty for views from scans)");

  py::class_<planning::SweptVolumeDiscriminator>(m, "SweptVolumeDiscriminator",
                                                 "The grasp discriminator: success probability from the points in the fingers' swept volume.")
      .def_static("load", [](const fs::path& path) { return planning::SweptVolumeDiscriminator::load(path); }, py::arg("path"))
      .def("probability", &planning::SweptVolumeDiscriminator::probability, py::arg("feature"))
      .def_property_readonly("feature_size", &planning::SweptVolumeDiscriminator::feature_size);

  py::class_<perception::CvfhCrhIcpEstimator>(m, "CvfhCrhIcpEstimator",
                                              "Pose estimation of segments: CVFH + CRH against the view database, then ICP.")
      .def(py::init([](const pipeline::Cell& cell, perception::ViewDatabase views, int threads) {
             const double diameter = views.object_diameter();
             return perception::CvfhCrhIcpEstimator(std::move(views), pipeline::estimator_params(cell, diameter, threads));
           }),
           py::arg("cell"), py::arg("views"), py::arg("threads") = 2, "The estimator with the cell's settings.")
      .def(
          "estimate",
          [](const perception::CvfhCrhIcpEstimator& e, const std::vector<FloatArray>& segments_world, const DoubleArray& T_world_camera) {
            std::vector<perception::Segment> segments;
            for (const auto& array : segments_world) {
              perception::Segment segment;
              segment.id = static_cast<int>(segments.size());
              segment.points = to_points(array, "segments_world");
              segment.extents = geometry::oriented_extents(segment.points);
              segment.diameter = geometry::point_set_diameter(segment.points);
              segments.push_back(std::move(segment));
            }
            const Pose T = to_pose(T_world_camera, "T_world_camera");
            perception::EstimationResult found;
            {
              py::gil_scoped_release release;
              found = e.estimate(segments, T);
            }
            py::list out;
            for (const auto& d : found.detections) {
              py::dict item;
              item["segment"] = d.segment_id;
              item["T_world_object"] = to_array(d.T_world_object);
              item["score"] = d.score;
              item["pose_sigma_m"] = d.pose_sigma;
              item["ambiguous"] = d.ambiguous();
              py::list alternatives;
              for (const auto& T_alternative : d.alternatives) alternatives.append(to_array(T_alternative));
              item["alternatives"] = alternatives;
              out.append(item);
            }
            return out;
          },
          py::arg("segments_world"), py::arg("T_world_camera"),
          "The accepted detections of segments (each N x 3, world frame) of a capture taken from T_world_camera: "
          "[{segment, T_world_object (4 x 4), score, pose_sigma_m, ambiguous, alternatives (4 x 4 each)}].");
}

// Picking steps: StepResult and the Picker.
void define_picking(py::module_& m) {
  py::class_<StepResult>(m, "StepResult", "One picking step's result.")
      .def_property_readonly("step", [](const StepResult& s) { return s.result.step; })
      .def_property_readonly("incremental", [](const StepResult& s) { return s.result.incremental; })
      .def_property_readonly("detections", &detections,
                             "[{id, T_world_object (4 x 4), score, reused, segment}], the recognized objects")
      .def_property_readonly("next_view", &next_view, "T_world_camera (4 x 4) of the next capture, or None")
      .def_property_readonly("warnings", [](const StepResult& s) { return s.result.warnings; },
                             "what the step went on with: the object's warnings, then the input checks' (a pose re-orthonormalized, ...)")
      .def_property_readonly("report", [](const StepResult& s) { return parse_json(s.report); },
                             "the STEP.json document (grasp with alternatives, drag, next view, timings)")
      .def_property_readonly("report_json", [](const StepResult& s) { return s.report; });

  py::class_<pipeline::Picker>(m, "Picker",
                               "Picking steps in memory: the recognizer (IncrementalRecognizer), the ViewPlanner, the grasp "
                               "selector (SweptVolumeDiscriminator and the index function) and their state.")
      .def(py::init([](pipeline::Cell cell, perception::ViewDatabase views,
                       std::optional<planning::SweptVolumeDiscriminator> model, int threads, std::optional<std::string> segmenter) {
             pipeline::PickerParams params;
             params.num_threads = threads;
             if (segmenter) params.segmenter = perception::segmenter_from_string(*segmenter);
             return pipeline::Picker(std::move(cell), std::move(views), std::move(model), params);
           }),
           py::arg("cell"), py::arg("views"), py::arg("model") = py::none(), py::arg("threads") = 2,
           py::arg("segmenter") = py::none())
      .def(
          "step",
          [](pipeline::Picker& p, const FloatArray& points_camera, const DoubleArray& T_world_camera, const std::vector<int>& picked) {
            const auto points = to_points(points_camera, "points_camera");
            const Pose T = to_pose(T_world_camera, "T_world_camera", true);
            StepResult s;
            {
              py::gil_scoped_release release;
              s.result = p.step(points, T, picked);
              s.report = pipeline::step_report(s.result);
            }
            return s;
          },
          py::arg("points_camera"), py::arg("T_world_camera"), py::arg("picked") = std::vector<int>{},
          "One step on a capture (camera frame, N x 3 or H x W x 3 float32, NaN allowed) taken from T_world_camera; "
          "picked: ids of the last step's detections the robot took since.")
      .def(
          "report_pick", [](pipeline::Picker& p, const StepResult& s, bool held) { p.report_pick(s.result, held); },
          py::arg("result"), py::arg("held"), "What the robot's try of the result's chosen grasp did.")
      .def("report_last_pick", &pipeline::Picker::report_last_pick, py::arg("held"),
           "The same for the last step's chosen grasp as the state holds it (a Picker loaded from a saved state).")
      .def(
          "report_drag", [](pipeline::Picker& p, const StepResult& s, double moved) { p.report_drag(s.result, moved); },
          py::arg("result"), py::arg("moved"), "How far [m] the result's drag moved its part.")
      .def(
          "save_picture",
          [](const pipeline::Picker& p, const StepResult& s, const fs::path& path) { p.save_picture(s.result, path); },
          py::arg("result"), py::arg("path"), "The step's top view (PNG), as the paper's Fig. 7.")
      .def("save", &pipeline::Picker::save, py::arg("dir"), "The state into dir/state.bin, atomically.")
      .def("load", &pipeline::Picker::load, py::arg("dir"), py::arg("must_exist") = false,
           "The state saved in dir (none there: a fresh start, or with must_exist an InputError).")
      .def("reset", &pipeline::Picker::reset, "Forgets every step: the next one recognizes in full.")
      .def_property_readonly("steps", &pipeline::Picker::steps);
}

// The simulated cell: simulate.
void define_simulation(py::module_& m) {
  m.def(
      "simulate",
      [](const pipeline::Cell& cell, const fs::path& out, int count, int picks, std::uint64_t seed, int captures, bool noise,
         bool planned_views, int threads, bool overwrite) {
        harness::SequenceParams params;
        params.count = count, params.picks = picks, params.seed = seed, params.captures = captures;
        params.noise = noise, params.planned_views = planned_views, params.num_threads = threads, params.overwrite = overwrite;
        py::gil_scoped_release release;
        const auto r = harness::simulate_sequence(cell, params, out);
        return std::make_tuple(r.frames, r.picks_held);
      },
      py::arg("cell"), py::arg("out"), py::arg("count") = 9, py::arg("picks") = 2, py::arg("seed") = 1, py::arg("captures") = 1,
      py::arg("noise") = true, py::arg("planned_views") = false, py::arg("threads") = 2, py::arg("overwrite") = false,
      "Drops a pile into the simulated cell, then captures and picks, recording a sequence in `out` (as `binpick "
      "simulate`). Returns (frames, picks held).");
}

}  // namespace

PYBIND11_MODULE(_binpick, m) {
  m.doc() = "binpick: iterative visual recognition for learning-based randomized bin-picking (Harada et al.)";
  m.attr("__version__") = kVersion;
  define_errors(m);
  define_cell(m);
  define_recognition(m);
  define_picking(m);
  define_simulation(m);
}
