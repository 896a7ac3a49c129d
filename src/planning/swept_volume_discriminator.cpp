#include "binpick/planning/swept_volume_discriminator.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>

#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>

#include "../io/json_util.hpp"
#include "../random.hpp"
#include "binpick/error.hpp"

namespace binpick::planning {

std::string to_string(ClassifierKind kind) { return kind == ClassifierKind::LinearSvm ? "linear_svm" : "random_forest"; }

ClassifierKind classifier_kind(const std::string& name) {
  if (name == "linear_svm") return ClassifierKind::LinearSvm;
  if (name == "random_forest") return ClassifierKind::RandomForest;
  throw InputError("parameter", "classifier", "must be linear_svm or random_forest, got '" + name + "'");
}

struct SweptVolumeDiscriminator::Impl {
  ClassifierKind kind = ClassifierKind::RandomForest;
  SweptVolumeParams feature_params;
  int feature_size = 0;
  int training_samples = 0;
  double platt_a = -1, platt_b = 0;  // SVM: p = 1 / (1 + exp(a f + b))
  cv::Ptr<cv::ml::SVM> svm;
  cv::Ptr<cv::ml::RTrees> forest;
};

namespace {

int expected_size(const SweptVolumeParams& p) { return 2 * p.cells_closing * p.cells_width * p.cells_length + 2; }

void check_samples(const std::vector<TrainingSample>& samples, int size) {
  if (samples.empty()) throw InputError("training set", "", "is empty");
  int successes = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& f = samples[i].feature;
    if (static_cast<int>(f.size()) != size)
      throw InputError("training set", "sample " + std::to_string(i),
                       "feature size " + std::to_string(f.size()) + ", the swept-volume grid gives " + std::to_string(size));
    if (!std::all_of(f.begin(), f.end(), [](float v) { return std::isfinite(v); }))
      throw InputError("training set", "sample " + std::to_string(i), "feature has a non-finite value");
    successes += samples[i].success;
  }
  if (successes == 0 || successes == static_cast<int>(samples.size()))
    throw InputError("training set", "", "holds one class only (" + std::to_string(successes) + " successes of " +
                                             std::to_string(samples.size()) + "): a classifier needs both");
}

cv::Mat row(const std::vector<float>& f) { return cv::Mat(1, static_cast<int>(f.size()), CV_32F, const_cast<float*>(f.data())).clone(); }

// Platt scaling (Platt 1999, with the Newton iteration of Lin, Lin and Weng 2007): the sigmoid
// 1 / (1 + exp(a f + b)) fitted to the decision values f by regularized maximum likelihood.
std::pair<double, double> fit_platt(const std::vector<double>& f, const std::vector<bool>& y) {
  const double positives = static_cast<double>(std::count(y.begin(), y.end(), true));
  const double negatives = static_cast<double>(y.size()) - positives;
  const double hi = (positives + 1) / (positives + 2), lo = 1 / (negatives + 2);
  std::vector<double> t(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) t[i] = y[i] ? hi : lo;
  double a = 0, b = std::log((negatives + 1) / (positives + 1));
  const auto objective = [&](double A, double B) {
    double v = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double z = f[i] * A + B;
      v += z >= 0 ? t[i] * z + std::log1p(std::exp(-z)) : (t[i] - 1) * z + std::log1p(std::exp(z));
    }
    return v;
  };
  double value = objective(a, b);
  for (int it = 0; it < 100; ++it) {
    double h11 = 1e-12, h22 = 1e-12, h21 = 0, g1 = 0, g2 = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double z = f[i] * a + b;
      const double p = z >= 0 ? std::exp(-z) / (1 + std::exp(-z)) : 1 / (1 + std::exp(z));
      const double q = 1 - p, d2 = p * q, d1 = t[i] - p;
      h11 += f[i] * f[i] * d2;
      h22 += d2;
      h21 += f[i] * d2;
      g1 += f[i] * d1;
      g2 += d1;
    }
    if (std::abs(g1) < 1e-5 && std::abs(g2) < 1e-5) break;
    const double det = h11 * h22 - h21 * h21;
    const double da = -(h22 * g1 - h21 * g2) / det, db = -(-h21 * g1 + h11 * g2) / det;
    const double slope = g1 * da + g2 * db;
    double step = 1;
    while (step >= 1e-10) {
      const double na = a + step * da, nb = b + step * db, nv = objective(na, nb);
      if (nv < value + 1e-4 * step * slope) {
        a = na, b = nb, value = nv;
        break;
      }
      step /= 2;
    }
    if (step < 1e-10) break;
  }
  return {a, b};
}

