#include "binpick/planning/swept_volume_discriminator.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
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

namespace {

// OpenCV ml trains; its model is then exported into these plain structures, which binpick
// evaluates and saves. A model file never reaches OpenCV's deserializer: it trusts what it
// reads (a fuzzed class index in a forest node wrote past a stack buffer in predict).
struct Tree {  // nodes in pre-order: a node's children come after it, so every walk ends
  std::vector<int> var;          // the feature a node splits on; -1: a leaf
  std::vector<float> threshold;  // left when feature <= threshold
  std::vector<int> left, right;
  std::vector<int> label;        // a leaf's class: 1 held, 0 failed
};

double tree_vote(const Tree& t, const std::vector<float>& x) {
  int i = 0;
  while (t.var[static_cast<std::size_t>(i)] >= 0) {
    const auto k = static_cast<std::size_t>(i);
    i = x[static_cast<std::size_t>(t.var[k])] <= t.threshold[k] ? t.left[k] : t.right[k];
  }
  return t.label[static_cast<std::size_t>(i)];
}

// The trees of a trained RTrees, with OpenCV's split direction (inversed splits swap sides).
std::vector<Tree> export_forest(const cv::ml::RTrees& forest) {
  const auto& nodes = forest.getNodes();
  const auto& splits = forest.getSplits();
  std::vector<Tree> trees;
  for (int root : forest.getRoots()) {
    Tree t;
    const std::function<int(int)> add = [&](int n) {
      const auto& node = nodes[static_cast<std::size_t>(n)];
      const int at = static_cast<int>(t.var.size());
      const bool leaf = node.split < 0;
      const auto& split = splits[static_cast<std::size_t>(leaf ? 0 : node.split)];
      t.var.push_back(leaf ? -1 : split.varIdx);
      t.threshold.push_back(leaf ? 0.0f : split.c);
      t.left.push_back(-1);
      t.right.push_back(-1);
      t.label.push_back(leaf ? static_cast<int>(std::lround(node.value)) : 0);
      if (!leaf) {
        const int l = add(node.left), r = add(node.right);
        t.left[static_cast<std::size_t>(at)] = split.inversed ? r : l;
        t.right[static_cast<std::size_t>(at)] = split.inversed ? l : r;
      }
      return at;
    };
    add(root);
    trees.push_back(std::move(t));
  }
  return trees;
}

}  // namespace

struct SweptVolumeDiscriminator::Impl {
  ClassifierKind kind = ClassifierKind::RandomForest;
  SweptVolumeParams feature_params;
  int feature_size = 0;
  int training_samples = 0;
  std::vector<double> weights;       // linear SVM: f = weights . x + bias (OpenCV's RAW_OUTPUT)
  double bias = 0;
  double platt_a = -1, platt_b = 0;  // and p = 1 / (1 + exp(a f + b))
  std::vector<Tree> trees;           // random forest: p = the fraction of trees voting held

  double decision(const std::vector<float>& x) const {
    double f = bias;
    for (std::size_t i = 0; i < weights.size(); ++i) f += weights[i] * x[i];
    return f;
  }
};

namespace {

// The feature size of a grid; throws InputError for a grid SweptVolume refuses.
int expected_size(const SweptVolumeParams& p) { return SweptVolume(geometry::GripperGeometry{}, geometry::Bin{}, p).feature_size(); }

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
    const auto svm = cv::ml::SVM::create();
    svm->setType(cv::ml::SVM::C_SVC);
    svm->setKernel(cv::ml::SVM::LINEAR);
    svm->setC(params.svm_c);
    svm->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS, 10000, 1e-6));
    svm->train(data);
    // Linear kernel: sum_k alpha_k (sv_k . x) - rho = w . x - rho with w = sum_k alpha_k sv_k.
    const cv::Mat sv = svm->getSupportVectors();
    cv::Mat alpha, index;
    impl->bias = -svm->getDecisionFunction(0, alpha, index);
    impl->weights.assign(static_cast<std::size_t>(size), 0.0);
    for (int k = 0; k < alpha.cols; ++k)
      for (int i = 0; i < size; ++i)
        impl->weights[static_cast<std::size_t>(i)] += alpha.at<double>(k) * sv.at<float>(index.at<int>(k), i);
    std::vector<double> f;
    std::vector<bool> labels;
    for (const auto& s : samples) {
      f.push_back(impl->decision(s.feature));
      labels.push_back(s.success);
    }
    std::tie(impl->platt_a, impl->platt_b) = fit_platt(f, labels);
  } else {
    const auto forest = cv::ml::RTrees::create();
    forest->setMaxDepth(params.forest_max_depth);
    forest->setMinSampleCount(params.forest_min_samples);
    forest->setCVFolds(0);
    forest->setUseSurrogates(false);
    forest->setCalculateVarImportance(false);
    forest->setActiveVarCount(0);  // sqrt of the feature size
    forest->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, params.forest_trees, 0));
    forest->train(data);
    impl->trees = export_forest(*forest);
  }
  return SweptVolumeDiscriminator(impl);
}

