#include "gemm.h"

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#if TDAHER_GEMM_LIBXSMM
#include <immintrin.h>
#include <libxsmm.h>
#endif

namespace tdaher::learner::detail {

namespace {
// Eigen checks no shapes under NDEBUG (Release) or EIGEN_NO_DEBUG (the sanitizer build, where this
// file is not instrumented either): a wrong shape must still stop here, before the kernel reads
// out of bounds.
void require(bool ok, const char* what) {
  if (!ok) throw std::logic_error(what);
}

#if TDAHER_GEMM_LIBXSMM
// libxsmm's initialisation (run by its first dispatch otherwise) puts OMP_PROC_BIND=TRUE into the
// process's environment where it is unset. This process's OpenMP runtime read its settings
// before, but every process it starts would inherit it: `tdaher train`'s own bf16 check then
// bound each node's OpenMP threads, and its learner (ddpg.threads 0 counts the cores it may run
// on) to one core. So libxsmm is initialised here, before main() and any thread, and the
// environment left as it was.
[[maybe_unused]] const bool kLibxsmmInitialised = [] {
  const bool bind_was_set = std::getenv("OMP_PROC_BIND") != nullptr;
  libxsmm_init();
  if (!bind_was_set) unsetenv("OMP_PROC_BIND");
  return true;
}();

// libxsmm JIT-compiles one kernel per shape (m, n, k, leading dimensions, beta, transposes) on the
// first call and finds it in its registry after that: 0.97-0.99 of a core's FMA peak on the
// hidden layers' shapes against Eigen's 0.65-0.67 (learner_bench's BM_Gemm*). All column-major:
// c (m x n) = a (m x k) * op(b) + beta * c.
void xsmm(const float* a, int lda, const float* b, int ldb, float* c, int ldc, int m, int n, int k, float beta,
          bool transpose_b) {
  const float alpha = 1.0f;
  const int flags = transpose_b ? LIBXSMM_GEMM_FLAG_TRANS_B : LIBXSMM_GEMM_FLAG_NONE;
  const libxsmm_smmfunction kernel = libxsmm_smmdispatch(m, n, k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  if (kernel == nullptr) throw std::runtime_error("libxsmm: no kernel for this matrix product's shape");
  kernel(a, b, c);
}

int stride(const ConstMatrixRef& m) { return static_cast<int>(m.outerStride()); }

// A product with a dimension of 1 (the critic's last layer, forward and backward) is a
// matrix-vector or outer product, which Eigen does in a fifth of libxsmm's time (1.2 against
// 5.2 us for 1 x 256 times 256 x 128).
bool use_eigen(Eigen::Index m, Eigen::Index n, Eigen::Index k) { return m == 1 || n == 1 || k == 1; }

#if defined(__AVX512F__)
// r[i] = element i of each of r[0..15] (a 16 x 16 transpose of 32-bit values in registers): three
// rounds of interleaving 32-bit, 64-bit, then 128-bit pieces of pairs of registers. Moves only:
// any 32-bit payload (a pair of bf16 values too) keeps its bits.
void transpose16_registers(__m512* r) {
  __m512 t[16];  // NOLINT: a std::array of a vector type drops its alignment attribute
  for (int i = 0; i < 16; i += 2) {
    t[i] = _mm512_unpacklo_ps(r[i], r[i + 1]);
    t[i + 1] = _mm512_unpackhi_ps(r[i], r[i + 1]);
  }
  const auto lo = [](__m512 a, __m512 b) {
    return _mm512_castpd_ps(_mm512_unpacklo_pd(_mm512_castps_pd(a), _mm512_castps_pd(b)));
  };
  const auto hi = [](__m512 a, __m512 b) {
    return _mm512_castpd_ps(_mm512_unpackhi_pd(_mm512_castps_pd(a), _mm512_castps_pd(b)));
  };
  for (int i = 0; i < 16; i += 4) {
    r[i] = lo(t[i], t[i + 2]);
    r[i + 1] = hi(t[i], t[i + 2]);
    r[i + 2] = lo(t[i + 1], t[i + 3]);
    r[i + 3] = hi(t[i + 1], t[i + 3]);
  }
  for (int h = 0; h < 16; h += 8) {
    for (int i = 0; i < 4; ++i) {
      t[h + i] = _mm512_shuffle_f32x4(r[h + i], r[h + i + 4], 0x88);
      t[h + i + 4] = _mm512_shuffle_f32x4(r[h + i], r[h + i + 4], 0xdd);
    }
  }
  for (int i = 0; i < 8; ++i) {
    r[i] = _mm512_shuffle_f32x4(t[i], t[i + 8], 0x88);
    r[i + 8] = _mm512_shuffle_f32x4(t[i], t[i + 8], 0xdd);
  }
}

// out = in^T for a 16 x 16 block, column-major (column c of `in` is the 16 floats at in + c * ldi).
void transpose16(const float* in, Eigen::Index ldi, float* out, Eigen::Index ldo) {
  __m512 r[16];  // NOLINT: as above
  for (int i = 0; i < 16; ++i) r[i] = _mm512_loadu_ps(in + i * ldi);
  transpose16_registers(r);
  for (int i = 0; i < 16; ++i) _mm512_storeu_ps(out + i * ldo, r[i]);
}
#endif

// out (a.cols() x a.rows(), packed) = a^T: by 16 x 16 blocks where AVX-512 is there, 10x Eigen's
// element-by-element transpose for 256 x 256 (5 against 60 us); a copy moves no value's bits.
void transpose(const ConstMatrixRef& a, float* out) {
  const Eigen::Index m = a.rows(), n = a.cols(), ldi = a.outerStride();
  const float* in = a.data();
  Eigen::Index i = 0;
#if defined(__AVX512F__)
  for (; i + 16 <= m; i += 16) {
    Eigen::Index j = 0;
    for (; j + 16 <= n; j += 16) transpose16(in + i + j * ldi, ldi, out + j + i * n, n);
    for (; j < n; ++j) {
      for (Eigen::Index k = i; k < i + 16; ++k) out[j + k * n] = in[k + j * ldi];
    }
  }
#endif
  for (; i < m; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) out[j + i * n] = in[i + j * ldi];
  }
}

// libxsmm's JIT has no kernel for a transposed a, so multiply_transposed transposes it first into
// this thread's buffer, which only grows: no allocation once warm.
float* transposed(const ConstMatrixRef& a) {
  thread_local std::vector<float> buffer;
  const auto size = static_cast<std::size_t>(a.size());
  if (buffer.size() < size) buffer.resize(size);
  transpose(a, buffer.data());
  return buffer.data();
}

// Precision::kBf16: libxsmm's bf16 kernels take a in its VNNI layout (k's pairs side by side:
// a(i, 2p) and a(i, 2p + 1) at 2 * (p * m + i) and the next value) and b as plain column-major
// bf16, k even, and sum in fp32 into c. Both operands are rounded into this thread's buffers on
// each call (perf: the conversions are about 9 % of a bf16 update), unless the caller hands one
// over rounded already (a target net's weights, kept between its changes; a layer's output).
using Bf16 = libxsmm_bfloat16;

// Round to nearest even, as vcvtneps2bf16 does, which also treats denormal inputs as zero and
// keeps NaNs quiet: so the vector loops below and their scalar tails give the same bits.
Bf16 to_bf16(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  if ((u & 0x7f800000u) == 0) return static_cast<Bf16>((u >> 16) & 0x8000u);
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<Bf16>((u >> 16) | 0x40u);
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<Bf16>(u >> 16);
}

// out[i] = bf16(in[i]), i < n
void to_bf16(const float* in, Eigen::Index n, Bf16* out) {
  Eigen::Index i = 0;
#if defined(__AVX512BF16__)
  for (; i + 16 <= n; i += 16) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), (__m256i)_mm512_cvtneps_pbh(_mm512_loadu_ps(in + i)));
  }
