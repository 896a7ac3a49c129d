#pragma once
/// @file
/// How well a grasp discriminator predicts trials it was not trained on: k-fold
/// cross-validation (of whole piles where the trials say which), the choice of classifier by
/// it, learning curves, held-out scores and leave-one-part-out.

#include <cstdint>
#include <string>
#include <vector>

#include "binpick/planning/swept_volume_discriminator.hpp"

namespace binpick::eval {

struct CrossValidation {
  int folds = 0;
  bool grouped = false; ///< folds of whole groups (planning::TrainingSample::group)
  double accuracy = 0;  ///< at probability 0.5
  double roc_auc = 0;   ///< area under the ROC curve of the held-out probabilities
};

/// k-fold cross-validation, folds from `seed`: of whole groups when every sample has one and
/// there are at least `folds` groups (each group to the fold with the fewest samples so far),
/// else stratified by class.
/// @throws InputError as train(), or for folds < 2 or more folds than samples of either class,
///         or a training part of one class
CrossValidation cross_validate(const std::vector<planning::TrainingSample>& samples, const planning::DiscriminatorParams& params,
                               const planning::SweptVolumeParams& feature_params, int folds = 5, std::uint64_t seed = 1);

/// One candidate of a model selection and its cross-validation.
struct ClassifierScore {
  planning::ClassifierKind kind = planning::ClassifierKind::RandomForest;
  CrossValidation cross_validation;
};

struct ClassifierSelection {
  planning::DiscriminatorParams params;  ///< the chosen kind, the other fields as given
  int folds = 0;                         ///< as many as asked, or as the smaller class allows; 0: none
  std::vector<ClassifierScore> scores;   ///< of each candidate, in the given order; empty with no folds
};

/// Model selection: of the `candidates`, the kind with the highest cross-validated ROC AUC
/// (the first of equal ones), with at most `folds` folds and as many as the smaller class
/// holds samples; with fewer than 2 of a class, `params.kind` without cross-validation (a
/// part nearly always held must not lose its trials to an error).
/// @throws InputError as cross_validate(), or for no candidates
ClassifierSelection select_classifier(const std::vector<planning::TrainingSample>& samples, const planning::DiscriminatorParams& params,
                                      const std::vector<planning::ClassifierKind>& candidates,
                                      const planning::SweptVolumeParams& feature_params, int folds = 5, std::uint64_t seed = 1);

/// One point of a learning curve: a model trained on the first `trials` trials, scored on
/// the held-out ones.
struct LearningCurvePoint {
  int trials = 0;
  double accepted_success_rate = 0;  ///< of the held-out trials it predicts to succeed, the fraction held
  double accepted_fraction = 0;      ///< of the held-out trials, the fraction it accepts
  double accuracy = 0;
  double roc_auc = 0;
};

/// Learning curve (offline): the last `holdout` fraction of the trials is the test set; models
/// are trained on the first n of the others for n = 20, 40, 80, ... and all of them. Training
/// sets of one class are skipped. The test set's own success rate is what taking every
/// grasp would give.
/// @throws InputError for fewer than 10 held-out trials or a test set of one class
std::vector<LearningCurvePoint> learning_curve(const std::vector<planning::TrainingSample>& samples, const planning::DiscriminatorParams& params,
                                               const planning::SweptVolumeParams& feature_params, double holdout, double* test_success_rate);

/// A model's predictions on trials it was not trained on.
struct HeldOutScore {
  int trials = 0;
  double success_rate = 0;           ///< of all the trials: what taking every grasp gives
  double accepted_fraction = 0;      ///< of the trials, those predicted to succeed (p >= 0.5)
  double accepted_success_rate = 0;  ///< of those, the fraction held (0 when none)
  double roc_auc = -1;               ///< -1 when the trials hold one class
};
HeldOutScore score_held_out(const planning::SweptVolumeDiscriminator& model, const std::vector<planning::TrainingSample>& trials);

struct PartHoldout {
  std::string part;
  bool trained = false;  ///< false: the other parts' trials hold one class, no model
  HeldOutScore score;
};

/// Leave-one-part-out: for each part, a model trained on the trials of every other part,
/// scored on that part's trials. Parts in name order.
/// @throws InputError as train(), for a trial without a part, or fewer than two parts
std::vector<PartHoldout> leave_one_part_out(const std::vector<planning::TrainingSample>& samples, const planning::DiscriminatorParams& params,
                                            const planning::SweptVolumeParams& feature_params);

/// Area under the ROC curve (ties count half): the probability that a random success scores
/// above a random failure.
double roc_auc(const std::vector<double>& scores, const std::vector<bool>& labels);

}  // namespace binpick::eval
