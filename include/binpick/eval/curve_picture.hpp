#pragma once
/// @file
/// The learning curve picture: the success rate of the grasps the discriminator accepts
/// against the number of training trials, beside the rate of taking every grasp.

#include <filesystem>
#include <string>
#include <vector>

#include "binpick/eval/discriminator_evaluation.hpp"

namespace binpick::eval {

struct CurvePictureLabels {
  std::string title = "success rate of the accepted grasps (held-out trials)";  ///< of the curve (accepted_success_rate)
  std::string reference = "every grasp";                                         ///< of the horizontal line
};

/// PNG, written atomically: accepted_success_rate against trials, and a reference rate.
void save_learning_curve_picture(const std::vector<LearningCurvePoint>& curve, double reference_rate,
                                 const std::filesystem::path& path, const CurvePictureLabels& labels = {});

}  // namespace binpick::eval
