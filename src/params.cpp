#include "binpick/params.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "binpick/error.hpp"

namespace binpick {
namespace {

std::string number(double v) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, v).ptr;  // the shortest text that reads back as v
  return std::string(text, end);
}

template <class T>
std::string listed(const std::vector<T>& items, const char* last) {
  std::string text;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if constexpr (std::is_same_v<T, std::string>) text += items[i];
    else text += std::to_string(items[i]);
    if (i + 2 < items.size()) text += ", ";
    else if (i + 2 == items.size()) text += last;
  }
  return text;
}

}  // namespace

std::string to_string(const ParamValue& value) {
  if (const auto* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const auto* i = std::get_if<long long>(&value)) return std::to_string(*i);
  if (const auto* d = std::get_if<double>(&value)) return number(*d);
  if (const auto* s = std::get_if<std::string>(&value)) return *s;
  std::string text = "[";
  for (double v : std::get<std::vector<double>>(value)) text += (text.size() > 1 ? ", " : "") + number(v);
  return text + "]";
}

std::string ParamInfo::range_text() const {
  if (!choices.empty()) return listed(choices, " or ");
  if (!allowed.empty()) return listed(allowed, " or ");
  const bool low = std::isfinite(min), high = std::isfinite(max);
  if (low && high) return std::string(min_open ? "(" : "[") + number(min) + ", " + number(max) + (max_open ? ")" : "]");
  if (low) return std::string(min_open ? "> " : ">= ") + number(min);
  if (high) return std::string(max_open ? "< " : "<= ") + number(max);
  return "";
}

std::string ParamInfo::problem(const ParamValue& value) const {
  const auto out_of_range = [&](double v) {
    return !(v > min || (!min_open && v == min)) || !(v < max || (!max_open && v == max));
  };
  const std::string must = choices.empty() && allowed.empty() && std::isfinite(min) && std::isfinite(max) ? "must be in " : "must be ";
  switch (kind) {
    case Kind::Boolean:
      return "";
    case Kind::Choice: {
      const auto& text = std::get<std::string>(value);
      return std::find(choices.begin(), choices.end(), text) != choices.end()
                 ? ""
                 : "unknown '" + text + "' (known: " + listed(choices, ", ") + ")";
    }
    case Kind::Integer: {
      const long long v = std::get<long long>(value);
      const bool bad = allowed.empty() ? out_of_range(static_cast<double>(v))
                                       : std::find(allowed.begin(), allowed.end(), v) == allowed.end();
      return bad ? must + range_text() + ", got " + std::to_string(v) : "";
    }
    case Kind::Real: {
      const double v = std::get<double>(value);
      if (!std::isfinite(v)) return "must be a finite number, got " + number(v);
      return out_of_range(v) ? must + range_text() + ", got " + number(v) : "";
    }
    case Kind::Reals: {
      const auto& values = std::get<std::vector<double>>(value);
      if (not_empty && values.empty()) return "needs at least one value";
      for (std::size_t i = 0; i < values.size(); ++i) {
        if (!std::isfinite(values[i])) return "must be finite numbers, got " + number(values[i]) + " (item " + std::to_string(i) + ")";
        if (out_of_range(values[i]))
          return "each " + must + range_text() + ", got " + number(values[i]) + " (item " + std::to_string(i) + ")";
      }
      return "";
    }
  }
  return "";
}

std::string reference_table(const std::vector<BoundParam>& fields) {
  std::string table = "| key | default | range | meaning |\n|---|---|---|---|\n";
  for (const auto& f : fields) {
    const std::string shown = f.info->derived.empty() ? "`" + to_string(f.get()) + "`" : "derived from " + f.info->derived;
    table += "| `" + f.info->name + "` | " + shown + " | " + f.info->range_text() + " | " + f.info->doc + " |\n";
  }
  return table;
}

namespace detail {
void throw_param_error(const std::string& field, const std::string& problem) { throw InputError("parameter", field, problem); }
}  // namespace detail

}  // namespace binpick