double sigmoid_probability(double f, double a, double b) {
  const double z = f * a + b;
  return z >= 0 ? std::exp(-z) / (1 + std::exp(-z)) : 1 / (1 + std::exp(z));
}

}  // namespace

SweptVolumeDiscriminator::SweptVolumeDiscriminator(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
SweptVolumeDiscriminator::SweptVolumeDiscriminator(SweptVolumeDiscriminator&&) noexcept = default;
SweptVolumeDiscriminator& SweptVolumeDiscriminator::operator=(SweptVolumeDiscriminator&&) noexcept = default;
SweptVolumeDiscriminator::~SweptVolumeDiscriminator() = default;

ClassifierKind SweptVolumeDiscriminator::kind() const { return impl_->kind; }
int SweptVolumeDiscriminator::feature_size() const { return impl_->feature_size; }
const SweptVolumeParams& SweptVolumeDiscriminator::feature_params() const { return impl_->feature_params; }
int SweptVolumeDiscriminator::training_samples() const { return impl_->training_samples; }

SweptVolumeDiscriminator SweptVolumeDiscriminator::train(const std::vector<TrainingSample>& samples, const DiscriminatorParams& params,
                                                         const SweptVolumeParams& feature_params) {
  const int size = expected_size(feature_params);
  check_samples(samples, size);
  if (!(params.svm_c > 0) || params.forest_trees < 1 || params.forest_max_depth < 1 || params.forest_min_samples < 1)
    throw InputError("parameter", "discriminator", "svm_c, forest_trees, forest_max_depth and forest_min_samples must be > 0");
  cv::Mat x(static_cast<int>(samples.size()), size, CV_32F), y(static_cast<int>(samples.size()), 1, CV_32S);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    std::copy(samples[i].feature.begin(), samples[i].feature.end(), x.ptr<float>(static_cast<int>(i)));
    y.at<int>(static_cast<int>(i)) = samples[i].success ? 1 : 0;
  }
  auto impl = std::make_shared<Impl>();
  impl->kind = params.kind;
  impl->feature_params = feature_params;
  impl->feature_size = size;
  impl->training_samples = static_cast<int>(samples.size());
  cv::theRNG().state = params.seed;  // the forest draws its bootstraps from OpenCV's generator
  const auto data = cv::ml::TrainData::create(x, cv::ml::ROW_SAMPLE, y);
  if (params.kind == ClassifierKind::LinearSvm) {
    impl->svm = cv::ml::SVM::create();
    impl->svm->setType(cv::ml::SVM::C_SVC);
    impl->svm->setKernel(cv::ml::SVM::LINEAR);
    impl->svm->setC(params.svm_c);
    impl->svm->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS, 10000, 1e-6));
    impl->svm->train(data);
    std::vector<double> f;
    std::vector<bool> labels;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      f.push_back(impl->svm->predict(x.row(static_cast<int>(i)), cv::noArray(), cv::ml::StatModel::RAW_OUTPUT));
      labels.push_back(samples[i].success);
    }
    std::tie(impl->platt_a, impl->platt_b) = fit_platt(f, labels);
  } else {
    impl->forest = cv::ml::RTrees::create();
    impl->forest->setMaxDepth(params.forest_max_depth);
    impl->forest->setMinSampleCount(params.forest_min_samples);
    impl->forest->setCVFolds(0);
    impl->forest->setUseSurrogates(false);
    impl->forest->setCalculateVarImportance(false);
    impl->forest->setActiveVarCount(0);  // sqrt of the feature size
    impl->forest->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, params.forest_trees, 0));
    impl->forest->train(data);
  }
  return SweptVolumeDiscriminator(impl);
}

double SweptVolumeDiscriminator::probability(const std::vector<float>& feature) const {
  if (static_cast<int>(feature.size()) != impl_->feature_size)
    throw InputError("parameter", "feature", "size " + std::to_string(feature.size()) + ", the model expects " +
                                                 std::to_string(impl_->feature_size));
  const cv::Mat sample = row(feature);
  if (impl_->kind == ClassifierKind::LinearSvm) {
    const float f = impl_->svm->predict(sample, cv::noArray(), cv::ml::StatModel::RAW_OUTPUT);
    return sigmoid_probability(f, impl_->platt_a, impl_->platt_b);
  }
  cv::Mat votes;
  impl_->forest->getVotes(sample, votes, 0);  // row 0: the class labels, row 1: their votes
  double success = 0, total = 0;
  for (int c = 0; c < votes.cols; ++c) {
    total += votes.at<int>(1, c);
    if (votes.at<int>(0, c) == 1) success += votes.at<int>(1, c);
  }
  return total > 0 ? success / total : 0.0;
}

