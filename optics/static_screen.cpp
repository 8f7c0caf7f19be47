#include "optics/static_screen.hpp"

#include <fftw3.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <algorithm>
#include <bit>

#include <cmath>
#include <cstring>
#include <type_traits>
#include <string>

#include "core/error.hpp"
#include "core/sincos.hpp"
#include "optics/von_karman.hpp"

namespace sapps {

std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

// ---------------------------------------------------------------------------------------------
// LargeBuffer

namespace {
constexpr std::size_t kHugePage = std::size_t(2) << 20;
constexpr std::size_t kHugeFrom = std::size_t(256) << 10;
constexpr std::size_t kSlot = std::size_t(256) << 10;  // pooled sizes: 1-4 slots
constexpr int kPoolClasses = 4;
constexpr std::align_val_t kBufferAlign{64};

// A 2 MiB-aligned anonymous mapping of len bytes (a multiple of 2 MiB) advised MADV_HUGEPAGE, or
// null.
void* map_huge(std::size_t len) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // Map one huge page more than needed, keep the 2 MiB-aligned part, unmap the rest.
  void* raw = mmap(nullptr, len + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) return nullptr;
  const uintptr_t r = reinterpret_cast<uintptr_t>(raw);
  const uintptr_t a = (r + kHugePage - 1) & ~uintptr_t(kHugePage - 1);
  if (a > r) munmap(raw, a - r);
  if (r + kHugePage > a) munmap(reinterpret_cast<void*>(a + len), r + kHugePage - a);
  (void)madvise(reinterpret_cast<void*>(a), len, MADV_HUGEPAGE);  // a hint: failure is harmless
  return reinterpret_cast<void*>(a);
#else
  (void)len;
  return nullptr;
#endif
}

// Buffers of 256 KiB to 1 MiB (many per env: the screen state, spline rings) share huge pages:
// each page is cut into chunks of one size class (1-4 slots of 256 KiB), and a freed chunk is
// reused by the next buffer of its class. A huge page costs its first touch once (zeroing 2 MiB;
// far more on memory the VM's guest has never used), so sharing it cuts that cost per buffer by
// 2-8x. Pages are kept for the life of the process.
class HugePagePool {
 public:
  static HugePagePool& instance() {
    static HugePagePool pool;
    return pool;
  }
  void* take(int slots) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<void*>& free = free_[slots - 1];
    if (free.empty()) {
      char* page = static_cast<char*>(map_huge(kHugePage));
      if (!page) return nullptr;
      const std::size_t chunk = slots * kSlot;
      for (std::size_t at = (kHugePage / chunk - 1) * chunk;; at -= chunk) {  // lowest address last
        free.push_back(page + at);
        if (at == 0) break;
      }
    }
    void* p = free.back();
    free.pop_back();
    return p;
  }
  void give_back(void* p, int slots) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_[slots - 1].push_back(p);
  }

 private:
  std::mutex mutex_;
  std::vector<void*> free_[kPoolClasses];
};
}  // namespace

LargeBuffer::LargeBuffer(std::size_t bytes) : bytes_(bytes) {
  if (bytes == 0) return;
  if (bytes >= kHugeFrom && bytes <= kPoolClasses * kSlot) {
    const int slots = int((bytes + kSlot - 1) / kSlot);
    data_ = HugePagePool::instance().take(slots);
    if (data_) {
      pool_slots_ = slots;
      return;
    }
  } else if (bytes > kPoolClasses * kSlot) {
    const std::size_t len = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    data_ = map_huge(len);
    if (data_) {
      mapped_ = len;
      return;
    }
  }
  data_ = ::operator new(bytes, kBufferAlign);
}

void LargeBuffer::release() {
  if (!data_) return;
  if (pool_slots_) {
    HugePagePool::instance().give_back(data_, pool_slots_);
  } else if (mapped_) {
#if defined(__linux__)
    munmap(data_, mapped_);
#endif
  } else {
    ::operator delete(data_, kBufferAlign);
  }
  data_ = nullptr;
  pool_slots_ = 0;
  mapped_ = 0;
}

