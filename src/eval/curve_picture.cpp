#include "binpick/eval/curve_picture.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "pipeline/write_png.hpp"

namespace binpick::eval {

void save_learning_curve_picture(const std::vector<LearningCurvePoint>& curve, double reference_rate,
                                 const std::filesystem::path& path, const CurvePictureLabels& labels) {
  const int width = 640, height = 400, left = 70, right = 20, top = 30, bottom = 50;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int max_trials = curve.empty() ? 1 : std::max(1, curve.back().trials);
  const double lo = 0.5;  // success rates from 0.5 to 1
  const auto pixel = [&](double trials, double rate) {
    return cv::Point(left + static_cast<int>(std::lround(trials / max_trials * (width - left - right))),
                     top + static_cast<int>(std::lround((1.0 - (std::clamp(rate, lo, 1.0) - lo) / (1.0 - lo)) * (height - top - bottom))));
  };
  const cv::Scalar axis(60, 60, 60), grey(200, 200, 200), blue(200, 90, 30), orange(0, 140, 255);
  for (int k = 0; k <= 5; ++k) {
    const double rate = lo + k * 0.1;
    cv::line(image, pixel(0, rate), pixel(max_trials, rate), grey, 1);
    char label[16];
    std::snprintf(label, sizeof(label), "%.1f", rate);
    cv::putText(image, label, pixel(0, rate) + cv::Point(-40, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
  }
  cv::line(image, pixel(0, lo), pixel(max_trials, lo), axis, 1);
  cv::line(image, pixel(0, lo), pixel(0, 1.0), axis, 1);
  for (const auto& p : curve) {
    char label[16];
    std::snprintf(label, sizeof(label), "%d", p.trials);
    cv::putText(image, label, pixel(p.trials, lo) + cv::Point(-10, 20), cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
  }
  cv::putText(image, "training trials", cv::Point(width / 2 - 60, height - 10), cv::FONT_HERSHEY_SIMPLEX, 0.5, axis, 1, cv::LINE_AA);
  cv::putText(image, labels.title, cv::Point(left, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, blue, 1,
              cv::LINE_AA);
  cv::line(image, pixel(0, reference_rate), pixel(max_trials, reference_rate), orange, 2, cv::LINE_AA);
  cv::putText(image, labels.reference, pixel(max_trials, reference_rate) + cv::Point(-8 * static_cast<int>(labels.reference.size()) - 10, -8),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, orange, 1, cv::LINE_AA);
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const cv::Point p = pixel(curve[i].trials, curve[i].accepted_success_rate);
    if (i > 0) cv::line(image, pixel(curve[i - 1].trials, curve[i - 1].accepted_success_rate), p, blue, 2, cv::LINE_AA);
    cv::circle(image, p, 5, blue, cv::FILLED, cv::LINE_AA);
  }
  pipeline::detail::write_png(image, path);
}

}  // namespace binpick::eval
