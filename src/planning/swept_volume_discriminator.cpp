#include "binpick/planning/swept_volume_discriminator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>

#include "binpick/error.hpp"
#include "internal/json.hpp"
#include "training_samples.hpp"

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
  std::optional<geometry::GripperGeometry> gripper;

  double decision(const std::vector<float>& x) const {
    double f = bias;
    for (std::size_t i = 0; i < weights.size(); ++i) f += weights[i] * x[i];
    return f;
  }
};

namespace {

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
SweptVolumeDiscriminator::SweptVolumeDiscriminator(const SweptVolumeDiscriminator&) = default;
SweptVolumeDiscriminator& SweptVolumeDiscriminator::operator=(const SweptVolumeDiscriminator&) = default;
SweptVolumeDiscriminator::SweptVolumeDiscriminator(SweptVolumeDiscriminator&&) noexcept = default;
SweptVolumeDiscriminator& SweptVolumeDiscriminator::operator=(SweptVolumeDiscriminator&&) noexcept = default;
SweptVolumeDiscriminator::~SweptVolumeDiscriminator() = default;

ClassifierKind SweptVolumeDiscriminator::kind() const { return impl_->kind; }
int SweptVolumeDiscriminator::feature_size() const { return impl_->feature_size; }
const SweptVolumeParams& SweptVolumeDiscriminator::feature_params() const { return impl_->feature_params; }
int SweptVolumeDiscriminator::training_samples() const { return impl_->training_samples; }
const std::optional<geometry::GripperGeometry>& SweptVolumeDiscriminator::gripper() const { return impl_->gripper; }

std::string gripper_difference(const geometry::GripperGeometry& trained, const geometry::GripperGeometry& used, double tolerance) {
  std::string out;
  for (const auto& [name, field, doc] : geometry::kGripperLengths)
    if (std::abs(trained.*field - used.*field) > tolerance) {
      char text[128];
      std::snprintf(text, sizeof text, "%s%s %.3f m trained, %.3f m here", out.empty() ? "" : "; ", name, trained.*field, used.*field);
      out += text;
    }
  return out;
}

SweptVolumeDiscriminator SweptVolumeDiscriminator::train(const std::vector<TrainingSample>& samples, const DiscriminatorParams& params,
                                                         const SweptVolumeParams& feature_params,
                                                         const std::optional<geometry::GripperGeometry>& gripper) {
  const int size = detail::expected_size(feature_params);
  detail::check_samples(samples, size);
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
  impl->gripper = gripper;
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
  internal::Json j;
  j["format"] = "binpick swept-volume discriminator";
  j["format_version"] = kDiscriminatorFormatVersion;
  j["classifier"] = to_string(impl_->kind);
  j["feature_size"] = impl_->feature_size;
  j["training_samples"] = impl_->training_samples;
  j["swept_volume"] = {{"cells_closing", g.cells_closing}, {"cells_width", g.cells_width}, {"cells_length", g.cells_length},
                       {"saturation", g.saturation},       {"target_clearance", g.target_clearance}, {"wall_scale", g.wall_scale},
                       {"size_scale", g.size_scale},       {"arm_scale", g.arm_scale}};
  if (impl_->gripper) {
    internal::Json gripper = internal::Json::object();
    for (const auto& [name, field, doc] : geometry::kGripperLengths) gripper[name] = (*impl_->gripper).*field;
    j["gripper"] = gripper;
  }
  if (impl_->kind == ClassifierKind::LinearSvm) {
    j["linear"] = {{"weights", impl_->weights}, {"bias", impl_->bias}, {"platt", {impl_->platt_a, impl_->platt_b}}};
  } else {
    internal::Json trees = internal::Json::array();
    for (const auto& t : impl_->trees)
      trees.push_back({{"var", t.var}, {"threshold", t.threshold}, {"left", t.left}, {"right", t.right}, {"label", t.label}});
    j["forest"] = {{"trees", trees}};
  }
  internal::write_json_file(j, path);
}

SweptVolumeDiscriminator SweptVolumeDiscriminator::load(const std::filesystem::path& path) {
  using internal::field;
  const std::string src = path.string();
  const auto j = internal::read_json_file(path);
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
  const auto& sv = j.contains("swept_volume") ? j.at("swept_volume") : internal::Json();
  g.cells_closing = field<int>(sv, "cells_closing", src, "swept_volume");
  g.cells_width = field<int>(sv, "cells_width", src, "swept_volume");
  g.cells_length = field<int>(sv, "cells_length", src, "swept_volume");
  g.saturation = field<double>(sv, "saturation", src, "swept_volume");
  g.target_clearance = field<double>(sv, "target_clearance", src, "swept_volume");
  g.wall_scale = field<double>(sv, "wall_scale", src, "swept_volume");
  g.size_scale = field<double>(sv, "size_scale", src, "swept_volume");
  g.arm_scale = field<double>(sv, "arm_scale", src, "swept_volume");
  impl->feature_size = field<int>(j, "feature_size", src);
  if (impl->feature_size != detail::expected_size(g))
    throw InputError(src, "feature_size", std::to_string(impl->feature_size) + " does not match the swept-volume grid (" +
                                              std::to_string(detail::expected_size(g)) + ")");
  impl->training_samples = field<int>(j, "training_samples", src);
  if (j.contains("gripper")) {
    geometry::GripperGeometry gripper;
    for (const auto& [name, member, doc] : geometry::kGripperLengths) {
      gripper.*member = field<double>(j.at("gripper"), name, src, "gripper");
      if (!std::isfinite(gripper.*member) || gripper.*member < 0) throw InputError(src, std::string("gripper.") + name, "must be a length >= 0");
    }
    impl->gripper = gripper;
  }
  if (impl->kind == ClassifierKind::LinearSvm) {
    const auto& m = j.contains("linear") ? j.at("linear") : internal::Json();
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
    const auto& m = j.contains("forest") ? j.at("forest") : internal::Json();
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

}  // namespace binpick::planning
