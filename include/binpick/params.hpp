#pragma once
/// @file
/// Parameters written once. A Params struct's schema lists the fields a cell file sets: each
/// field's key, kind, range, documentation and default (the struct's own). The cell reader and
/// writer, their key lists, the Params' validate() and the cell reference (docs/cell.md) are
/// all derived from it, so a new parameter is one member and one schema line.

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace binpick {

/// A parameter's value as a cell file holds it.
using ParamValue = std::variant<bool, long long, double, std::vector<double>, std::string>;

/// What one field is: its key, its kind and range, its documentation.
struct ParamInfo {
  enum class Kind { Boolean, Integer, Real, Reals, Choice };
  std::string name;  ///< the key in the cell file
  Kind kind = Kind::Real;
  std::string doc;   ///< one line, the unit first where it has one ("[m] ...")
  double min = -std::numeric_limits<double>::infinity();  ///< the range (of each element for Reals)
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false, max_open = false;                ///< the bound itself excluded
  std::vector<long long> allowed;    ///< Integer: the only values taken (empty: the range)
  std::vector<std::string> choices;  ///< Choice: the names taken
  bool not_empty = false;            ///< Reals: at least one
  /// Not empty: a field the library derives (from the object, the sensor, ...) unless the cell
  /// file sets it; this says from what. The writer leaves it out unless the file gave it.
  std::string derived;
  /// A cell's default where it differs from the struct's (the library's own stays the paper's
  /// choice; a cell starts from what works best on the parts zoo).
  std::optional<ParamValue> cell_default;
  bool in_cell = true;  ///< false: validated, but no key of the cell file (set in code only)

  // Ranges, chained on the field a schema just added.
  ParamInfo& at_least(double v) { return min = v, min_open = false, *this; }
  ParamInfo& above(double v) { return min = v, min_open = true, *this; }
  ParamInfo& at_most(double v) { return max = v, max_open = false, *this; }
  ParamInfo& within(double lo, double hi) { return at_least(lo).at_most(hi); }
  ParamInfo& one_of(std::vector<long long> values) { return allowed = std::move(values), *this; }
  ParamInfo& non_empty() { return not_empty = true, *this; }
  ParamInfo& derived_from(std::string what) { return derived = std::move(what), *this; }
  ParamInfo& in_a_cell(ParamValue value) { return cell_default = std::move(value), *this; }
  ParamInfo& code_only() { return in_cell = false, *this; }

  /// Why `value` does not fit ("must be in [0, 1], got 2"), or "" when it does.
  std::string problem(const ParamValue& value) const;
  /// The range as the reference page and the messages say it: "[0, 1]", "> 0", "4, 6, 8, 12 or 20".
  std::string range_text() const;
};

/// A value as the reference page prints it (`0.2`, `[0.55, 0.65]`, `true`, `region_growing`).
std::string to_string(const ParamValue& value);

/// One field of one object: what io reads into and writes from without knowing its type.
struct BoundParam {
  const ParamInfo* info = nullptr;
  std::function<ParamValue()> get;
  std::function<void(const ParamValue&)> set;
};

/// A reference table of the fields (markdown): key, default (their current values), range and
/// meaning; a derived field says from what instead of a default.
std::string reference_table(const std::vector<BoundParam>& fields);

/// The schema of a Params struct P: its cell fields, in the order the file lists them.
template <class P>
class ParamSchema {
 public:
  struct Field {
    ParamInfo info;
    std::function<ParamValue(const P&)> get;
    std::function<void(P&, const ParamValue&)> set;
  };

  ParamInfo& add(std::string name, bool P::*m, std::string doc) { return add_member(std::move(name), ParamInfo::Kind::Boolean, m, std::move(doc)); }
  ParamInfo& add(std::string name, double P::*m, std::string doc) { return add_member(std::move(name), ParamInfo::Kind::Real, m, std::move(doc)); }
  ParamInfo& add(std::string name, std::vector<double> P::*m, std::string doc) {
    return add_member(std::move(name), ParamInfo::Kind::Reals, m, std::move(doc));
  }
  ParamInfo& add(std::string name, float P::*m, std::string doc) {
    return push(described(std::move(name), ParamInfo::Kind::Real, std::move(doc)), [m](const P& p) -> ParamValue { return double{p.*m}; },
                [m](P& p, const ParamValue& v) { p.*m = static_cast<float>(std::get<double>(v)); });
  }
  ParamInfo& add(std::string name, int P::*m, std::string doc) {
    return push(described(std::move(name), ParamInfo::Kind::Integer, std::move(doc)),
                [m](const P& p) -> ParamValue { return static_cast<long long>(p.*m); },
                [m](P& p, const ParamValue& v) { p.*m = static_cast<int>(std::get<long long>(v)); });
  }
  ParamInfo& add(std::string name, std::uint64_t P::*m, std::string doc) {
    return push(described(std::move(name), ParamInfo::Kind::Integer, std::move(doc)),
                [m](const P& p) -> ParamValue { return static_cast<long long>(p.*m); },
                [m](P& p, const ParamValue& v) { p.*m = static_cast<std::uint64_t>(std::get<long long>(v)); });
  }
  /// An enum by its names.
  template <class E>
  ParamInfo& add(std::string name, E P::*m, std::vector<std::pair<std::string, E>> names, std::string doc) {
    ParamInfo info = described(std::move(name), ParamInfo::Kind::Choice, std::move(doc));
    for (const auto& n : names) info.choices.push_back(n.first);
    return push(std::move(info),
                [m, names](const P& p) -> ParamValue {
                  for (const auto& [text, e] : names)
                    if (e == p.*m) return text;
                  return std::string("?");
                },
                [m, names](P& p, const ParamValue& v) {
                  for (const auto& [text, e] : names)
                    if (text == std::get<std::string>(v)) p.*m = e;
                });
  }
  /// The fields of a member's own schema, as this one's (a section made of several structs).
  template <class M>
  void include(M P::*m, const ParamSchema<M>& schema) {
    for (const auto& f : schema.fields())
      fields_.push_back({f.info, [m, get = f.get](const P& p) { return get(p.*m); },
                         [m, set = f.set](P& p, const ParamValue& v) { set(p.*m, v); }});
  }

  const std::vector<Field>& fields() const { return fields_; }

  /// The cell fields of `p`, bound to it.
  std::vector<BoundParam> bind(P& p) const {
    std::vector<BoundParam> bound;
    for (const auto& f : fields_)
      if (f.info.in_cell) bound.push_back({&f.info, [&p, get = f.get] { return get(p); }, [&p, set = f.set](const ParamValue& v) { set(p, v); }});
    return bound;
  }

  /// @throws InputError("parameter", prefix + key, problem) for the first field out of range
  void validate(const P& p, const std::string& prefix) const;

  /// Sets the fields that have a cell default to it.
  void apply_cell_defaults(P& p) const {
    for (const auto& f : fields_)
      if (f.info.cell_default) f.set(p, *f.info.cell_default);
  }

  /// Copies the cell fields of `from` onto `to`, but a derived field only when `given` holds
  /// prefix + its key (the cell file set it): what a cell sets over what the library derived.
  void overlay(const P& from, P& to, const std::set<std::string>& given, const std::string& prefix) const {
    for (const auto& f : fields_)
      if (f.info.in_cell && (f.info.derived.empty() || given.count(prefix + f.info.name))) f.set(to, f.get(from));
  }

 private:
  static ParamInfo described(std::string name, ParamInfo::Kind kind, std::string doc) {
    ParamInfo info;
    info.name = std::move(name);
    info.kind = kind;
    info.doc = std::move(doc);
    return info;
  }
  template <class T>
  ParamInfo& add_member(std::string name, ParamInfo::Kind kind, T P::*m, std::string doc) {
    return push(described(std::move(name), kind, std::move(doc)), [m](const P& p) -> ParamValue { return p.*m; },
                [m](P& p, const ParamValue& v) { p.*m = std::get<T>(v); });
  }
  ParamInfo& push(ParamInfo info, std::function<ParamValue(const P&)> get, std::function<void(P&, const ParamValue&)> set) {
    fields_.push_back({std::move(info), std::move(get), std::move(set)});
    return fields_.back().info;
  }
  std::vector<Field> fields_;
};

namespace detail {
[[noreturn]] void throw_param_error(const std::string& field, const std::string& problem);
}

template <class P>
void ParamSchema<P>::validate(const P& p, const std::string& prefix) const {
  for (const auto& f : fields_) {
    const std::string problem = f.info.problem(f.get(p));
    if (!problem.empty()) detail::throw_param_error(prefix + f.info.name, problem);
  }
}

}  // namespace binpick
