// Whether a run of floats holds no Inf or NaN, for the learner's summed gradients (every update)
// and the wire checks of every batch a learner node takes.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>

namespace tdaher::util {

// No value has all exponent bits set: one pass without an early exit, which the compiler
// vectorises (std::isfinite value by value with an early exit, as Eigen's isFinite().all() and
// std::all_of compile to, ran a value at a time: 4 % of a bf16 update at batch 256).
inline bool all_finite(std::span<const float> values) {
  std::uint32_t nonfinite = 0;
  for (const float value : values) {
    std::uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    nonfinite |= static_cast<std::uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  return nonfinite == 0;
}

}  // namespace tdaher::util
