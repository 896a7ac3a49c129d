#pragma once
/// @file
/// Recording simulated picking sequences in the format a user records from a real sensor
/// (see io/sequence_io.hpp): drop a pile, then capture, pick, capture, ...

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "binpick/pipeline/cell.hpp"

namespace binpick::harness {

struct SequenceParams {
  int count = 9;            ///< objects dropped into the bin
  int picks = 2;            ///< picks; the sequence has (picks + 1) x captures frames
  /// Frames of each pile (each with its own sensor noise) before the next pick: `picks = 0`
  /// with many captures records an unchanged pile, as a robot that looks without picking.
  int captures = 1;
  std::uint64_t seed = 1;   ///< drop poses, sensor noise
  bool noise = true;        ///< false: an ideal sensor, whatever the cell says
  bool overwrite = false;   ///< replace an existing output folder
  /// Capture each frame from the ViewPlanner's pose (the cell needs a robot block), as the
  /// robot plans it: the first frame's plan maximizes the visible bin bottom, later ones the
  /// occluded cells of the occupancy map of the frames before that a capture is predicted to
  /// reveal, from the objects recognized in those frames (the cell's view database is rendered
  /// for it). Each frame's JSON then reports how many of those cells the capture revealed, the
  /// prediction, and how many a capture from the fixed sensor pose would have revealed.
  bool planned_views = false;
  /// With planned views: also capture from every kept candidate, for the most any of them
  /// reveals (the oracle) and the rank correlation of the predictions (slow: a capture and a
  /// map update per candidate).
  bool view_oracle = false;
  int num_threads = 2;      ///< rendering threads; the output does not depend on it
  /// Called with one line of progress per stage (for stderr); may be empty.
  std::function<void(const std::string&)> progress;
};

struct SequenceResult {
  int frames = 0;
  int picks_held = 0;  ///< picks in which the gripper really held the target
  std::filesystem::path folder;
};

/// Simulates and writes a sequence to `out_dir`. Everything is written into a temporary
/// sibling folder that is renamed at the end, so a failure leaves no partial output.
/// @throws InputError when out_dir exists (and !overwrite), for a count that does not fit the
///         bin, picks outside [0, count] or captures outside [1, 1000]
SequenceResult simulate_sequence(const pipeline::Cell& cell, const SequenceParams& params,
                                 const std::filesystem::path& out_dir);

}  // namespace binpick::harness
