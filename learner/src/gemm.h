// The nets' matrix products (libxsmm's kernels, or Eigen's with TDAHER_GEMM=eigen), the only place
// Eigen's GEMM kernel is instantiated, in a file of their own so that the sanitizer build can
// leave those vendor kernels uninstrumented
// (TDAHER_SANITIZE_GEMM=OFF in the debug preset: under ASan + UBSan it runs 70x slower, and the
// training tests cannot end). The callers, and every access of ours, stay instrumented.
#pragma once

#include <Eigen/Core>

#include "tdaher/learner/precision.h"

namespace tdaher::learner::detail {

using ConstMatrixRef = Eigen::Ref<const Eigen::MatrixXf>;

// With Precision::kBf16 each throws std::logic_error where bf16_supported() is false.
// out = a * b
void multiply(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::MatrixXf& out,
              Precision precision = Precision::kFp32);
// out = a^T * b
void multiply_transposed(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::MatrixXf& out,
                         Precision precision = Precision::kFp32);
// out = a * b^T, or out += a * b^T if add; out already a.rows() x b.rows()
void product_with_transposed(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::Ref<Eigen::MatrixXf> out,
                             bool add, Precision precision = Precision::kFp32);

}  // namespace tdaher::learner::detail
