// Platform-independent random draws: std::mt19937_64's output is fixed by the standard, but the
// std distributions are not, so seeded runs use these instead.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace tdaher {

// A uniform double in [0, 1) from the top 53 bits of one draw.
inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// A uniform double in [lo, hi).
inline double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

// A standard normal draw (Box-Muller on two uniforms).
inline double standard_normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform01(rng);  // (0, 1]
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace tdaher
