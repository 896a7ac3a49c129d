#include "binpick/eval/discriminator_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "binpick/error.hpp"
#include "internal/random.hpp"
#include "planning/training_samples.hpp"

namespace binpick::eval {

using planning::DiscriminatorParams;
using planning::SweptVolumeDiscriminator;
using planning::SweptVolumeParams;
using planning::TrainingSample;

double roc_auc(const std::vector<double>& scores, const std::vector<bool>& labels) {
  std::vector<std::size_t> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return scores[a] < scores[b]; });
  // Mann-Whitney U with mid-ranks for ties.
  double rank_sum = 0, positives = 0;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j < order.size() && scores[order[j]] == scores[order[i]]) ++j;
    const double mid = (static_cast<double>(i + j - 1)) / 2 + 1;
    for (std::size_t k = i; k < j; ++k)
      if (labels[order[k]]) rank_sum += mid, ++positives;
    i = j;
  }
  const double negatives = static_cast<double>(scores.size()) - positives;
  if (positives == 0 || negatives == 0) return 0.5;
  return (rank_sum - positives * (positives + 1) / 2) / (positives * negatives);
}

HeldOutScore score_held_out(const SweptVolumeDiscriminator& model, const std::vector<TrainingSample>& trials) {
  HeldOutScore out;
  out.trials = static_cast<int>(trials.size());
  if (trials.empty()) return out;
  std::vector<double> scores;
  std::vector<bool> labels;
  int held = 0, accepted = 0, accepted_held = 0;
  for (const auto& t : trials) {
    const double p = model.probability(t.feature);
    scores.push_back(p);
    labels.push_back(t.success);
    held += t.success;
    accepted += p >= 0.5;
    accepted_held += p >= 0.5 && t.success;
  }
  const double n = static_cast<double>(trials.size());
  out.success_rate = held / n;
  out.accepted_fraction = accepted / n;
  out.accepted_success_rate = accepted > 0 ? static_cast<double>(accepted_held) / accepted : 0.0;
  if (held > 0 && held < out.trials) out.roc_auc = roc_auc(scores, labels);
  return out;
}

std::vector<PartHoldout> leave_one_part_out(const std::vector<TrainingSample>& samples, const DiscriminatorParams& params,
                                            const SweptVolumeParams& feature_params) {
  std::map<std::string, std::vector<TrainingSample>> by_part;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].part.empty())
      throw InputError("training set", "trial " + std::to_string(i) + ".part", "is unknown (" + samples[i].provenance + ")");
    by_part[samples[i].part].push_back(samples[i]);
  }
  if (by_part.size() < 2) throw InputError("training set", "part", "leave-one-part-out needs trials of at least two parts");
  std::vector<PartHoldout> out;
  for (const auto& [part, held_out] : by_part) {
    PartHoldout h;
    h.part = part;
    std::vector<TrainingSample> others;
    for (const auto& t : samples)
      if (t.part != part) others.push_back(t);
    const auto successes = std::count_if(others.begin(), others.end(), [](const TrainingSample& t) { return t.success; });
    h.trained = successes > 0 && successes < static_cast<long>(others.size());
    if (h.trained) h.score = score_held_out(SweptVolumeDiscriminator::train(others, params, feature_params), held_out);
    else h.score.trials = static_cast<int>(held_out.size());
    out.push_back(std::move(h));
  }
  return out;
}

std::vector<LearningCurvePoint> learning_curve(const std::vector<TrainingSample>& samples, const DiscriminatorParams& params,
                                               const SweptVolumeParams& feature_params, double holdout, double* test_success_rate) {
  const std::size_t test_size = static_cast<std::size_t>(std::lround(holdout * static_cast<double>(samples.size())));
  if (test_size < 10 || test_size >= samples.size())
    throw InputError("parameter", "holdout", "needs at least 10 held-out trials and some to train on");
  const std::vector<TrainingSample> train(samples.begin(), samples.end() - static_cast<long>(test_size)),
      test(samples.end() - static_cast<long>(test_size), samples.end());
  std::vector<bool> labels;
  for (const auto& t : test) labels.push_back(t.success);
  const double held = static_cast<double>(std::count(labels.begin(), labels.end(), true));
  if (held == 0 || held == static_cast<double>(test.size())) throw InputError("training set", "", "the held-out trials hold one class only");
  if (test_success_rate) *test_success_rate = held / static_cast<double>(test.size());
  std::vector<std::size_t> sizes;
  for (std::size_t n = 20; n < train.size(); n *= 2) sizes.push_back(n);
  sizes.push_back(train.size());
  std::vector<LearningCurvePoint> curve;
  for (std::size_t n : sizes) {
    const std::vector<TrainingSample> first(train.begin(), train.begin() + static_cast<long>(n));
    const auto successes = std::count_if(first.begin(), first.end(), [](const TrainingSample& t) { return t.success; });
    if (successes == 0 || successes == static_cast<long>(n)) continue;
    const auto model = SweptVolumeDiscriminator::train(first, params, feature_params);
    LearningCurvePoint point;
    point.trials = static_cast<int>(n);
    int correct = 0;
    for (const auto& t : test) correct += (model.probability(t.feature) >= 0.5) == t.success;
    const auto score = score_held_out(model, test);
    point.accepted_fraction = score.accepted_fraction;
    point.accepted_success_rate = score.accepted_success_rate;
    point.accuracy = static_cast<double>(correct) / static_cast<double>(test.size());
    point.roc_auc = score.roc_auc;
    curve.push_back(point);
  }
  return curve;
}

