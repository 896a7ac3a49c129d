#pragma once
/// @file
/// The learning curve picture: the success rate of the grasps the discriminator accepts
/// against the number of training trials, beside the rate of taking every grasp.

#include <filesystem>
#include <vector>

#include "binpick/planning/swept_volume_discriminator.hpp"

namespace binpick::pipeline {

/// PNG, written atomically.
void save_learning_curve_picture(const std::vector<planning::LearningCurvePoint>& curve, double test_success_rate,
                                 const std::filesystem::path& path);

}  // namespace binpick::pipeline
