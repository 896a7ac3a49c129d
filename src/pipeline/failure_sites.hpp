#pragma once
// The Picker's memory of failed picks, counted where the object lay:
// within half its diameter, so that an object a failed pick pushed is still the same one.
#include <algorithm>
#include <utility>
#include <vector>

#include "binpick/pipeline/step_state.hpp"
#include "binpick/types.hpp"

namespace binpick::pipeline::detail {

class FailureSites {
 public:
  using Site = PickMemory::FailureSite;
  explicit FailureSites(double object_diameter, std::vector<Site> sites = {}) : diameter_(object_diameter), sites_(std::move(sites)) {}

  /// One more failed pick of the object at `where` (its position follows the object).
  void failed(const Vec3& where) {
    if (const auto f = find(where); f != sites_.end()) {
      ++f->picks;
      f->position = where;
    } else {
      sites_.push_back({where, 1, false});
    }
  }

  /// A pick that held its object at `where` clears the failures within one object diameter
  /// of it: its own, and its neighbours' (a neighbour that blocked the fingers may have left
  /// with it).
  void held(const Vec3& where) {
    sites_.erase(std::remove_if(sites_.begin(), sites_.end(), [&](const Site& f) { return (f.position - where).norm() < diameter_; }),
                 sites_.end());
  }

  /// Failed picks counted for the object at `p`.
  int picks(const Vec3& p) const {
    const auto f = std::find_if(sites_.begin(), sites_.end(), [&](const Site& s) { return near(s, p); });
    return f == sites_.end() ? 0 : f->picks;
  }

  /// True once per object, after its second failed pick: the time to see it from another view.
  bool review(const Vec3& p) {
    const auto f = find(p);
    if (f == sites_.end() || f->picks != 2 || f->reviewed) return false;
    f->reviewed = true;
    return true;
  }

  const std::vector<Site>& sites() const { return sites_; }

 private:
  bool near(const Site& s, const Vec3& p) const { return (s.position - p).norm() < 0.5 * diameter_; }
  std::vector<Site>::iterator find(const Vec3& p) {
    return std::find_if(sites_.begin(), sites_.end(), [&](const Site& s) { return near(s, p); });
  }

  double diameter_;
  std::vector<Site> sites_;
};

}  // namespace binpick::pipeline::detail