CrossValidation cross_validate(const std::vector<TrainingSample>& samples, const DiscriminatorParams& params,
                               const SweptVolumeParams& feature_params, int folds, std::uint64_t seed) {
  planning::detail::check_samples(samples, planning::detail::expected_size(feature_params));
  std::vector<std::size_t> pos, neg;
  for (std::size_t i = 0; i < samples.size(); ++i) (samples[i].success ? pos : neg).push_back(i);
  if (folds < 2 || folds > static_cast<int>(std::min(pos.size(), neg.size())))
    throw InputError("parameter", "folds", "must be in [2, the smaller class's size " + std::to_string(std::min(pos.size(), neg.size())) + "]");
  internal::Rng rng(seed);
  const auto shuffle = [&](auto& v) {
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.next() % i]);
  };
  std::map<std::string, std::vector<std::size_t>> groups;
  // Piles of different parts may share a group name (the same seed): the part tells them apart.
  for (std::size_t i = 0; i < samples.size(); ++i)
    groups[samples[i].group.empty() ? "" : samples[i].part + '\n' + samples[i].group].push_back(i);
  const bool grouped = !groups.count("") && groups.size() >= static_cast<std::size_t>(folds);
  std::vector<int> fold(samples.size());
  if (grouped) {
    std::vector<const std::vector<std::size_t>*> order;
    for (const auto& [name, members] : groups) order.push_back(&members);
    shuffle(order);
    std::vector<std::size_t> fold_size(static_cast<std::size_t>(folds), 0);
    for (const auto* members : order) {
      const auto k = static_cast<std::size_t>(std::min_element(fold_size.begin(), fold_size.end()) - fold_size.begin());
      for (std::size_t i : *members) fold[i] = static_cast<int>(k);
      fold_size[k] += members->size();
    }
  } else {
    shuffle(pos);
    shuffle(neg);
    for (std::size_t i = 0; i < pos.size(); ++i) fold[pos[i]] = static_cast<int>(i % static_cast<std::size_t>(folds));
    for (std::size_t i = 0; i < neg.size(); ++i) fold[neg[i]] = static_cast<int>(i % static_cast<std::size_t>(folds));
  }
  std::vector<double> scores(samples.size());
  for (int k = 0; k < folds; ++k) {
    std::vector<TrainingSample> train;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (fold[i] != k) train.push_back(samples[i]);
    const auto model = SweptVolumeDiscriminator::train(train, params, feature_params);
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (fold[i] == k) scores[i] = model.probability(samples[i].feature);
  }
  CrossValidation cv;
  cv.folds = folds;
  cv.grouped = grouped;
  std::vector<bool> labels;
  int correct = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    labels.push_back(samples[i].success);
    correct += (scores[i] >= 0.5) == samples[i].success;
  }
  cv.accuracy = static_cast<double>(correct) / static_cast<double>(samples.size());
  cv.roc_auc = roc_auc(scores, labels);
  return cv;
}

ClassifierSelection select_classifier(const std::vector<TrainingSample>& samples, const DiscriminatorParams& params,
                                      const std::vector<planning::ClassifierKind>& candidates, const SweptVolumeParams& feature_params,
                                      int folds, std::uint64_t seed) {
  if (candidates.empty()) throw InputError("parameter", "candidates", "must name at least one classifier");
  const auto held = std::count_if(samples.begin(), samples.end(), [](const TrainingSample& s) { return s.success; });
  const auto smaller = std::min<std::ptrdiff_t>(held, static_cast<std::ptrdiff_t>(samples.size()) - held);
  ClassifierSelection selection;
  selection.params = params;
  selection.folds = std::min<int>(folds, static_cast<int>(smaller));
  if (selection.folds < 2) {
    selection.folds = 0;
    return selection;
  }
  double best_auc = -1;
  for (const auto kind : candidates) {
    DiscriminatorParams candidate = params;
    candidate.kind = kind;
    const auto cv = cross_validate(samples, candidate, feature_params, selection.folds, seed);
    selection.scores.push_back({kind, cv});
    if (cv.roc_auc > best_auc) best_auc = cv.roc_auc, selection.params.kind = kind;
  }
  return selection;
}

}  // namespace binpick::eval