#endif
  for (; i < n; ++i) out[i] = to_bf16(in[i]);
}

// out[2i] = bf16(c0[i]), out[2i + 1] = bf16(c1[i]) (0 without c1), i < rows: two columns side by side.
void to_bf16_pairs(const float* c0, const float* c1, Eigen::Index rows, Bf16* out) {
  Eigen::Index i = 0;
#if defined(__AVX512BF16__)
  if (c1 != nullptr) {
    // cvtne2ps puts c0's 16 values in the low half, c1's in the high half; this interleaves them.
    alignas(64) static constexpr std::uint16_t kInterleave[32] = {0,  16, 1,  17, 2,  18, 3,  19, 4,  20, 5,
                                                                  21, 6,  22, 7,  23, 8,  24, 9,  25, 10, 26,
                                                                  11, 27, 12, 28, 13, 29, 14, 30, 15, 31};
    const __m512i order = _mm512_load_si512(kInterleave);
    for (; i + 16 <= rows; i += 16) {
      const auto both = (__m512i)_mm512_cvtne2ps_pbh(_mm512_loadu_ps(c1 + i), _mm512_loadu_ps(c0 + i));
      _mm512_storeu_si512(out + 2 * i, _mm512_permutexvar_epi16(order, both));
    }
  }
#endif
  for (; i < rows; ++i) {
    out[2 * i] = to_bf16(c0[i]);
    out[2 * i + 1] = c1 != nullptr ? to_bf16(c1[i]) : Bf16{0};
  }
}