double SweptVolumeDiscriminator::probability(const std::vector<float>& feature) const {
  if (static_cast<int>(feature.size()) != impl_->feature_size)
    throw InputError("parameter", "feature", "size " + std::to_string(feature.size()) + ", the model expects " +
                                                 std::to_string(impl_->feature_size));
  if (impl_->kind == ClassifierKind::LinearSvm) return sigmoid_probability(impl_->decision(feature), impl_->platt_a, impl_->platt_b);
  double held = 0;
  for (const auto& t : impl_->trees) held += tree_vote(t, feature);
  return held / static_cast<double>(impl_->trees.size());
}

void SweptVolumeDiscriminator::save(const std::filesystem::path& path) const {
  const auto& g = impl_->feature_params;
  io::detail::Json j;
  j["format"] = "binpick swept-volume discriminator";
  j["format_version"] = kDiscriminatorFormatVersion;
  j["classifier"] = to_string(impl_->kind);
  j["feature_size"] = impl_->feature_size;
  j["training_samples"] = impl_->training_samples;
  j["swept_volume"] = {{"cells_closing", g.cells_closing}, {"cells_width", g.cells_width}, {"cells_length", g.cells_length},
                       {"saturation", g.saturation},       {"target_clearance", g.target_clearance}, {"wall_scale", g.wall_scale},
                       {"size_scale", g.size_scale},       {"arm_scale", g.arm_scale}};
  if (impl_->kind == ClassifierKind::LinearSvm) {
    j["linear"] = {{"weights", impl_->weights}, {"bias", impl_->bias}, {"platt", {impl_->platt_a, impl_->platt_b}}};
  } else {
    io::detail::Json trees = io::detail::Json::array();
    for (const auto& t : impl_->trees)
      trees.push_back({{"var", t.var}, {"threshold", t.threshold}, {"left", t.left}, {"right", t.right}, {"label", t.label}});
    j["forest"] = {{"trees", trees}};
  }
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
                                                std::to_string(kDiscriminatorFormatVersion) +
                                                " (features of another layout: train the model again on trials of this binpick)");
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
  g.size_scale = field<double>(sv, "size_scale", src, "swept_volume");
  g.arm_scale = field<double>(sv, "arm_scale", src, "swept_volume");
  impl->feature_size = field<int>(j, "feature_size", src);
  if (impl->feature_size != expected_size(g))
    throw InputError(src, "feature_size", std::to_string(impl->feature_size) + " does not match the swept-volume grid (" +
                                              std::to_string(expected_size(g)) + ")");
  impl->training_samples = field<int>(j, "training_samples", src);
  if (impl->kind == ClassifierKind::LinearSvm) {
    const auto& m = j.contains("linear") ? j.at("linear") : io::detail::Json();
    impl->weights = field<std::vector<double>>(m, "weights", src, "linear");
    impl->bias = field<double>(m, "bias", src, "linear");
    const auto platt = field<std::vector<double>>(m, "platt", src, "linear");
    if (impl->weights.size() != static_cast<std::size_t>(impl->feature_size))
      throw InputError(src, "linear.weights", "expected " + std::to_string(impl->feature_size) + " weights");
    if (platt.size() != 2) throw InputError(src, "linear.platt", "must be two numbers");
    const auto finite = [](double v) { return std::isfinite(v); };
    if (!std::all_of(impl->weights.begin(), impl->weights.end(), finite) || !std::all_of(platt.begin(), platt.end(), finite))
      throw InputError(src, "linear", "holds a non-finite number");
    impl->platt_a = platt[0];
    impl->platt_b = platt[1];
  } else {
    const auto& m = j.contains("forest") ? j.at("forest") : io::detail::Json();
    if (!m.is_object() || !m.contains("trees") || !m.at("trees").is_array() || m.at("trees").empty() ||
        m.at("trees").size() > 100'000)
      throw InputError(src, "forest.trees", "expected a list of 1 to 100000 trees");
    for (std::size_t n = 0; n < m.at("trees").size(); ++n) {
      const auto& tj = m.at("trees")[n];
      const std::string name = "forest.trees[" + std::to_string(n) + "]";
      Tree t;
      t.var = field<std::vector<int>>(tj, "var", src, name);
      t.threshold = field<std::vector<float>>(tj, "threshold", src, name);
      t.left = field<std::vector<int>>(tj, "left", src, name);
      t.right = field<std::vector<int>>(tj, "right", src, name);
      t.label = field<std::vector<int>>(tj, "label", src, name);
      const std::size_t size = t.var.size();
      if (size == 0 || t.threshold.size() != size || t.left.size() != size || t.right.size() != size || t.label.size() != size)
        throw InputError(src, name, "needs var, threshold, left, right and label of one non-zero length");
      for (std::size_t i = 0; i < size; ++i) {
        const bool leaf = t.var[i] < 0;
        const auto child = [&](int c) { return c > static_cast<int>(i) && c < static_cast<int>(size); };  // after it
        const bool ok = leaf ? t.var[i] == -1 && (t.label[i] == 0 || t.label[i] == 1)
                             : t.var[i] < impl->feature_size && std::isfinite(t.threshold[i]) && child(t.left[i]) && child(t.right[i]);
        if (!ok) throw InputError(src, name, "node " + std::to_string(i) + " is not a leaf of class 0 or 1 or a split on a feature with children after it");
      }
      impl->trees.push_back(std::move(t));
    }
  }
  return SweptVolumeDiscriminator(impl);
}

