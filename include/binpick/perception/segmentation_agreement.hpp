#pragma once
/// @file
/// A segmentation compared with per-point ground truth (a simulator's object ids, or a
/// labelled dataset such as mOSD): for every true object, the segment holding most of its
/// points, the share of the object in it and the segment's purity.

#include <vector>

namespace binpick::perception {

struct ObjectAgreement {
  int id = 0;                  ///< the object's label in the ground truth
  int points = 0;              ///< its points
  int segment = -1;            ///< the segment holding most of them, or -1
  double share = 0.0;          ///< fraction of its points in that segment
  double purity = 0.0;         ///< fraction of that segment's points that are this object's
  /// One segment holds at least half of the object and is at least 80 % its own.
  bool well_segmented() const { return share >= 0.5 && purity >= 0.8; }
};

struct SegmentationAgreement {
  std::vector<ObjectAgreement> objects;  ///< in the order of the ids asked for
  int impure_segments = 0;               ///< segments less than 80 % one object's
  int well_segmented() const;            ///< objects well segmented
};

/// Compares the segment of every point (-1: none) with its true object (any label; labels not
/// in object_ids count as background). Segments are 0 .. segments-1.
/// @throws InputError when the two labellings differ in size
SegmentationAgreement compare_with_truth(const std::vector<int>& segment_of_point, const std::vector<int>& object_of_point,
                                         const std::vector<int>& object_ids, int segments);

}  // namespace binpick::perception