Bf16* grown(std::vector<Bf16>& buffer, std::size_t size) {
  if (buffer.size() < size) buffer.resize(size);
  return buffer.data();
}

libxsmm_bsmmfunction bf16_kernel(int m, int n, int k, int ldc, float beta) {
  const float alpha = 1.0f;
  const int flags = LIBXSMM_GEMM_FLAG_VNNI_A, lda = m, ldb = k;
  return libxsmm_bsmmdispatch(m, n, k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
}

// The VNNI form of a^T (m x k) for a (k x m, lda), without an fp32 transpose first:
// out[2 (i + p m) + h] = bf16(a(2p + h, i)), and 0 for 2p + h = k (odd k). Column i of a holds
// row i of a^T with its pairs side by side already, so 16 columns x 16 pairs are converted into
// 16 registers of 32-bit pairs and transposed in registers.
void to_bf16_pairs_transposed(const float* a, Eigen::Index lda, int k, int m, Bf16* out) {
  const auto scalar = [&](int i, int p) {
    const float* col = a + i * lda;
    out[2 * (i + static_cast<Eigen::Index>(p) * m)] = to_bf16(col[2 * p]);
    out[2 * (i + static_cast<Eigen::Index>(p) * m) + 1] = 2 * p + 1 < k ? to_bf16(col[2 * p + 1]) : Bf16{0};
  };
  const int pairs = (k + 1) / 2;
  int i = 0;
#if defined(__AVX512BF16__)
  for (; i + 16 <= m; i += 16) {
    int p = 0;
    for (; p + 16 <= k / 2; p += 16) {
      __m512 r[16];  // NOLINT: as in transpose16
      for (int c = 0; c < 16; ++c) {
        const float* col = a + (i + c) * lda + 2 * p;
        r[c] = _mm512_castsi512_ps((__m512i)_mm512_cvtne2ps_pbh(_mm512_loadu_ps(col + 16), _mm512_loadu_ps(col)));
      }
      transpose16_registers(r);
      for (int q = 0; q < 16; ++q) {
        _mm512_storeu_ps(out + 2 * (i + static_cast<Eigen::Index>(p + q) * m), r[q]);
      }
    }
    for (; p < pairs; ++p) {
      for (int c = i; c < i + 16; ++c) scalar(c, p);
    }
  }
#endif
  for (; i < m; ++i) {
    for (int p = 0; p < pairs; ++p) scalar(i, p);
  }
}

// out (column-major, k x n, column stride ldo) = bf16(b^T) for b (n x k, ldb), without an fp32
// transpose first: 16 x 16 blocks transposed in registers, then each row of 16 converted.
void to_bf16_transposed(const float* b, Eigen::Index ldb, int n, int k, Bf16* out, Eigen::Index ldo) {
  int j = 0;
#if defined(__AVX512BF16__)
  for (; j + 16 <= n; j += 16) {
    int p = 0;
    for (; p + 16 <= k; p += 16) {
      __m512 r[16];  // NOLINT: as in transpose16
      for (int c = 0; c < 16; ++c) r[c] = _mm512_loadu_ps(b + (p + c) * ldb + j);
      transpose16_registers(r);
      for (int q = 0; q < 16; ++q) {
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + (j + q) * ldo + p), (__m256i)_mm512_cvtneps_pbh(r[q]));
      }
    }
    for (; p < k; ++p) {
      for (int q = j; q < j + 16; ++q) out[q * ldo + p] = to_bf16(b[p * ldb + q]);
    }
  }
