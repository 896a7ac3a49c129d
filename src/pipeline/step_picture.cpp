// The step picture (paper Fig. 7, with the step's decisions) drawn with OpenCV.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "binpick/error.hpp"
#include "binpick/pipeline/pick_step.hpp"
#include "top_view.hpp"
#include "write_png.hpp"

namespace binpick::pipeline {
namespace {

using detail::LegendEntry;
// BGR
const cv::Scalar kNew(60, 60, 230), kMerged(60, 190, 60), kEstimated(0, 220, 255), kReused(255, 255, 255),
    kAmbiguous(255, 80, 255), kGrasp(255, 230, 0), kDrag(0, 150, 255), kNextView(255, 160, 90);

// Brighter higher: `height` in [0, 1] of the cloud's height range.
cv::Scalar shaded(const cv::Scalar& colour, double height) {
  const double f = 0.45 + 0.55 * std::clamp(height, 0.0, 1.0);
  return {colour[0] * f, colour[1] * f, colour[2] * f};
}

// The convex outline of points in the view.
std::vector<cv::Point> outline(const detail::TopView& view, const std::vector<Vec3>& points_world) {
  std::vector<cv::Point> pixels, hull;
  for (const auto& p : points_world) pixels.push_back(view.point(p));
  if (pixels.size() >= 3) cv::convexHull(pixels, hull);
  return hull;
}

std::vector<Vec3> box_corners(const geometry::Primitive& box, const Pose& T_world_parent) {
  std::vector<Vec3> corners;
  for (int k = 0; k < 8; ++k) {
    const Vec3 local((k & 1 ? 1 : -1) * box.size.x(), (k & 2 ? 1 : -1) * box.size.y(), (k & 4 ? 1 : -1) * box.size.z());
    corners.push_back(T_world_parent * box.T_parent_primitive * local);
  }
  return corners;
}

std::string fixed(double v, int digits) {
  char s[32];
  std::snprintf(s, sizeof s, "%.*f", digits, v);
  return s;
}

}  // namespace

namespace {

void draw_cloud(detail::TopView& view, const PickStepResult& result, const Pose& T_bin_world) {
  // The merged cloud from above: new points red, then the merged previous ones green over them
  // (what did not change), each lower points first; brighter higher (over the bottom, against
  // the highest point, at least 3 cm).
  const auto& merged = result.recognition.merged;
  std::vector<std::size_t> order(merged.points.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> heights(merged.points.size());
  double highest = 0.03;
  for (std::size_t i = 0; i < heights.size(); ++i)
    highest = std::max(highest, heights[i] = (T_bin_world * merged.points[i].cast<double>()).z());
  for (auto& h : heights) h /= highest;
  const auto current = static_cast<std::size_t>(merged.current_points);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return (a >= current) != (b >= current) ? a < b : heights[a] < heights[b];
  });
  const int dot = std::max(1, static_cast<int>(std::lround(0.002 * view.pixels_per_metre())));  // the clouds' 2 mm voxels
  for (std::size_t i : order) {
    const cv::Point2d p = view.pixel(merged.points[i].cast<double>());
    if (!view.inside(p)) continue;
    cv::rectangle(view.image(), cv::Rect(static_cast<int>(p.x) - dot / 2, static_cast<int>(p.y) - dot / 2, dot, dot),
                  shaded(i < current ? kNew : kMerged, heights[i]), cv::FILLED);
  }
}

void draw_detections(detail::TopView& view, const PickStepResult& result, const std::vector<Eigen::Vector3f>& model_points, int& reused,
                     int& ambiguous) {
  // Detections: their model's outline, id and score (ambiguous ones with "?" and their
  // alternatives' centres).
  for (const auto& o : result.recognition.objects) {
    const auto& d = o.detection;
    std::vector<Vec3> posed;
    for (const auto& m : model_points) posed.push_back(d.T_world_object * m.cast<double>());
    const auto hull = outline(view, posed);
    if (hull.empty()) continue;
    reused += o.reused;
    ambiguous += d.ambiguous();
    const cv::Scalar colour = d.ambiguous() ? kAmbiguous : o.reused ? kReused : kEstimated;
    cv::polylines(view.image(), hull, true, colour, d.ambiguous() ? 2 : 1, cv::LINE_AA);
    for (const auto& T : d.alternatives) cv::drawMarker(view.image(), view.point(T.translation()), kAmbiguous, cv::MARKER_TILTED_CROSS, 7, 1);
    const auto top = *std::min_element(hull.begin(), hull.end(), [](const cv::Point& a, const cv::Point& b) { return a.y < b.y; });
    view.text(std::to_string(o.id) + (d.ambiguous() ? "? " : " ") + fixed(d.score, 2), top + cv::Point(-8, -4), colour, 0.38);
  }
}

// Returns what the step decided, in words.
std::string draw_decision(detail::TopView& view, const PickStepResult& result, const Pose& T_bin_world, const StepPictureParams& params) {
  // The chosen grasp: its two fingers at the opening, and the approach towards the grasp.
  std::string decision = "no robot in the cell: no grasp chosen";
  if (result.grasp && result.grasp->found()) {
    const auto& c = result.grasp->candidates.front();
    // Each finger outlined, its pad (the last 15 mm to the tip) filled.
    for (const auto& finger : params.gripper.fingers(c.opening)) {
      const auto hull = outline(view, box_corners(finger, c.T_world_tool));
      if (!hull.empty()) cv::polylines(view.image(), hull, true, kGrasp, 1, cv::LINE_AA);
      const double pad = std::min(0.0075, finger.size.z());
      Pose T_tool_pad = finger.T_parent_primitive;
      T_tool_pad.translation().z() = -pad;
      const auto tip = outline(view, box_corners(geometry::Primitive::box(Vec3(finger.size.x(), finger.size.y(), pad), T_tool_pad),
                                                 c.T_world_tool));
      if (!tip.empty()) cv::fillConvexPoly(view.image(), tip, kGrasp, cv::LINE_AA);
    }
    const Vec3 tool = c.T_world_tool.translation(), approach = c.T_world_tool.linear().col(2);
    const cv::Point at = view.point(tool), from = view.point(tool - 0.06 * approach);
    if (cv::norm(at - from) > 4) cv::arrowedLine(view.image(), from, at, kGrasp, 2, cv::LINE_AA, 0, 0.3);
    cv::circle(view.image(), at, 3, kGrasp, cv::FILLED, cv::LINE_AA);
    decision = "grasp object " + std::to_string(c.object_id) + ", opening " + fixed(c.opening * 1000, 0) + " mm" +
               (c.probability >= 0 ? ", p " + fixed(c.probability, 2) : "");
  } else if (result.grasp) {
    decision = "no grasp found";
  }
  if (result.drag && result.drag->found() && result.drag->T_world_tool_path.size() >= 2) {
    const auto& path_world = result.drag->T_world_tool_path;
    cv::arrowedLine(view.image(), view.point(path_world.front().translation()), view.point(path_world.back().translation()), kDrag, 2,
                    cv::LINE_AA, 0, 0.2);
    decision += "; drag object " + std::to_string(result.drag->object_id) + " by " + fixed(result.drag->distance * 100, 1) + " cm";
  }
  if (result.next_view && result.next_view->plan.found()) {
    const auto& plan = result.next_view->plan;
    const Vec3 camera = plan.candidates[static_cast<std::size_t>(plan.best)].T_world_camera.translation();
    view.draw_pointer(camera, kNextView, "next view, " + fixed((T_bin_world * camera).z(), 2) + " m up");
  }
  return decision;
}

}  // namespace

