// The nets' matrix products (libxsmm's kernels, or Eigen's with TDAHER_GEMM=eigen), the only place
// Eigen's GEMM kernel is instantiated, in a file of their own so that the sanitizer build can
// leave those vendor kernels uninstrumented
// (TDAHER_SANITIZE_GEMM=OFF in the debug preset: under ASan + UBSan it runs 70x slower, and the
// training tests cannot end). The callers, and every access of ours, stay instrumented.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "tdaher/learner/precision.h"

namespace tdaher::learner::detail {

using ConstMatrixRef = Eigen::Ref<const Eigen::MatrixXf>;

// With Precision::kBf16 each throws std::logic_error where bf16_supported() is false.
// b_rounded: b already rounded as the bf16 products take a right operand that is not transposed
// (round_bf16_column, column j of b at j * bf16_column_stride(b.rows())), which spares the product
// that pass over b (the nets round a layer's output column by column as they write it, while it
// is in L1); it must hold b's values. Used only where bf16_takes_rounded(...) says so, else ignored.
// a_rounded: a already rounded as that product takes its left operand (round_bf16_left), which
// spares the product its pass over a (a target net keeps its weights so between its changes);
// it must hold a's values. Used, like b_rounded, only where bf16_takes_rounded(...) says so.
// out = a * b
void multiply(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::MatrixXf& out,
              Precision precision = Precision::kFp32, const std::uint16_t* b_rounded = nullptr,
              const std::uint16_t* a_rounded = nullptr);
// out = a^T * b
void multiply_transposed(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::MatrixXf& out,
                         Precision precision = Precision::kFp32, const std::uint16_t* b_rounded = nullptr,
                         const std::uint16_t* a_rounded = nullptr);
// Whether a bf16 product of m x k by k x n rounds its operands (else it runs in fp32: a dimension
// of 1, or no libxsmm), i.e. whether a b_rounded would be taken.
bool bf16_takes_rounded(Eigen::Index m, Eigen::Index n, Eigen::Index k);
// A rounded right operand's column stride for k rows: k, or k + 1 for an odd k (a zero pair partner).
inline Eigen::Index bf16_column_stride(Eigen::Index k) { return k + (k & 1); }
// out[0, bf16_column_stride(k)) = one column of k values rounded to bf16 as the products round
// them (nearest even), then a zero for an odd k. Throws std::logic_error without libxsmm.
void round_bf16_column(const float* in, Eigen::Index k, std::uint16_t* out);
// The number of values round_bf16_left writes for an m x k matrix a: m pairs rows of k's pairs,
// or transposed k of m's.
inline std::size_t bf16_left_size(Eigen::Index m, Eigen::Index k, bool transposed) {
  return static_cast<std::size_t>(transposed ? k * bf16_column_stride(m) : m * bf16_column_stride(k));
}
// out = a rounded to bf16 as multiply(a, ...) takes its left operand (VNNI pairs), or with
// `transposed` as multiply_transposed(a, ...) takes it (a^T's pairs): bf16_left_size values.
// Throws std::logic_error without libxsmm.
void round_bf16_left(const ConstMatrixRef& a, bool transposed, std::uint16_t* out);
// out = a * b^T, or out += a * b^T if add; out already a.rows() x b.rows()
void product_with_transposed(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::Ref<Eigen::MatrixXf> out,
                             bool add, Precision precision = Precision::kFp32);

}  // namespace tdaher::learner::detail