#endif
  for (; j < n; ++j) {
    for (int p = 0; p < k; ++p) out[j * ldo + p] = to_bf16(b[p * ldb + j]);
  }
}

// out = op(a) (m x k; a, or with a_transposed a^T for a k x m) in the VNNI layout the kernels take.
void to_bf16_vnni(const float* a, Eigen::Index lda, bool a_transposed, int m, int k, Bf16* out) {
  if (a_transposed) {
    to_bf16_pairs_transposed(a, lda, k, m, out);
    return;
  }
  for (int p = 0; 2 * p < k; ++p) {
    to_bf16_pairs(a + 2 * p * lda, 2 * p + 1 < k ? a + (2 * p + 1) * lda : nullptr, m, out + 2 * p * m);
  }
}

// c (m x n) = op(a) * op(b) + beta * c, the operands rounded to bf16, all column-major: op(a) is a
// (m x k, lda), or with a_transposed a^T for a (k x m, lda); op(b) is b (k x n, ldb), or with
// b_transposed b^T for b (n x k, ldb).
// b_rounded: b (not transposed) already rounded so (round_bf16_column's layout): used as it is;
// a_rounded: op(a) already in the VNNI layout (to_bf16_vnni's): used as it is.
void xsmm_bf16(const float* a, Eigen::Index lda, bool a_transposed, const float* b, Eigen::Index ldb, bool b_transposed,
               float* c, int ldc, int m, int n, int k, float beta, const Bf16* b_rounded = nullptr,
               const Bf16* a_rounded = nullptr) {
  thread_local std::vector<Bf16> a_buffer, b_buffer;
  const int k2 = k + (k & 1);  // an odd k gets a zero pair partner
  const Bf16* a16 = a_rounded;
  if (a16 == nullptr) {
    Bf16* rounded = grown(a_buffer, static_cast<std::size_t>(m) * k2);
    to_bf16_vnni(a, lda, a_transposed, m, k, rounded);
    a16 = rounded;
  }
  const bool b_given = b_rounded != nullptr && !b_transposed;
  Bf16* b16 = b_given ? nullptr : grown(b_buffer, static_cast<std::size_t>(k2) * n);
  if (b_transposed) {
    to_bf16_transposed(b, ldb, n, k, b16, k2);
    if (k2 != k) {
      for (int j = 0; j < n; ++j) b16[static_cast<std::ptrdiff_t>(j) * k2 + k] = 0;
    }
  } else if (!b_given) {  // as the nets round it when they hand it over (b_rounded)
    for (int j = 0; j < n; ++j) round_bf16_column(b + j * ldb, k, b16 + static_cast<std::ptrdiff_t>(j) * k2);
  }
  const libxsmm_bsmmfunction kernel = bf16_kernel(m, n, k2, ldc, beta);
  if (kernel == nullptr) {
    throw std::logic_error("libxsmm: no bf16 kernel for this product on this CPU (ddpg.precision bf16 needs AVX-512)");
  }
  kernel(a16, b_given ? b_rounded : b16, c);
}
#endif

void require_precision(Precision precision) {
  if (precision == Precision::kBf16 && !bf16_supported()) {
    throw std::logic_error("Precision::kBf16 on a build or CPU without bf16 products (bf16_supported() is false)");
  }
}
}  // namespace

}  // namespace tdaher::learner::detail

namespace tdaher::learner {

bool bf16_supported() {
#if TDAHER_GEMM_LIBXSMM
  static const bool supported = detail::bf16_kernel(32, 32, 32, 32, 0.0f) != nullptr;
  return supported;
#else
  return false;
#endif
}

Precision precision_from_name(std::string_view name) {
  if (name == "fp32") return Precision::kFp32;
  if (name == "bf16") return Precision::kBf16;
  throw std::invalid_argument("precision must be fp32 or bf16, got '" + std::string(name) + "'");
}

}  // namespace tdaher::learner