LargeBuffer::~LargeBuffer() { release(); }

LargeBuffer::LargeBuffer(LargeBuffer&& o) noexcept
    : data_(o.data_), bytes_(o.bytes_), mapped_(o.mapped_), pool_slots_(o.pool_slots_) {
  o.data_ = nullptr;
  o.bytes_ = o.mapped_ = 0;
  o.pool_slots_ = 0;
}

LargeBuffer& LargeBuffer::operator=(LargeBuffer&& o) noexcept {
  if (this != &o) {
    release();
    data_ = o.data_;
    bytes_ = o.bytes_;
    mapped_ = o.mapped_;
    pool_slots_ = o.pool_slots_;
    o.data_ = nullptr;
    o.bytes_ = o.mapped_ = 0;
    o.pool_slots_ = 0;
  }
  return *this;
}

LargeBuffer::LargeBuffer(const LargeBuffer& o) : LargeBuffer(o.bytes_) {
  if (bytes_) std::memcpy(data_, o.data_, bytes_);
}

LargeBuffer& LargeBuffer::operator=(const LargeBuffer& o) {
  if (this != &o) *this = LargeBuffer(o);
  return *this;
}

// ---------------------------------------------------------------------------------------------
// Batch standard normals.
namespace {

inline double from_bits(uint64_t b) { return std::bit_cast<double>(b); }
inline uint64_t to_bits(double d) { return std::bit_cast<uint64_t>(d); }

// ln(x) for normal positive x, branch-free so that loops over arrays vectorise.
// x = 2^e · m with m in [√½, √2); ln m = 2 atanh(s), s = (m-1)/(m+1), |s| <= 0.1716, by its
// odd series up to s^23 (truncation < 1e-19 relative).
inline double log_positive(double x) {
  const uint64_t b = to_bits(x);
  // The biased exponent as an exact double: (2^52 + e_biased) - 2^52.
  double e = from_bits((b >> 52) | 0x4330000000000000ull) - 4503599627370496.0 - 1023.0;
  double m = from_bits((b & 0x000FFFFFFFFFFFFFull) | 0x3FF0000000000000ull);
  // 1.0 where m > √2, else 0.0, through an integer mask (a ternary here stops gcc vectorising).
  const double big = from_bits(-uint64_t(m > 1.4142135623730951) & 0x3FF0000000000000ull);
  m *= 1.0 - 0.5 * big;
  e += big;
  const double s = (m - 1.0) / (m + 1.0);
  const double s2 = s * s;
  double p = 1.0 / 23;
  p = p * s2 + 1.0 / 21;
  p = p * s2 + 1.0 / 19;
  p = p * s2 + 1.0 / 17;
  p = p * s2 + 1.0 / 15;
  p = p * s2 + 1.0 / 13;
  p = p * s2 + 1.0 / 11;
  p = p * s2 + 1.0 / 9;
  p = p * s2 + 1.0 / 7;
  p = p * s2 + 1.0 / 5;
  p = p * s2 + 1.0 / 3;
  p = p * s2 + 1.0;
  return e * 0.6931471805599453 + 2.0 * s * p;
}

constexpr std::size_t kNormalChunk = 256;  // pairs per chunk

// Box-Muller for `pairs` <= kNormalChunk pairs into out[0..2·pairs). Split into simple loops so
// that each vectorises (the square root goes through Eigen, which does not set errno).
void normal_pairs(Rng& rng, double* out, std::size_t pairs) {
  alignas(64) uint64_t u[2 * kNormalChunk];
  alignas(64) double radius[kNormalChunk];
  alignas(64) double turns[kNormalChunk];
  for (std::size_t k = 0; k < 2 * pairs; ++k) u[k] = rng.next_u64();
  for (std::size_t k = 0; k < pairs; ++k) {
    // 52-bit uniforms from the mantissa: r in (0, 1], t in [0, 1).
    const double r = 2.0 - from_bits((u[2 * k] >> 12) | 0x3FF0000000000000ull);
    turns[k] = from_bits((u[2 * k + 1] >> 12) | 0x3FF0000000000000ull) - 1.0;
    radius[k] = -2.0 * log_positive(r);
  }
  Eigen::Map<Eigen::ArrayXd> rad(radius, Eigen::Index(pairs));
  rad = rad.sqrt();
  for (std::size_t k = 0; k < pairs; ++k) {
    double s, c;
    sincos_turns(turns[k], s, c);
    out[2 * k] = radius[k] * c;
    out[2 * k + 1] = radius[k] * s;
  }
}

}  // namespace

