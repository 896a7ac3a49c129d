#pragma once
// Internal: what the pictures of the bin share (the step's, the view plan's): a top view in the
// bin frame (x right, y up) with the bin's outline, a scale bar and the frame's axes, and a
// legend band below it.
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "binpick/geometry/cell_geometry.hpp"

namespace binpick::pipeline::detail {

struct LegendEntry {
  enum class Mark { Box, Line, Ring, Cross };
  cv::Scalar colour;  // BGR
  std::string label;
  Mark mark = Mark::Box;
};

class TopView {
 public:
  /// A width x height view centred on the bin, `margin` [m] around its inner rectangle at least.
  TopView(const geometry::Bin& bin, int width, int height, double margin);

  cv::Mat& image() { return image_; }
  double pixels_per_metre() const { return scale_; }
  /// Where a world point lies in the view (along the bin's z).
  cv::Point2d pixel(const Vec3& p_world) const;
  cv::Point point(const Vec3& p_world) const;
  bool inside(const cv::Point2d& p) const;

  /// The bin's inner rectangle, the scale bar and the bin frame's axes (drawn last, on top).
  void draw_frame();
  /// An arrow from the bin's centre to `p_world` ending at the view's border where it lies
  /// outside, with its label at the arrow's head.
  void draw_pointer(const Vec3& p_world, const cv::Scalar& colour, const std::string& label);
  /// Small text with a dark outline, legible on any background.
  void text(const std::string& s, cv::Point at, const cv::Scalar& colour, double size = 0.4);

  /// The view with a legend band below it: the title's lines, then the entries.
  cv::Mat with_legend(const std::vector<std::string>& title, const std::vector<LegendEntry>& entries) const;

 private:
  geometry::Bin bin_;
  Pose T_bin_world_;
  double scale_ = 1;  // [px / m]
  cv::Point2d centre_;
  cv::Mat image_;
};

}  // namespace binpick::pipeline::detail
