// Seeded random numbers for the simulator. std::mt19937_64 is fully specified
// by the standard; std::normal_distribution is not (its algorithm is left to
// the library), so the normal sampler here is our own Box–Muller transform.
// Same seed, same platform: the same numbers bit for bit.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace skewmag::sim {

// SplitMix64: derives independent stream seeds from one user seed, so adding
// a noise source to one sensor does not shift the numbers of another.
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1, std::uint64_t stream = 0)
      : engine_(splitmix64(seed ^ splitmix64(stream + 0x5EEDull))) {}

  // Uniform in (0, 1): 53 random bits, never exactly 0 (log-safe).
  double uniform() {
    const std::uint64_t bits = engine_() >> 11;
    return (static_cast<double>(bits) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  // Standard normal, Box–Muller (the second variate of each pair is kept).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 6.283185307179586476925 * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace skewmag::sim