void fill_standard_normal(Rng& rng, double* out, std::size_t count) {
  alignas(64) double tmp[2 * kNormalChunk];
  std::size_t done = 0;
  while (done < count) {
    const std::size_t want = std::min(count - done, 2 * kNormalChunk);
    const std::size_t pairs = (want + 1) / 2;
    if (want == 2 * pairs) {
      normal_pairs(rng, out + done, pairs);
    } else {  // odd tail: the last pair's second value is dropped
      normal_pairs(rng, tmp, pairs);
      std::memcpy(out + done, tmp, want * sizeof(double));
    }
    done += want;
  }
}

void fill_standard_normal(Rng& rng, float* out, std::size_t count) {
  alignas(64) double tmp[2 * kNormalChunk];
  std::size_t done = 0;
  while (done < count) {
    const std::size_t want = std::min(count - done, 2 * kNormalChunk);
    normal_pairs(rng, tmp, (want + 1) / 2);
    for (std::size_t k = 0; k < want; ++k) out[done + k] = float(tmp[k]);
    done += want;
  }
}

// ---------------------------------------------------------------------------------------------
// StaticScreenGenerator

StaticScreenGenerator::StaticScreenGenerator(const Grid& grid, double L0, int oversampling, bool measure_fft_plans)
    : grid_(grid), L0_(L0), oversampling_(oversampling), n_(grid.n) {
  if (grid.n < 4) throw InputError("StaticScreenGenerator: grid needs n >= 4, got " + std::to_string(grid.n));
  if (!(grid.delta > 0) || !std::isfinite(grid.delta))
    throw InputError("StaticScreenGenerator: grid spacing must be positive, got " + std::to_string(grid.delta));
  if (!(L0 > 0) || !std::isfinite(L0))
    throw InputError("StaticScreenGenerator: outer scale L0 must be positive and finite, got " + std::to_string(L0));
  if (oversampling < 1)
    throw InputError("StaticScreenGenerator: oversampling must be >= 1, got " + std::to_string(oversampling));

  const VonKarman unit(1.0, L0);  // r0 = 1 m; scaled by r0^(-5/6) per call
  const int n = n_;
  const int nh = n / 2;  // largest |k| of the index range
  const int64_t q2 = int64_t(oversampling) * oversampling;
  df_ = 1.0 / (n * grid.delta);
  const double df2 = df_ / oversampling;
  nq_ = nh;

  // Grid 1: zero inside the boundary |f| < b = nh·df/q (which also removes f = 0).
  half_ = n / 2 + 1;
  weights_ = LargeBuffer(sizeof(double) * (size_t(n) * n + 2 * size_t(n) * half_));
  double* high = weights_.as<double>();
  double* half_weights = high + size_t(n) * n;
  std::memset(high, 0, weights_.bytes());
  auto freq_index = [n](int p) { return p < (n + 1) / 2 ? p : p - n; };
  for (int py = 0; py < n; ++py)
    for (int px = 0; px < n; ++px) {
      const int64_t kx = freq_index(px), ky = freq_index(py);
      const int64_t k2 = kx * kx + ky * ky;
      if (q2 * k2 < int64_t(nh) * nh) continue;
      high[size_t(py) * n + px] = std::sqrt(unit.psd(df_ * std::sqrt(double(k2))) * df_ * df_);
    }

  // Grid 2: the quadrant of |f| < b without f = 0, each weighted for its sign images.
  for (int ky = 0; ky < nh; ++ky)
    for (int kx = 0; kx < nh; ++kx) {
      const int64_t k2 = int64_t(kx) * kx + int64_t(ky) * ky;
      if (k2 == 0 || k2 >= int64_t(nh) * nh) continue;
      const int mult = (kx > 0 ? 2 : 1) * (ky > 0 ? 2 : 1);
      low_.push_back({kx, ky, std::sqrt(mult * unit.psd(df2 * std::sqrt(double(k2))) * df2 * df2)});
    }

  // Grid 1 as a Hermitian half spectrum (columns px <= n/2): the weights of the real and the
  // imaginary normal of each entry. Entry (py, px) stands for the pair {k, -k}; in the columns
  // that are their own mirror (px = 0, and px = n/2 for even n) the pair is (py, px) with
  // (n-py, px): the entry with py < n-py is drawn, its mirror set to the conjugate, and an entry
  // that is its own mirror is real.
  for (int py = 0; py < n; ++py)
    for (int px = 0; px < half_; ++px) {
      const double a = high[size_t(py) * n + px];
      const size_t i = size_t(py) * half_ + px;
      const bool column_self = (n - px) % n == px;
      const int my = (n - py) % n;
      if (!column_self || py < my) {
        half_weights[2 * i] = half_weights[2 * i + 1] = a * M_SQRT1_2;
      } else if (py == my) {
        half_weights[2 * i] = a;
      } else {
        mirrored_.push_back(int(i));
        mirrored_.push_back(int(size_t(my) * half_ + px));
      }
    }

  // Grid 2: E = [cos(2π f_q x_j) | sin(2π f_q x_j)], f_q = q·df₂, factorised as X·Y by a
  // column-pivoted QR, E Π = Q R, truncated at the first r with |R_rr| <= 2^-48 |R_00| (16 ulps:
  // above the QR's own rounding floor of ~2-3 ulps, below which R is noise). Column
  // pivoting makes every entry of the discarded rows at most |R_rr| in size, so the discarded
  // part is at the rounding level of E's entries (|E| <= 1); rank_residual_ records it.
  {
    LargeBuffer e_storage(sizeof(double) * size_t(n) * 2 * nq_);
    Eigen::Map<Eigen::MatrixXd> E(e_storage.as<double>(), n, 2 * nq_);
    for (int j = 0; j < n; ++j)
      for (int q = 0; q < nq_; ++q) {
        const double arg = 2.0 * M_PI * q * df2 * grid.coord(j);
        E(j, q) = std::cos(arg);
        E(j, nq_ + q) = std::sin(arg);
      }
    LargeBuffer qr_storage(e_storage.bytes());  // the QR works in place on a copy of E
    Eigen::Map<Eigen::MatrixXd> QR(qr_storage.as<double>(), n, 2 * nq_);
    QR = E;
    Eigen::ColPivHouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(QR);
    const auto& R = qr.matrixR();  // upper triangle (the rest holds the reflectors)
    const int kmax = int(std::min(R.rows(), R.cols()));
    rank_ = kmax;
    for (int r = 1; r < kmax; ++r)
      if (std::abs(R(r, r)) <= 0x1p-48 * std::abs(R(0, 0))) {
        rank_ = r;
        break;
      }
    x_d_ = qr.householderQ() * Eigen::MatrixXd::Identity(n, rank_);
    const Eigen::MatrixXd r_top = R.topRows(rank_).triangularView<Eigen::Upper>();
    y_d_ = r_top * qr.colsPermutation().transpose();
    rank_residual_ = (E - x_d_ * y_d_).cwiseAbs().maxCoeff();
    x_f_ = x_d_.cast<float>();
    y_f_ = y_d_.cast<float>();
  }

  // Backward FFTs, planned once with FFTW_ESTIMATE (deterministic) on scratch of the alignment
  // that every execution uses (64 bytes: LargeBuffer): in-place complex n×n for
  // pairs, out-of-place complex-to-real for single screens.
  std::lock_guard<std::mutex> lock(fftw_planner_mutex());
  const size_t nn = size_t(n) * n, nh_c = size_t(n) * half_;
  LargeBuffer scratch(sizeof(double) * (2 * nn + 2 * nh_c + nn));
  double* c = scratch.as<double>();
  const unsigned flags = measure_fft_plans ? FFTW_MEASURE : FFTW_ESTIMATE;
  plan_d_ = fftw_plan_dft_2d(n, n, reinterpret_cast<fftw_complex*>(c), reinterpret_cast<fftw_complex*>(c),
                             FFTW_BACKWARD, flags);
  plan_f_ = fftwf_plan_dft_2d(n, n, reinterpret_cast<fftwf_complex*>(c), reinterpret_cast<fftwf_complex*>(c),
                              FFTW_BACKWARD, flags);
  plan_c2r_d_ = fftw_plan_dft_c2r_2d(n, n, reinterpret_cast<fftw_complex*>(c), c + 2 * nh_c,
                                     flags | FFTW_DESTROY_INPUT);
  plan_c2r_f_ = fftwf_plan_dft_c2r_2d(n, n, reinterpret_cast<fftwf_complex*>(c),
                                      reinterpret_cast<float*>(c) + 2 * nh_c, flags | FFTW_DESTROY_INPUT);
  if (!plan_d_ || !plan_f_ || !plan_c2r_d_ || !plan_c2r_f_)
    throw Error("StaticScreenGenerator: FFTW planning failed for n = " + std::to_string(n));
}

