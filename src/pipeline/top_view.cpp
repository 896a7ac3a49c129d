#include "top_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace binpick::pipeline::detail {
namespace {

const cv::Scalar kFrameColour(235, 235, 235);

// The longest of 1, 2, 5 x 10^k metres that is at most `at_most`.
double round_length(double at_most) {
  const double decade = std::pow(10.0, std::floor(std::log10(at_most)));
  for (double f : {5.0, 2.0, 1.0})
    if (f * decade <= at_most) return f * decade;
  return decade;
}

std::string length_label(double metres) {
  char s[32];
  if (metres >= 1) std::snprintf(s, sizeof s, "%g m", metres);
  else if (metres >= 0.01) std::snprintf(s, sizeof s, "%g cm", metres * 100);
  else std::snprintf(s, sizeof s, "%g mm", metres * 1000);
  return s;
}

}  // namespace

TopView::TopView(const geometry::Bin& bin, int width, int height, double margin)
    : bin_(bin),
      T_bin_world_(bin.T_world_bin.inverse()),
      scale_(std::min(width / (bin.inner_size.x() + 2 * margin), height / (bin.inner_size.y() + 2 * margin))),
      centre_(width / 2.0, height / 2.0),
      image_(height, width, CV_8UC3, cv::Scalar(30, 30, 30)) {}

cv::Point2d TopView::pixel(const Vec3& p_world) const {
  const Vec3 q = T_bin_world_ * p_world;
  return {centre_.x + q.x() * scale_, centre_.y - q.y() * scale_};
}