namespace tdaher::learner::detail {

bool bf16_takes_rounded(Eigen::Index m, Eigen::Index n, Eigen::Index k) {
#if TDAHER_GEMM_LIBXSMM
  return !use_eigen(m, n, k);
#else
  (void)m, (void)n, (void)k;
  return false;
#endif
}

void round_bf16_left(const ConstMatrixRef& a, bool transposed, std::uint16_t* out) {
#if TDAHER_GEMM_LIBXSMM
  const auto m = static_cast<int>(transposed ? a.cols() : a.rows()),
             k = static_cast<int>(transposed ? a.rows() : a.cols());
  to_bf16_vnni(a.data(), stride(a), transposed, m, k, out);
#else
  (void)a, (void)transposed, (void)out;
  throw std::logic_error("round_bf16_left: a build without libxsmm has no bf16 products");
#endif
}

void round_bf16_column(const float* in, Eigen::Index k, std::uint16_t* out) {
#if TDAHER_GEMM_LIBXSMM
  to_bf16(in, k, out);
  if (k & 1) out[k] = 0;
#else
  (void)in, (void)k, (void)out;
  throw std::logic_error("round_bf16_column: a build without libxsmm has no bf16 products");
#endif
}

void multiply(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::MatrixXf& out, Precision precision,
              const std::uint16_t* b_rounded, const std::uint16_t* a_rounded) {
  require(a.cols() == b.rows(), "multiply: a.cols() != b.rows()");
  require_precision(precision);
#if TDAHER_GEMM_LIBXSMM
  if (!use_eigen(a.rows(), b.cols(), a.cols())) {
    out.resize(a.rows(), b.cols());
    if (precision == Precision::kBf16) {
      xsmm_bf16(a.data(), stride(a), false, b.data(), stride(b), false, out.data(), static_cast<int>(out.rows()),
                static_cast<int>(a.rows()), static_cast<int>(b.cols()), static_cast<int>(a.cols()), 0.0f, b_rounded,
                a_rounded);
      return;
    }
    xsmm(a.data(), stride(a), b.data(), stride(b), out.data(), static_cast<int>(out.rows()), static_cast<int>(a.rows()),
         static_cast<int>(b.cols()), static_cast<int>(a.cols()), 0.0f, false);
    return;
  }
#endif
  (void)b_rounded, (void)a_rounded;  // the fp32 products below take a and b as they are
  out.noalias() = a * b;
}

void multiply_transposed(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::MatrixXf& out, Precision precision,
                         const std::uint16_t* b_rounded, const std::uint16_t* a_rounded) {
  require(a.rows() == b.rows(), "multiply_transposed: a.rows() != b.rows()");
  require_precision(precision);
#if TDAHER_GEMM_LIBXSMM
  if (!use_eigen(a.cols(), b.cols(), a.rows())) {
    out.resize(a.cols(), b.cols());
    const auto m = static_cast<int>(a.cols());
    if (precision == Precision::kBf16) {
      xsmm_bf16(a.data(), stride(a), true, b.data(), stride(b), false, out.data(), m, m, static_cast<int>(b.cols()),
                static_cast<int>(a.rows()), 0.0f, b_rounded, a_rounded);
      return;
    }
    xsmm(transposed(a), m, b.data(), stride(b), out.data(), m, m, static_cast<int>(b.cols()),
         static_cast<int>(a.rows()), 0.0f, false);
    return;
  }
#endif
  (void)b_rounded, (void)a_rounded;
  out.noalias() = a.transpose() * b;
}

void product_with_transposed(const ConstMatrixRef& a, const ConstMatrixRef& b, Eigen::Ref<Eigen::MatrixXf> out,
                             bool add, Precision precision) {
  require(a.cols() == b.cols() && out.rows() == a.rows() && out.cols() == b.rows(),
          "product_with_transposed: shapes do not match");
  require_precision(precision);
#if TDAHER_GEMM_LIBXSMM
  if (!use_eigen(a.rows(), b.rows(), a.cols())) {
    if (precision == Precision::kBf16) {  // libxsmm's bf16 kernels take no transposed b: rounded transposed
      xsmm_bf16(a.data(), stride(a), false, b.data(), stride(b), true, out.data(), static_cast<int>(out.outerStride()),
                static_cast<int>(a.rows()), static_cast<int>(b.rows()), static_cast<int>(a.cols()), add ? 1.0f : 0.0f);
      return;
    }
    xsmm(a.data(), stride(a), b.data(), stride(b), out.data(), static_cast<int>(out.outerStride()),
         static_cast<int>(a.rows()), static_cast<int>(b.rows()), static_cast<int>(a.cols()), add ? 1.0f : 0.0f, true);
    return;
  }
#endif
  if (add) {
    out.noalias() += a * b.transpose();
  } else {
    out.noalias() = a * b.transpose();
  }
}

}  // namespace tdaher::learner::detail