StaticScreenGenerator::~StaticScreenGenerator() {
  std::lock_guard<std::mutex> lock(fftw_planner_mutex());
  if (plan_d_) fftw_destroy_plan(static_cast<fftw_plan>(plan_d_));
  if (plan_f_) fftwf_destroy_plan(static_cast<fftwf_plan>(plan_f_));
  if (plan_c2r_d_) fftw_destroy_plan(static_cast<fftw_plan>(plan_c2r_d_));
  if (plan_c2r_f_) fftwf_destroy_plan(static_cast<fftwf_plan>(plan_c2r_f_));
}

template <>
const Eigen::MatrixXd& StaticScreenGenerator::low_x<double>() const {
  return x_d_;
}
template <>
const Eigen::MatrixXf& StaticScreenGenerator::low_x<float>() const {
  return x_f_;
}
template <>
const Eigen::MatrixXd& StaticScreenGenerator::low_y<double>() const {
  return y_d_;
}
template <>
const Eigen::MatrixXf& StaticScreenGenerator::low_y<float>() const {
  return y_f_;
}

namespace {
void execute_fft(void* plan, double* data) {
  auto* c = reinterpret_cast<fftw_complex*>(data);
  fftw_execute_dft(static_cast<fftw_plan>(plan), c, c);
}
void execute_fft(void* plan, float* data) {
  auto* c = reinterpret_cast<fftwf_complex*>(data);
  fftwf_execute_dft(static_cast<fftwf_plan>(plan), c, c);
}

void execute_c2r(void* plan, double* in, double* out) {
  fftw_execute_dft_c2r(static_cast<fftw_plan>(plan), reinterpret_cast<fftw_complex*>(in), out);
}
void execute_c2r(void* plan, float* in, float* out) {
  fftwf_execute_dft_c2r(static_cast<fftwf_plan>(plan), reinterpret_cast<fftwf_complex*>(in), out);
}

// Per-thread scratch that only grows: generate() is const and may run on many threads at once,
// and fresh large allocations per call would be returned to the OS and page-faulted back in.
// One LargeBuffer per thread and precision, carved into 64-byte aligned arrays per call.
class Scratch {
 public:
  // Makes room for `total` bytes (the sum of the rounded-up takes that follow) and restarts.
  void reserve(std::size_t total) {
    if (buffer_.bytes() < total) buffer_ = LargeBuffer(total);
    used_ = 0;
  }
  template <class Real>
  Real* take(std::size_t count) {
    Real* p = reinterpret_cast<Real*>(buffer_.as<char>() + used_);
    used_ += rounded(count * sizeof(Real));
    return p;
  }
  static std::size_t rounded(std::size_t bytes) { return (bytes + 63) / 64 * 64; }