cv::Point TopView::point(const Vec3& p_world) const {
  const cv::Point2d p = pixel(p_world);
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

bool TopView::inside(const cv::Point2d& p) const { return p.x >= 0 && p.y >= 0 && p.x < image_.cols && p.y < image_.rows; }

void TopView::text(const std::string& s, cv::Point at, const cv::Scalar& colour, double size) {
  cv::putText(image_, s, at, cv::FONT_HERSHEY_SIMPLEX, size, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(image_, s, at, cv::FONT_HERSHEY_SIMPLEX, size, colour, 1, cv::LINE_AA);
}

void TopView::draw_frame() {
  const Vec3 h = bin_.inner_size / 2;
  std::vector<cv::Point> outline;
  for (const auto& corner : {Vec3(-h.x(), -h.y(), 0), Vec3(h.x(), -h.y(), 0), Vec3(h.x(), h.y(), 0), Vec3(-h.x(), h.y(), 0)})
    outline.push_back(point(bin_.T_world_bin * corner));
  cv::polylines(image_, outline, true, kFrameColour, 1, cv::LINE_AA);
  // Scale bar, bottom right; the bin frame's axes, bottom left.
  const double length = round_length(0.25 * image_.cols / scale_);
  const int bar = static_cast<int>(std::lround(length * scale_));
  const cv::Point end(image_.cols - 12, image_.rows - 12), start(end.x - bar, end.y);
  cv::line(image_, start, end, kFrameColour, 2);
  for (const auto& tick : {start, end}) cv::line(image_, tick - cv::Point(0, 4), tick + cv::Point(0, 4), kFrameColour, 2);
  text(length_label(length), start + cv::Point(bar / 2 - 18, -8), kFrameColour);
  const cv::Point origin(16, image_.rows - 16);
  cv::arrowedLine(image_, origin, origin + cv::Point(36, 0), cv::Scalar(80, 80, 255), 2, cv::LINE_AA, 0, 0.25);
  cv::arrowedLine(image_, origin, origin - cv::Point(0, 36), cv::Scalar(80, 220, 80), 2, cv::LINE_AA, 0, 0.25);
  text("x", origin + cv::Point(40, 4), cv::Scalar(80, 80, 255));
  text("y", origin + cv::Point(-4, -40), cv::Scalar(80, 220, 80));
  text("bin frame, from above", origin + cv::Point(52, 4), kFrameColour, 0.35);
}

void TopView::draw_pointer(const Vec3& p_world, const cv::Scalar& colour, const std::string& label) {
  const cv::Point2d target = pixel(p_world), from = pixel(bin_.T_world_bin.translation());
  cv::Point2d head = target;
  if (!inside(target)) {  // to the border, along the line from the bin's centre
    const cv::Point2d d = target - from;
    double t = 1;
    const double margin = 8;
    if (d.x > 0) t = std::min(t, (image_.cols - margin - from.x) / d.x);
    if (d.x < 0) t = std::min(t, (margin - from.x) / d.x);
    if (d.y > 0) t = std::min(t, (image_.rows - margin - from.y) / d.y);
    if (d.y < 0) t = std::min(t, (margin - from.y) / d.y);
    head = from + t * d;
  }
  const cv::Point h(static_cast<int>(std::lround(head.x)), static_cast<int>(std::lround(head.y)));
  if (inside(target)) {
    cv::circle(image_, h, 7, colour, 2, cv::LINE_AA);
    cv::drawMarker(image_, h, colour, cv::MARKER_CROSS, 10, 1);
  } else {
    const cv::Point2d back = head - 30.0 * (target - from) / std::max(1e-9, cv::norm(target - from));
    cv::arrowedLine(image_, cv::Point(static_cast<int>(back.x), static_cast<int>(back.y)), h, colour, 2, cv::LINE_AA, 0, 0.35);
  }
  // The label inside the view, beside the head.
  int baseline = 0;
  const int width = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &baseline).width;
  const int x = h.x > image_.cols / 2 ? h.x - 12 - width : h.x + 12;  // towards the view's middle
  const cv::Point at(std::clamp(x, 4, std::max(4, image_.cols - width - 4)), std::clamp(h.y - 10, 14, image_.rows - 6));
  text(label, at, colour);
}

cv::Mat TopView::with_legend(const std::vector<std::string>& title, const std::vector<LegendEntry>& entries) const {
  // The title's lines, then the entries in columns as wide as the widest label, rows of 18 px.
  const double size = 0.38;
  int baseline = 0, widest = 0;
  for (const auto& e : entries) widest = std::max(widest, cv::getTextSize(e.label, cv::FONT_HERSHEY_SIMPLEX, size, 1, &baseline).width);
  const int column = widest + 34, row = 18, columns = std::max(1, (image_.cols - 8) / column);
  const int rows = (static_cast<int>(entries.size()) + columns - 1) / columns;
  const int top = image_.rows + 6 + static_cast<int>(title.size()) * row;
  cv::Mat out(top + rows * row + 8, image_.cols, CV_8UC3, cv::Scalar(18, 18, 18));
  image_.copyTo(out(cv::Rect(0, 0, image_.cols, image_.rows)));
  for (std::size_t l = 0; l < title.size(); ++l)
    cv::putText(out, title[l], cv::Point(8, image_.rows + 6 + static_cast<int>(l + 1) * row - 4), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                kFrameColour, 1, cv::LINE_AA);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const cv::Point at(8 + static_cast<int>(i % columns) * column, top + static_cast<int>(i / columns) * row + 14);
    const cv::Point mark = at + cv::Point(6, -4);
    switch (e.mark) {
      case LegendEntry::Mark::Box: cv::rectangle(out, cv::Rect(mark.x - 5, mark.y - 5, 11, 11), e.colour, cv::FILLED); break;
      case LegendEntry::Mark::Line: cv::line(out, mark - cv::Point(6, 0), mark + cv::Point(6, 0), e.colour, 2, cv::LINE_AA); break;
      case LegendEntry::Mark::Ring: cv::circle(out, mark, 5, e.colour, 2, cv::LINE_AA); break;
      case LegendEntry::Mark::Cross: cv::drawMarker(out, mark, e.colour, cv::MARKER_CROSS, 9, 1); break;
    }
    cv::putText(out, e.label, at + cv::Point(18, 0), cv::FONT_HERSHEY_SIMPLEX, size, kFrameColour, 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace binpick::pipeline::detail
