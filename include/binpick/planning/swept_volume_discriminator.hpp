#pragma once
/// @file
/// SweptVolumeDiscriminator (paper Sec. 4.3): predicts whether a grasp succeeds from its
/// swept-volume feature, learned from earlier picking trials. The paper's two classifiers,
/// both from OpenCV's ml module: a linear SVM (its decision value mapped to a probability by
/// Platt scaling) and a random forest (the fraction of trees voting success).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "binpick/planning/swept_volume.hpp"

namespace binpick::planning {

enum class ClassifierKind { LinearSvm, RandomForest };
std::string to_string(ClassifierKind kind);
/// "linear_svm" or "random_forest". @throws InputError otherwise
ClassifierKind classifier_kind(const std::string& name);

/// One labelled trial.
struct TrainingSample {
  std::vector<float> feature;
  bool success = false;
  std::string provenance;  ///< where it came from (e.g. "sim seed 3 trial 17 object 4 grasp 2")
  /// Trials that share a scene (a pile): cross-validation keeps a group in one fold, so that
  /// no pile is both trained and tested on. Empty: no group.
  std::string group;
  /// The part grasped (a zoo family's name, a mesh's): trials of several parts in one set train
  /// a part-agnostic model, and leave_one_part_out() scores it on parts it never saw. Empty: unknown.
  std::string part;
};

struct DiscriminatorParams {
  ClassifierKind kind = ClassifierKind::RandomForest;
  double svm_c = 1.0;        ///< linear SVM: soft-margin penalty
  int forest_trees = 100;
  int forest_max_depth = 10;
  int forest_min_samples = 2;  ///< per split
  std::uint64_t seed = 1;      ///< the forest's bootstrap and feature sampling
};

/// Thread-safe for prediction after training or loading.
class SweptVolumeDiscriminator {
 public:
  /// @param feature_params the grid the features were computed with (saved with the model)
  /// @throws InputError for an empty or one-class training set, features of unequal size or
  ///         of the wrong size for feature_params, non-finite values, bad parameters
  /// @param gripper the gripper of the trials (saved with the model; see gripper_difference)
  static SweptVolumeDiscriminator train(const std::vector<TrainingSample>& samples, const DiscriminatorParams& params,
                                        const SweptVolumeParams& feature_params,
                                        const std::optional<geometry::GripperGeometry>& gripper = std::nullopt);

  /// Success probability in [0, 1].
  /// @throws InputError for a feature of the wrong size
  double probability(const std::vector<float>& feature) const;

  /// Versioned JSON file, written atomically: the grid, and the linear SVM's weights, bias and
  /// Platt sigmoid, or the forest's trees (OpenCV trains; its model is exported, and a file
  /// never reaches OpenCV's deserializer, which trusts its input).
  void save(const std::filesystem::path& path) const;
  /// @throws InputError for a missing or malformed file, another format version, a model whose
  ///         feature size does not match its grid, or a tree that is not one (every node a
  ///         leaf of class 0 or 1, or a split on a feature with both children after it)
  static SweptVolumeDiscriminator load(const std::filesystem::path& path);

  ClassifierKind kind() const;
  int feature_size() const;
  const SweptVolumeParams& feature_params() const;
  int training_samples() const;
  /// The gripper of the trials it was trained on; none for a model that did not record it.
  const std::optional<geometry::GripperGeometry>& gripper() const;

  /// Copies share the trained model, which does not change.
  SweptVolumeDiscriminator(const SweptVolumeDiscriminator&);
  SweptVolumeDiscriminator& operator=(const SweptVolumeDiscriminator&);
  SweptVolumeDiscriminator(SweptVolumeDiscriminator&&) noexcept;
  SweptVolumeDiscriminator& operator=(SweptVolumeDiscriminator&&) noexcept;
  ~SweptVolumeDiscriminator();

 private:
  struct Impl;
  explicit SweptVolumeDiscriminator(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};

/// What differs by more than `tolerance` between the gripper a model was trained with and the
/// one it is used with ("max_opening 0.100 m trained, 0.058 m here; ..."); empty when none.
/// A model's probabilities hold for the gripper of its trials: its fingers shape the swept
/// volume, the grip and the trial's outcome.
std::string gripper_difference(const geometry::GripperGeometry& trained, const geometry::GripperGeometry& used,
                               double tolerance = 0.003);

/// 2: the classifier as binpick evaluates it (weights, or trees), no longer OpenCV's model text.
/// 3: features with contact quality, opening and object size (GraspFeature::values).
/// 4: features with the grip (pad depth, gravity arm) and the swept volume's arm_scale.
constexpr int kDiscriminatorFormatVersion = 4;
/// 2: features with contact quality, opening and object size. 3: with the grip.
constexpr int kTrainingSetFormatVersion = 3;

/// The training set file: JSON Lines, one trial per line ({"format_version", "feature",
/// "success", "provenance", optional "group" and "part"}), so that trials from several runs append to one file.
/// A last line that an interrupted append left unfinished is dropped (by both functions).
void append_training_set(const std::filesystem::path& path, const std::vector<TrainingSample>& samples);
/// @throws InputError naming the file and line for a missing file, a malformed line, another
///         format version, features of unequal size, or a trial repeated (the same provenance,
///         label and feature as an earlier line)
std::vector<TrainingSample> load_training_set(const std::filesystem::path& path);

}  // namespace binpick::planning
