#pragma once
// Internal: the checks a set of labelled grasp trials passes before a classifier is trained
// on it (swept_volume_discriminator.cpp, discriminator_evaluation.cpp).
#include <vector>

#include "binpick/planning/swept_volume_discriminator.hpp"

namespace binpick::planning::detail {

/// The feature size of a grid. @throws InputError for a grid SweptVolume refuses
int expected_size(const SweptVolumeParams& p);

/// @throws InputError when the set is empty, holds one class only, or a feature has another
///         size than `size` or a non-finite value
void check_samples(const std::vector<TrainingSample>& samples, int size);

}  // namespace binpick::planning::detail
