// binpick.evaluate's module (_binpick_eval), imported by the binpick package at the first
// call: the evaluation links PCL's recognition module (for the PCL reference estimator) and
// with it PCL's io and VTK, which `import binpick` does not load. Errors are binpick's: the
// translator _binpick registers serves this module too.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "binpick/eval/sequence_evaluation.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/perception/cvfh_crh_icp_estimator.hpp"
#include "binpick/pipeline/cell_setup.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace binpick;

namespace {

py::object parse_json(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// The recognition evaluation of a recorded sequence against its ground truth (binpick eval).
py::object evaluate(const fs::path& sequence, bool incremental, const std::optional<fs::path>& views_path, int threads) {
  std::string report;
  {
    py::gil_scoped_release release;
    const auto info = io::load_sequence_info(sequence / "sequence.json");
    const auto cell = pipeline::load_cell(sequence / info.cell);
    auto views = views_path ? perception::ViewDatabase::load(*views_path) : pipeline::cell_views(cell, threads);
    const double diameter = views.object_diameter();
    const perception::CvfhCrhIcpEstimator estimator(std::move(views), pipeline::estimator_params(cell, diameter, threads));
    eval::EvaluationParams params;
    params.recognition = pipeline::recognition_params(cell, estimator.database());
    params.incremental = incremental;
    const auto evaluation = eval::evaluate_sequence(sequence, estimator, params);
    // The same document `binpick eval --out` writes.
    const fs::path tmp = fs::temp_directory_path() / ("binpick-eval-" + std::to_string(::getpid()) + ".json");
    eval::save_evaluation(evaluation, tmp);
    std::ifstream in(tmp);
    report.assign(std::istreambuf_iterator<char>(in), {});
    fs::remove(tmp);
  }
  return parse_json(report);
}

}  // namespace

PYBIND11_MODULE(_binpick_eval, m) {
  m.def("evaluate", &evaluate, py::arg("sequence"), py::arg("incremental") = false, py::arg("views") = py::none(),
        py::arg("threads") = 2,
        "Recognition of a recorded sequence against its ground truth (as `binpick eval --out`): the evaluation document.");
}