void SweptVolumeDiscriminator::save(const std::filesystem::path& path) const {
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  const cv::Ptr<cv::ml::StatModel> model =
      impl_->kind == ClassifierKind::LinearSvm ? cv::Ptr<cv::ml::StatModel>(impl_->svm) : cv::Ptr<cv::ml::StatModel>(impl_->forest);
  fs << model->getDefaultName() << "{";
  model->write(fs);
  fs << "}";
  const auto& g = impl_->feature_params;
  io::detail::Json j;
  j["format"] = "binpick swept-volume discriminator";
  j["format_version"] = kDiscriminatorFormatVersion;
  j["classifier"] = to_string(impl_->kind);
  j["feature_size"] = impl_->feature_size;
  j["training_samples"] = impl_->training_samples;
  j["swept_volume"] = {{"cells_closing", g.cells_closing}, {"cells_width", g.cells_width}, {"cells_length", g.cells_length},
                       {"saturation", g.saturation},       {"target_clearance", g.target_clearance}, {"wall_scale", g.wall_scale}};
  j["platt"] = {impl_->platt_a, impl_->platt_b};
  j["opencv_model"] = fs.releaseAndGetString();
  io::detail::write_json_file(j, path);
}

SweptVolumeDiscriminator SweptVolumeDiscriminator::load(const std::filesystem::path& path) {
  using io::detail::field;
  const std::string src = path.string();
  const auto j = io::detail::read_json_file(path);
  if (field<std::string>(j, "format", src) != "binpick swept-volume discriminator")
    throw InputError(src, "format", "is not a binpick swept-volume discriminator");
  const int version = field<int>(j, "format_version", src);
  if (version != kDiscriminatorFormatVersion)
    throw InputError(src, "format_version", "is " + std::to_string(version) + ", this binpick reads " +
                                                std::to_string(kDiscriminatorFormatVersion) + " (train the model again)");
  auto impl = std::make_shared<Impl>();
  impl->kind = classifier_kind(field<std::string>(j, "classifier", src));
  auto& g = impl->feature_params;
  const auto& sv = j.contains("swept_volume") ? j.at("swept_volume") : io::detail::Json();
  g.cells_closing = field<int>(sv, "cells_closing", src, "swept_volume");
  g.cells_width = field<int>(sv, "cells_width", src, "swept_volume");
  g.cells_length = field<int>(sv, "cells_length", src, "swept_volume");
  g.saturation = field<double>(sv, "saturation", src, "swept_volume");
  g.target_clearance = field<double>(sv, "target_clearance", src, "swept_volume");
  g.wall_scale = field<double>(sv, "wall_scale", src, "swept_volume");
  SweptVolume(geometry::GripperGeometry{}, geometry::Bin{}, g);  // validates the grid
  impl->feature_size = field<int>(j, "feature_size", src);
  if (impl->feature_size != expected_size(g))
    throw InputError(src, "feature_size", std::to_string(impl->feature_size) + " does not match the swept-volume grid (" +
                                              std::to_string(expected_size(g)) + ")");
  impl->training_samples = field<int>(j, "training_samples", src);
  const auto platt = field<std::vector<double>>(j, "platt", src);
  if (platt.size() != 2 || !std::isfinite(platt[0]) || !std::isfinite(platt[1])) throw InputError(src, "platt", "must be two finite numbers");
  impl->platt_a = platt[0];
  impl->platt_b = platt[1];
  const std::string text = field<std::string>(j, "opencv_model", src);
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    const cv::FileNode node = fs.getFirstTopLevelNode();
    cv::Ptr<cv::ml::StatModel> model;
    if (impl->kind == ClassifierKind::LinearSvm) model = impl->svm = cv::ml::SVM::create();
    else model = impl->forest = cv::ml::RTrees::create();
    model->read(node);
    if (!model->isTrained() || model->getVarCount() != impl->feature_size)
      throw InputError(src, "opencv_model", "is not a trained " + to_string(impl->kind) + " of " + std::to_string(impl->feature_size) + " features");
  } catch (const cv::Exception& e) {
    throw InputError(src, "opencv_model", std::string("OpenCV cannot read it: ") + e.what());
  }
  return SweptVolumeDiscriminator(impl);
}

