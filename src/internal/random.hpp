#pragma once
// Internal: a small, portable, seedable random generator (splitmix64). Unlike the
// std:: distributions, its output is the same on every platform and standard library.
#include <cmath>
#include <cstdint>

namespace binpick::internal {

class Rng {
 public:
  /// `stream` selects an independent sequence for the same seed (e.g. one per pixel).
  explicit Rng(std::uint64_t seed, std::uint64_t stream = 0)
      : state_(seed ^ (stream * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull)) {
    next();
  }
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  ///< [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double gaussian() {  ///< standard normal, Box-Muller
    const double u1 = 1.0 - uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::uint64_t state_;
};

}  // namespace binpick::internal