 private:
  LargeBuffer buffer_;
  std::size_t used_ = 0;
};
template <class Real>
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

// C (+)= A·B split along the inner dimension into panels small enough that Eigen packs its
// blocks on the stack (EIGEN_STACK_ALLOCATION_LIMIT, 128 KiB). Larger blocks are heap-allocated on
// every call and, with glibc's default trim threshold, page-faulted in anew each time: that
// made a 240³ DGEMM 4-5x slower here.
template <class DstT, class LhsT, class RhsT>
void gemm_paneled(DstT&& C, const LhsT& A, const RhsT& B, bool accumulate) {
  using Real = typename std::decay_t<DstT>::Scalar;
  const Eigen::Index k = A.cols();
  const Eigen::Index big = std::max<Eigen::Index>(std::max(A.rows(), B.cols()), 1);
  const Eigen::Index panel = std::max<Eigen::Index>(8, (120 * 1024 / Eigen::Index(sizeof(Real)) / big) / 8 * 8);
  for (Eigen::Index k0 = 0; k0 < k; k0 += panel) {
    const Eigen::Index kp = std::min(panel, k - k0);
    if (k0 == 0 && !accumulate)
      C.noalias() = A.middleCols(k0, kp) * B.middleRows(k0, kp);
    else
      C.noalias() += A.middleCols(k0, kp) * B.middleRows(k0, kp);
  }
}
}  // namespace