void append_training_set(const std::filesystem::path& path, const std::vector<TrainingSample>& samples) {
  std::string lines;
  for (const auto& t : samples) {
    io::detail::Json j;
    j["format_version"] = kDiscriminatorFormatVersion;
    j["feature"] = t.feature;
    j["success"] = t.success;
    j["provenance"] = t.provenance;
    if (!t.group.empty()) j["group"] = t.group;
    lines += j.dump() + "\n";
  }
  // A process killed during an append leaves a last line without its newline: that trial is
  // dropped (the file is cut back to its last whole line) before the new ones are appended.
  if (std::filesystem::is_regular_file(path)) {
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    if (!bytes.empty() && bytes.back() != '\n') {
      const auto last = bytes.rfind('\n');
      std::filesystem::resize_file(path, last == std::string::npos ? 0 : last + 1);
    }
  }
  std::ofstream out(path, std::ios::app | std::ios::binary);
  out.write(lines.data(), static_cast<std::streamsize>(lines.size()));  // one write: whole lines
  out.close();
  if (!out) throw InputError(path.string(), "", "cannot append to the training set");
}

std::vector<TrainingSample> load_training_set(const std::filesystem::path& path) {
  using io::detail::field;
  if (!std::filesystem::is_regular_file(path)) throw InputError(path.string(), "", "training set not found");
  std::ifstream in(path, std::ios::binary);
  std::vector<TrainingSample> samples;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::string where = path.string() + ":" + std::to_string(number);
    io::detail::Json j;
    try {
      j = io::detail::Json::parse(line);
    } catch (const io::detail::Json::exception&) {  // parse errors, and number overflow
      if (in.eof()) break;  // a last line without its newline: an append that was interrupted
      throw InputError(where, "", "malformed JSON");
    }
    const int version = field<int>(j, "format_version", where);
    if (version != kDiscriminatorFormatVersion)
      throw InputError(where, "format_version", "is " + std::to_string(version) + ", this binpick reads " + std::to_string(kDiscriminatorFormatVersion));
    TrainingSample t;
    t.feature = field<std::vector<float>>(j, "feature", where);
    t.success = field<bool>(j, "success", where);
    t.provenance = field<std::string>(j, "provenance", where);
    if (j.contains("group")) t.group = field<std::string>(j, "group", where);
    if (!samples.empty() && t.feature.size() != samples.front().feature.size())
      throw InputError(where, "feature", "has " + std::to_string(t.feature.size()) + " values, the first line " +
                                             std::to_string(samples.front().feature.size()));
    if (!std::all_of(t.feature.begin(), t.feature.end(), [](float v) { return std::isfinite(v); }))
      throw InputError(where, "feature", "has a non-finite value");
    samples.push_back(std::move(t));
  }
  return samples;
}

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
    std::vector<double> scores;
    int accepted = 0, accepted_held = 0, correct = 0;
    for (const auto& t : test) {
      const double p = model.probability(t.feature);
      scores.push_back(p);
      accepted += p >= 0.5;
      accepted_held += p >= 0.5 && t.success;
      correct += (p >= 0.5) == t.success;
    }
    point.accepted_fraction = static_cast<double>(accepted) / static_cast<double>(test.size());
    point.accepted_success_rate = accepted > 0 ? static_cast<double>(accepted_held) / accepted : 0.0;
    point.accuracy = static_cast<double>(correct) / static_cast<double>(test.size());
    point.roc_auc = roc_auc(scores, labels);
    curve.push_back(point);
  }
  return curve;
}

CrossValidation cross_validate(const std::vector<TrainingSample>& samples, const DiscriminatorParams& params,
                               const SweptVolumeParams& feature_params, int folds, std::uint64_t seed) {
  check_samples(samples, expected_size(feature_params));
  std::vector<std::size_t> pos, neg;
  for (std::size_t i = 0; i < samples.size(); ++i) (samples[i].success ? pos : neg).push_back(i);
  if (folds < 2 || folds > static_cast<int>(std::min(pos.size(), neg.size())))
    throw InputError("parameter", "folds", "must be in [2, the smaller class's size " + std::to_string(std::min(pos.size(), neg.size())) + "]");
  detail::Rng rng(seed);
  const auto shuffle = [&](auto& v) {
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.next() % i]);
  };
  std::map<std::string, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < samples.size(); ++i) groups[samples[i].group].push_back(i);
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

}  // namespace binpick::planning
