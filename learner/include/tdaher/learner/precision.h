// What the nets' matrix products compute in (ddpg.precision). Everything else stays fp32: the
// parameters (master weights), their gradients' sums, Adam, the target nets' averaging, biases,
// activations and the losses.
#pragma once

#include <string_view>

namespace tdaher::learner {

enum class Precision {
  kFp32,  // fp32 operands, fp32 sums
  // Operands rounded to bfloat16 (round to nearest even), products summed in fp32 (libxsmm's
  // bf16 kernels: vdpbf16ps on AVX512-BF16, emulated on other AVX-512 CPUs). Products with a
  // dimension of 1 (the critic's last layer) stay fp32.
  kBf16,
};

// Whether this build and CPU run kBf16: the libxsmm build on an AVX-512 CPU.
bool bf16_supported();

// "fp32" or "bf16" (ddpg.precision's values); throws std::invalid_argument for another name.
Precision precision_from_name(std::string_view name);

}  // namespace tdaher::learner