template <class Real>
void StaticScreenGenerator::generate_impl(Rng& rng, double r0, Real* out_a, Real* out_b) const {
  if (!(r0 > 0) || !std::isfinite(r0))
    throw InputError("StaticScreenGenerator::generate: r0 must be positive and finite, got " + std::to_string(r0));
  if (!out_a) throw InputError("StaticScreenGenerator::generate: null output");
  const double scale = std::pow(r0, -5.0 / 6.0);
  const int n = n_;
  const size_t nn = size_t(n) * n, nh = size_t(n) * half_;
  constexpr bool kDouble = std::is_same_v<Real, double>;

  if (!out_b) {
    // One screen: Hermitian half spectrum, complex-to-real FFT.
    Scratch& sc = scratch<Real>();
    sc.reserve(Scratch::rounded(2 * nh * sizeof(Real)) + Scratch::rounded(nn * sizeof(Real)));
    Real* spec = sc.take<Real>(2 * nh);
    Real* real = sc.take<Real>(nn);
    fill_standard_normal(rng, spec, 2 * nh);
    const double* hw = half_weights();
    for (size_t i = 0; i < 2 * nh; ++i) spec[i] *= Real(hw[i] * scale);
    for (size_t k = 0; k < mirrored_.size(); k += 2) {
      const size_t dst = 2 * size_t(mirrored_[k]), src = 2 * size_t(mirrored_[k + 1]);
      spec[dst] = spec[src];
      spec[dst + 1] = -spec[src + 1];
    }
    execute_c2r(kDouble ? plan_c2r_d_ : plan_c2r_f_, spec, real);
    std::memcpy(out_a, real, nn * sizeof(Real));
  } else {
    // Two screens: complex white noise weighted by a_k, one inverse FFT; Re -> a, Im -> b.
    Scratch& sc = scratch<Real>();
    sc.reserve(Scratch::rounded(2 * nn * sizeof(Real)));
    Real* spec = sc.take<Real>(2 * nn);
    fill_standard_normal(rng, spec, 2 * nn);
    for (size_t p = 0; p < nn; ++p) {
      const Real w = Real(high()[p] * scale);
      spec[2 * p] *= w;
      spec[2 * p + 1] *= w;
    }
    execute_fft(kDouble ? plan_d_ : plan_f_, spec);
    for (size_t p = 0; p < nn; ++p) out_a[p] = spec[2 * p];
    for (size_t p = 0; p < nn; ++p) out_b[p] = spec[2 * p + 1];
  }
  add_low_frequencies(rng, scale, out_a);
  if (out_b) add_low_frequencies(rng, scale, out_b);
}

