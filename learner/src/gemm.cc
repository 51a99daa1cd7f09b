#include "gemm.h"

#include <stdexcept>

namespace tdaher::learner::detail {

namespace {
// Eigen checks no shapes under NDEBUG (Release) or EIGEN_NO_DEBUG (the sanitizer build, where this
// file is not instrumented either): a wrong shape must still stop here, before the kernel reads
// out of bounds.
void require(bool ok, const char* what) {
  if (!ok) throw std::logic_error(what);
}
}  // namespace

void multiply(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::MatrixXf& out) {
  require(a.cols() == b.rows(), "multiply: a.cols() != b.rows()");
  out.noalias() = a * b;
}

void multiply_transposed(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::MatrixXf& out) {
  require(a.rows() == b.rows(), "multiply_transposed: a.rows() != b.rows()");
  out.noalias() = a.transpose() * b;
}

void add_product_with_transposed(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::Ref<Eigen::MatrixXf> out) {
  require(a.cols() == b.cols() && out.rows() == a.rows() && out.cols() == b.rows(),
          "add_product_with_transposed: shapes do not match");
  out.noalias() += a * b.transpose();
}

}  // namespace tdaher::learner::detail