void append_training_set(const std::filesystem::path& path, const std::vector<TrainingSample>& samples) {
  std::string lines;
  for (const auto& t : samples) {
    io::detail::Json j;
    j["format_version"] = kTrainingSetFormatVersion;
    j["feature"] = t.feature;
    j["success"] = t.success;
    j["provenance"] = t.provenance;
    if (!t.group.empty()) j["group"] = t.group;
    if (!t.part.empty()) j["part"] = t.part;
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
  if (!out) throw IoError(path.string(), "cannot append to the training set");
}

std::vector<TrainingSample> load_training_set(const std::filesystem::path& path) {
  using io::detail::field;
  if (!std::filesystem::is_regular_file(path)) throw InputError(path.string(), "", "training set not found");
  std::ifstream in(path, std::ios::binary);
  std::vector<TrainingSample> samples;
  std::map<std::string, int> first_line;  // a trial (provenance, label, feature) -> its line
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
    if (version != kTrainingSetFormatVersion)
      throw InputError(where, "format_version", "is " + std::to_string(version) + ", this binpick reads " +
                                                    std::to_string(kTrainingSetFormatVersion) +
                                                    " (features of another layout: collect the trials again)");
    TrainingSample t;
    t.feature = field<std::vector<float>>(j, "feature", where);
    t.success = field<bool>(j, "success", where);
    t.provenance = field<std::string>(j, "provenance", where);
    if (j.contains("group")) t.group = field<std::string>(j, "group", where);
    if (j.contains("part")) t.part = field<std::string>(j, "part", where);
    if (!samples.empty() && t.feature.size() != samples.front().feature.size())
      throw InputError(where, "feature", "has " + std::to_string(t.feature.size()) + " values, the first line " +
                                             std::to_string(samples.front().feature.size()));
    if (!std::all_of(t.feature.begin(), t.feature.end(), [](float v) { return std::isfinite(v); }))
      throw InputError(where, "feature", "has a non-finite value");
    std::string key = t.provenance + '\n' + (t.success ? '1' : '0');
    key.append(reinterpret_cast<const char*>(t.feature.data()), t.feature.size() * sizeof(float));
    const auto [seen, added] = first_line.emplace(std::move(key), number);
    if (!added)
      throw InputError(where, "provenance", "repeats the trial of line " + std::to_string(seen->second) +
                                                " (the same trials appended twice, e.g. a shard merged twice?)");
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

}  // namespace binpick::planning
