// The step picture (paper Fig. 7) drawn with OpenCV.
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "binpick/error.hpp"
#include "binpick/pipeline/pick_step.hpp"
#include "write_png.hpp"

namespace binpick::pipeline {

void save_step_picture(const PickStepResult& result, const geometry::Bin& bin,
                       const std::vector<Eigen::Vector3f>& model_points, const std::filesystem::path& path,
                       const StepPictureParams& params) {
  if (!(params.cell_size > 0) || params.pixels_per_cell < 1)
    throw InputError("parameter", "picture", "cell_size and pixels_per_cell must be > 0");
  const int cols = static_cast<int>(std::ceil(bin.inner_size.x() / params.cell_size));
  const int rows = static_cast<int>(std::ceil(bin.inner_size.y() / params.cell_size));
  const int ppc = params.pixels_per_cell;
  const Pose T_bin_world = bin.T_world_bin.inverse();
  // Bin-frame x to the right, y up; pixel coordinates of a world point.
  const auto pixel = [&](const Eigen::Vector3d& p_world) {
    const Eigen::Vector3d q = T_bin_world * p_world;
    return cv::Point2d((q.x() + bin.inner_size.x() / 2) / params.cell_size * ppc,
                       (bin.inner_size.y() / 2 - q.y()) / params.cell_size * ppc);
  };
  cv::Mat image(rows * ppc, cols * ppc, CV_8UC3, cv::Scalar(40, 40, 40));
  const auto& merged = result.recognition.merged;
  const auto paint = [&](std::size_t begin, std::size_t end, const cv::Scalar& colour) {
    for (std::size_t i = begin; i < end; ++i) {
      const cv::Point2d p = pixel(merged.points[i].cast<double>());
      const int c = static_cast<int>(p.x) / ppc, r = static_cast<int>(p.y) / ppc;
      if (p.x < 0 || p.y < 0 || c >= cols || r >= rows) continue;
      cv::rectangle(image, cv::Rect(c * ppc, r * ppc, ppc, ppc), colour, cv::FILLED);
    }
  };
  const auto current = static_cast<std::size_t>(merged.current_points);
  paint(0, current, cv::Scalar(40, 40, 220));                    // red (BGR): newly captured
  paint(current, merged.points.size(), cv::Scalar(40, 180, 40));  // green: merged previous points
  for (const auto& o : result.recognition.objects) {
    std::vector<cv::Point> outline, hull;
    for (const auto& m : model_points) {
      const cv::Point2d p = pixel(o.detection.T_world_object * m.cast<double>());
      outline.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    }
    if (outline.size() < 3) continue;
    cv::convexHull(outline, hull);
    const cv::Scalar colour = o.reused ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 220, 255);
    cv::polylines(image, hull, true, colour, 1, cv::LINE_AA);
    cv::putText(image, std::to_string(o.id), hull.front(), cv::FONT_HERSHEY_SIMPLEX, 0.35, colour, 1, cv::LINE_AA);
  }
  detail::write_png(image, path);
}

}  // namespace binpick::pipeline