template <class Real>
void StaticScreenGenerator::add_low_frequencies(Rng& rng, double scale, Real* out) const {
  // S += E·M·Eᵀ = X·(Y·M·Yᵀ)·Xᵀ.
  using Mat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>;
  using MatMap = Eigen::Map<Mat, Eigen::Aligned64>;
  using RowMap = Eigen::Map<Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
  const int n = n_, m2 = 2 * nq_, r = rank_;
  const size_t nz = 4 * low_.size();
  Scratch& sc = scratch<Real>();
  sc.reserve(Scratch::rounded(nz * sizeof(Real)) + Scratch::rounded(size_t(m2) * m2 * sizeof(Real)) +
             Scratch::rounded(size_t(r) * m2 * sizeof(Real)) + Scratch::rounded(size_t(r) * r * sizeof(Real)) +
             Scratch::rounded(size_t(n) * r * sizeof(Real)));
  Real* z = sc.take<Real>(nz);
  MatMap M(sc.take<Real>(size_t(m2) * m2), m2, m2);
  MatMap T1(sc.take<Real>(size_t(r) * m2), r, m2);
  MatMap P(sc.take<Real>(size_t(r) * r), r, r);
  MatMap T2(sc.take<Real>(size_t(n) * r), n, r);
  fill_standard_normal(rng, z, nz);
  M.setZero();
  for (size_t i = 0; i < low_.size(); ++i) {
    const LowMode& m = low_[i];
    const Real w = Real(m.weight * scale);
    M(m.ky, m.kx) = w * z[4 * i];                  // cos y · cos x
    M(m.ky, nq_ + m.kx) = w * z[4 * i + 1];        // cos y · sin x
    M(nq_ + m.ky, m.kx) = w * z[4 * i + 2];        // sin y · cos x
    M(nq_ + m.ky, nq_ + m.kx) = w * z[4 * i + 3];  // sin y · sin x
  }
  const auto& X = low_x<Real>();
  const auto& Y = low_y<Real>();
  gemm_paneled(T1, Y, M, false);
  gemm_paneled(P, T1, Y.transpose(), false);
  gemm_paneled(T2, X, P, false);
  RowMap S(out, n, n);
  gemm_paneled(S, T2, X.transpose(), true);
}

void StaticScreenGenerator::generate(Rng& rng, double r0, double* out) const { generate_impl<double>(rng, r0, out, nullptr); }
void StaticScreenGenerator::generate(Rng& rng, double r0, float* out) const { generate_impl<float>(rng, r0, out, nullptr); }
void StaticScreenGenerator::generate_pair(Rng& rng, double r0, double* a, double* b) const {
  if (!b) throw InputError("StaticScreenGenerator::generate_pair: null second output");
  generate_impl<double>(rng, r0, a, b);
}
void StaticScreenGenerator::generate_pair(Rng& rng, double r0, float* a, float* b) const {
  if (!b) throw InputError("StaticScreenGenerator::generate_pair: null second output");
  generate_impl<float>(rng, r0, a, b);
}

double StaticScreenGenerator::expected_variance(double r0) const {
  double v = 0;
  for_each_component(r0, [&](double, double, double p) { v += p; });
  return v;
}

double StaticScreenGenerator::expected_structure_function(double dx, double dy, double r0) const {
  double d = 0;
  for_each_component(r0, [&](double fx, double fy, double p) { d += 2.0 * p * (1.0 - std::cos(2.0 * M_PI * (fx * dx + fy * dy))); });
  return d;
}

}  // namespace sapps
