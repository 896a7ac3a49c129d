// Labelled grasp trials: the JSON Lines training set and the checks before training.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "binpick/error.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"
#include "internal/json.hpp"
#include "training_samples.hpp"

namespace binpick::planning {

namespace detail {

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

}  // namespace detail

void append_training_set(const std::filesystem::path& path, const std::vector<TrainingSample>& samples) {
  std::string lines;
  for (const auto& t : samples) {
    internal::Json j;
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
  using internal::field;
  if (!std::filesystem::is_regular_file(path)) throw InputError(path.string(), "", "training set not found");
  std::ifstream in(path, std::ios::binary);
  std::vector<TrainingSample> samples;
  std::map<std::string, int> first_line;  // a trial (provenance, label, feature) -> its line
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::string where = path.string() + ":" + std::to_string(number);
    internal::Json j;
    try {
      j = internal::Json::parse(line);
    } catch (const internal::Json::exception&) {  // parse errors, and number overflow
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

}  // namespace binpick::planning