void save_step_picture(const PickStepResult& result, const geometry::Bin& bin,
                       const std::vector<Eigen::Vector3f>& model_points, const std::filesystem::path& path,
                       const StepPictureParams& params) {
  if (params.width < 64 || params.height < 48)
    throw InputError("parameter", "picture", "width and height must be at least 64 x 48 pixels");
  detail::TopView view(bin, params.width, params.height, 0.02);
  const Pose T_bin_world = bin.T_world_bin.inverse();

  draw_cloud(view, result, T_bin_world);
  int reused = 0, ambiguous = 0;
  draw_detections(view, result, model_points, reused, ambiguous);
  const std::string decision = draw_decision(view, result, T_bin_world, params);
  view.draw_frame();

  const std::vector<std::string> title{
      "step " + std::to_string(result.step) + (result.incremental ? " (incremental): " : " (full): ") +
          std::to_string(result.recognition.objects.size()) + " detections, " + std::to_string(reused) + " reused, " +
          std::to_string(ambiguous) + " ambiguous",
      decision};
  const std::vector<LegendEntry> legend{
      {kNew, "new points"},
      {kMerged, "merged previous points"},
      {shaded(kNew, 0), "darker: lower"},
      {kEstimated, "id score: estimated", LegendEntry::Mark::Line},
      {kReused, "pose reused", LegendEntry::Mark::Line},
      {kAmbiguous, "ambiguous (x: alternatives)", LegendEntry::Mark::Line},
      {kGrasp, "grasp: fingers, pads, approach"},
      {kDrag, "drag", LegendEntry::Mark::Line},
      {kNextView, "next view (camera)", LegendEntry::Mark::Ring},
  };
  detail::write_png(view.with_legend(title, legend), path);
}

}  // namespace binpick::pipeline
