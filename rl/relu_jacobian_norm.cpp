#include "rl/relu_jacobian_norm.hpp"

#include <dlfcn.h>
#include <immintrin.h>

#include <algorithm>
#include <type_traits>

#include "core/error.hpp"

namespace sapps {

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// CBLAS's gemm, found at run time in the libblas.so.3 that LibTorch loads (OpenBLAS here): calls on
// ~100 × 100 blocks are too small for LibTorch's per-op dispatch, which took a fifth of the time.
using CblasSgemm = void (*)(int, int, int, int, int, int, float, const float*, int, const float*, int, float, float*, int);
using CblasDgemm = void (*)(int, int, int, int, int, int, double, const double*, int, const double*, int, double,
                            double*, int);
constexpr int kRowMajor = 101, kNoTrans = 111, kTrans = 112;  // the CBLAS enum values
template <class T>
auto cblas_gemm() {
  if constexpr (std::is_same_v<T, float>) {
    static auto* f = reinterpret_cast<CblasSgemm>(dlsym(RTLD_DEFAULT, "cblas_sgemm"));
    return f;
  } else {
    static auto* f = reinterpret_cast<CblasDgemm>(dlsym(RTLD_DEFAULT, "cblas_dgemm"));
    return f;
  }
}

// C (m × n) = op(A) · op(B), row-major buffers, on the calling thread's BLAS threads.
template <class T>
void gemm(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, const T* a, const T* b, T* c) {
  if (m == 0 || n == 0) return;
  if (k == 0) {
    std::fill(c, c + m * n, T(0));
    return;
  }
  if (auto* f = cblas_gemm<T>()) {
    f(kRowMajor, trans_a ? kTrans : kNoTrans, trans_b ? kTrans : kNoTrans, int(m), int(n), int(k), T(1), a,
      int(trans_a ? m : k), b, int(trans_b ? k : n), T(0), c, int(n));
    return;
  }
  const auto opt = torch::TensorOptions().dtype(c10::CppTypeToScalarType<T>::value);
  at::Tensor out = torch::from_blob(c, {m, n}, opt);
  const at::Tensor ta = trans_a ? torch::from_blob(const_cast<T*>(a), {k, m}, opt).t()
                                : torch::from_blob(const_cast<T*>(a), {m, k}, opt);
  const at::Tensor tb = trans_b ? torch::from_blob(const_cast<T*>(b), {n, k}, opt).t()
                                : torch::from_blob(const_cast<T*>(b), {k, n}, opt);
  at::mm_out(out, ta, tb);
}

// The active units of every layer for every sample, and where each sample's saved products lie.
struct ActiveSets {
  int layers = 0;
  int64_t batch = 0;
  std::vector<int64_t> index;       // per sample, per layer: the active units, concatenated
  std::vector<int64_t> index_at;    // [b * layers + k]: where layer k's list of sample b starts
  std::vector<int64_t> count;       // [b * layers + k]: its length
  std::vector<uint8_t> mask_bits;  // per sample, per layer: a bit per unit (the AVX2 packing's masks)
  std::vector<int64_t> bits_at;     // [b * layers + k]: where those bytes start
  std::vector<int64_t> buffer_at;   // [b]: where sample b's products start in the saved buffer
  int64_t buffer_size = 0;
  const int64_t* units(int64_t b, int k) const { return index.data() + index_at[size_t(b * layers + k)]; }
  int64_t n(int64_t b, int k) const { return count[size_t(b * layers + k)]; }
  const uint8_t* bits(int64_t b, int k) const { return mask_bits.data() + bits_at[size_t(b * layers + k)]; }
};

// Packed blocks are read and written 8 floats at a time: every buffer has this much slack at its end.
constexpr int64_t kSlack = 8;

// Per sample, the buffer holds M_k = W_k[a_k, a_k−1] (k = 2…n), the products P_k = M_k ⋯ M_2
// (k = 3…n; P_2 = M_2) and QG = P_n · G[a1, a1].
int64_t sample_floats(const ActiveSets& s, int64_t b) {
  const int L = s.layers;
  int64_t total = 0;
  for (int k = 1; k < L; ++k) total += s.n(b, k) * s.n(b, k - 1);
  for (int k = 2; k < L; ++k) total += s.n(b, k) * s.n(b, 0);
  return total + s.n(b, L - 1) * s.n(b, 0);
}

ActiveSets active_sets(const std::vector<torch::Tensor>& masks) {
  ActiveSets s;
  s.layers = int(masks.size());
  s.batch = masks[0].size(0);
  s.index_at.resize(size_t(s.batch * s.layers));
  s.count.resize(size_t(s.batch * s.layers));
  s.bits_at.resize(size_t(s.batch * s.layers));
  std::vector<torch::Tensor> m;
  for (const auto& x : masks) m.push_back((x != 0).to(torch::kUInt8).contiguous());
  for (int64_t b = 0; b < s.batch; ++b)
    for (int k = 0; k < s.layers; ++k) {
      const int64_t width = m[size_t(k)].size(1);
      const uint8_t* row = m[size_t(k)].data_ptr<uint8_t>() + b * width;
      s.index_at[size_t(b * s.layers + k)] = int64_t(s.index.size());
      s.bits_at[size_t(b * s.layers + k)] = int64_t(s.mask_bits.size());
      s.mask_bits.resize(s.mask_bits.size() + size_t((width + 7) / 8), 0);
      uint8_t* bits = s.mask_bits.data() + s.bits_at[size_t(b * s.layers + k)];
      for (int64_t j = 0; j < width; ++j)
        if (row[j]) s.index.push_back(j), bits[j / 8] = uint8_t(bits[j / 8] | (1u << (j % 8)));
      s.count[size_t(b * s.layers + k)] = int64_t(s.index.size()) - s.index_at[size_t(b * s.layers + k)];
    }
  s.buffer_at.resize(size_t(s.batch));
  for (int64_t b = 0; b < s.batch; ++b) {
    s.buffer_at[size_t(b)] = s.buffer_size;
    s.buffer_size += sample_floats(s, b);
  }
  return s;
}

// A[rows, cols] of a row-major matrix with `ld` columns, into `out` (|rows| × |cols|); `bits` marks
// the columns. float: AVX2 left-packing, 8 columns per step (may write kSlack floats past the block).
template <class T>
void gather(const T* a, int64_t ld, const int64_t* rows, int64_t nr, const int64_t* cols, int64_t nc, const uint8_t*,
            T* out) {
  for (int64_t i = 0; i < nr; ++i) {
    const T* src = a + rows[i] * ld;
    for (int64_t j = 0; j < nc; ++j) out[i * nc + j] = src[cols[j]];
  }
}

// a[rows, cols] += in (|rows| × |cols|).
template <class T>
void scatter_add(T* a, int64_t ld, const int64_t* rows, int64_t nr, const int64_t* cols, int64_t nc, const uint8_t*,
                 const T* in) {
  for (int64_t i = 0; i < nr; ++i) {
    T* dst = a + rows[i] * ld;
    for (int64_t j = 0; j < nc; ++j) dst[cols[j]] += in[i * nc + j];
  }
}

// For each 8-bit lane mask: the lanes to read so that the set ones come first (pack), for each lane
// its rank among the set lanes (expand), and an all-ones word on the set lanes (keep).
struct LaneTables {
  alignas(32) int32_t pack[256][8];
  alignas(32) int32_t expand[256][8];
  alignas(32) int32_t keep[256][8];
  LaneTables() {
    for (int m = 0; m < 256; ++m) {
      int r = 0;
      for (int lane = 0; lane < 8; ++lane) {
        pack[m][lane] = expand[m][lane] = keep[m][lane] = 0;
        if (m >> lane & 1) pack[m][r] = lane, expand[m][lane] = r++, keep[m][lane] = -1;
      }
    }
  }
};
const LaneTables kLanes;

template <>
void gather<float>(const float* a, int64_t ld, const int64_t* rows, int64_t nr, const int64_t*, int64_t nc,
                   const uint8_t* bits, float* out) {
  for (int64_t i = 0; i < nr; ++i) {
    const float* src = a + rows[i] * ld;
    float* o = out + i * nc;
    int64_t j = 0;
    for (; j + 8 <= ld; j += 8) {
      const uint8_t m = bits[j / 8];
      const __m256i perm = _mm256_load_si256(reinterpret_cast<const __m256i*>(kLanes.pack[m]));
      _mm256_storeu_ps(o, _mm256_permutevar8x32_ps(_mm256_loadu_ps(src + j), perm));
      o += __builtin_popcount(m);
    }
    for (; j < ld; ++j)
      if (bits[j / 8] >> (j % 8) & 1) *o++ = src[j];
  }
}

template <>
void scatter_add<float>(float* a, int64_t ld, const int64_t* rows, int64_t nr, const int64_t*, int64_t nc,
                        const uint8_t* bits, const float* in) {
  for (int64_t i = 0; i < nr; ++i) {
    float* dst = a + rows[i] * ld;
    const float* v = in + i * nc;
    int64_t j = 0;
    for (; j + 8 <= ld; j += 8) {
      const uint8_t m = bits[j / 8];
      if (m == 0) continue;
      const __m256i perm = _mm256_load_si256(reinterpret_cast<const __m256i*>(kLanes.expand[m]));
      const __m256 keep = _mm256_castsi256_ps(_mm256_load_si256(reinterpret_cast<const __m256i*>(kLanes.keep[m])));
      const __m256 placed = _mm256_and_ps(_mm256_permutevar8x32_ps(_mm256_loadu_ps(v), perm), keep);
      _mm256_storeu_ps(dst + j, _mm256_add_ps(_mm256_loadu_ps(dst + j), placed));
      v += __builtin_popcount(m);
    }
    for (; j < ld; ++j)
      if (bits[j / 8] >> (j % 8) & 1) dst[j] += *v++;
  }
}

// Σ a[i]·b[i] in double. float: four AVX2 chains of four doubles (one running sum was latency-bound:
// a twentieth of a LipsNet training run).
template <class T>
double dot_in_double(const T* a, const T* b, int64_t n) {
  double sum = 0;
  for (int64_t i = 0; i < n; ++i) sum += double(a[i]) * double(b[i]);
  return sum;
}

template <>
double dot_in_double<float>(const float* a, const float* b, int64_t n) {
  __m256d acc[4] = {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()};
  int64_t i = 0;
  for (; i + 16 <= n; i += 16)
    for (int c = 0; c < 4; ++c)
      acc[c] = _mm256_fmadd_pd(_mm256_cvtps_pd(_mm_loadu_ps(a + i + 4 * c)), _mm256_cvtps_pd(_mm_loadu_ps(b + i + 4 * c)),
                               acc[c]);
  alignas(32) double lanes[4];
  _mm256_store_pd(lanes, _mm256_add_pd(_mm256_add_pd(acc[0], acc[1]), _mm256_add_pd(acc[2], acc[3])));
  double sum = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
  for (; i < n; ++i) sum += double(a[i]) * double(b[i]);
  return sum;
}

// Sample b's forward: fills its buffer and returns ‖J‖_F².
template <class T>
T sample_forward(const ActiveSets& s, int64_t b, const std::vector<const T*>& w, const std::vector<int64_t>& fan_in,
                 const T* g, int64_t f1, T* buf, std::vector<T>& scratch) {
  const int L = s.layers;
  const int64_t a1 = s.n(b, 0);
  const int64_t* u1 = s.units(b, 0);
  if (L == 1) {  // J = D1 W1: Σ over the active rows of G's diagonal
    T sq = 0;
    for (int64_t i = 0; i < a1; ++i) sq += g[u1[i] * f1 + u1[i]];
    return sq;
  }
  std::vector<T*> m(static_cast<size_t>(L)), p(static_cast<size_t>(L));
  T* at = buf;
  for (int k = 1; k < L; ++k) {
    m[size_t(k)] = at;
    gather(w[size_t(k)], fan_in[size_t(k)], s.units(b, k), s.n(b, k), s.units(b, k - 1), s.n(b, k - 1), s.bits(b, k - 1),
           at);
    at += s.n(b, k) * s.n(b, k - 1);
  }
  p[1] = m[1];
  for (int k = 2; k < L; ++k) {
    p[size_t(k)] = at;
    gemm(false, false, s.n(b, k), a1, s.n(b, k - 1), m[size_t(k)], p[size_t(k - 1)], at);
    at += s.n(b, k) * a1;
  }
  const int64_t an = s.n(b, L - 1);
  T* qg = at;
  scratch.resize(size_t(a1 * a1 + kSlack));
  gather(g, f1, u1, a1, u1, a1, s.bits(b, 0), scratch.data());
  gemm(false, false, an, a1, a1, p[size_t(L - 1)], scratch.data(), qg);
  const T* q = p[size_t(L - 1)];
  return T(dot_in_double(qg, q, an * a1));
}

// Sample b's backward with upstream gradient `up`: adds to dG and dW_k (k = 2…n).
template <class T>
void sample_backward(const ActiveSets& s, int64_t b, T up, const std::vector<int64_t>& fan_in, int64_t f1,
                     const T* buf, T* dg, const std::vector<T*>& dw, std::vector<T>& u, std::vector<T>& v,
                     std::vector<T>& scratch) {
  const int L = s.layers;
  const int64_t a1 = s.n(b, 0);
  const int64_t* u1 = s.units(b, 0);
  if (L == 1) {
    for (int64_t i = 0; i < a1; ++i) dg[u1[i] * f1 + u1[i]] += up;
    return;
  }
  std::vector<const T*> m(static_cast<size_t>(L)), p(static_cast<size_t>(L));
  const T* at = buf;
  for (int k = 1; k < L; ++k) m[size_t(k)] = at, at += s.n(b, k) * s.n(b, k - 1);
  p[1] = m[1];
  for (int k = 2; k < L; ++k) p[size_t(k)] = at, at += s.n(b, k) * a1;
  const T* qg = at;
  const T* q = p[size_t(L - 1)];
  const int64_t an = s.n(b, L - 1);
  // d/dG[a1, a1] = up · QᵀQ
  scratch.resize(size_t(a1 * a1 + kSlack));
  gemm(true, false, a1, a1, an, q, q, scratch.data());
  for (int64_t i = 0; i < a1 * a1; ++i) scratch[size_t(i)] *= up;
  scatter_add(dg, f1, u1, a1, u1, a1, s.bits(b, 0), scratch.data());
  // U = d/dP_k, from k = n down: d/dM_k = U P_{k−1}ᵀ (P_1 = I), then U ← M_kᵀ U.
  u.resize(size_t(an * a1 + kSlack));
  for (int64_t i = 0; i < an * a1; ++i) u[size_t(i)] = 2 * up * qg[i];
  for (int k = L - 1; k >= 1; --k) {
    const int64_t rk = s.n(b, k), ck = s.n(b, k - 1);
    if (k == 1) {
      scatter_add(dw[1], fan_in[1], s.units(b, 1), rk, u1, a1, s.bits(b, 0), u.data());
      break;
    }
    scratch.resize(size_t(rk * ck + kSlack));
    gemm(false, true, rk, ck, a1, u.data(), p[size_t(k - 1)], scratch.data());
    scatter_add(dw[size_t(k)], fan_in[size_t(k)], s.units(b, k), rk, s.units(b, k - 1), ck, s.bits(b, k - 1),
                scratch.data());
    v.resize(size_t(ck * a1 + kSlack));
    gemm(true, false, ck, a1, rk, m[size_t(k)], u.data(), v.data());
    std::swap(u, v);
  }
}

// inputs: G, W2 … Wn, then the masks m1 … mn (no gradient).
struct JacobianSqNorm : torch::autograd::Function<JacobianSqNorm> {
  static torch::Tensor forward(AutogradContext* ctx, at::TensorList inputs, int64_t layers, bool keep) {
    const int L = int(layers);
    const torch::Tensor g = inputs[0].contiguous();
    std::vector<torch::Tensor> w{g}, masks;
    for (int k = 1; k < L; ++k) w.push_back(inputs[size_t(k)].contiguous());
    for (int k = 0; k < L; ++k) masks.push_back(inputs[size_t(L + k)]);
    const ActiveSets sets = active_sets(masks);
    torch::Tensor out = torch::empty({sets.batch}, g.options());
    torch::Tensor buffer = torch::empty({keep ? sets.buffer_size + kSlack : 0}, g.options());
    AT_DISPATCH_FLOATING_TYPES(g.scalar_type(), "relu_mlp_jacobian_sq_norm", [&] {
      std::vector<const scalar_t*> wp;
      std::vector<int64_t> fan_in;
      for (const auto& t : w) wp.push_back(t.data_ptr<scalar_t>()), fan_in.push_back(t.size(1));
      std::vector<scalar_t> scratch, one;
      scalar_t* o = out.data_ptr<scalar_t>();
      for (int64_t b = 0; b < sets.batch; ++b) {
        scalar_t* buf;
        if (keep) {
          buf = buffer.data_ptr<scalar_t>() + sets.buffer_at[size_t(b)];
        } else {
          one.resize(size_t(sample_floats(sets, b) + kSlack));
          buf = one.data();
        }
        o[b] = sample_forward(sets, b, wp, fan_in, wp[0], g.size(0), buf, scratch);
      }
    });
    if (keep) {
      ctx->save_for_backward({buffer});
      std::vector<int64_t> shapes;
      for (const auto& t : w) shapes.push_back(t.size(0)), shapes.push_back(t.size(1));
      ctx->saved_data["shapes"] = shapes;
      ctx->saved_data["masks"] = at::IValue(masks);
    }
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const torch::Tensor buffer = ctx->get_saved_variables()[0];
    const auto masks = ctx->saved_data["masks"].toTensorVector();
    const auto shapes = ctx->saved_data["shapes"].toIntVector();
    const int L = int(masks.size());
    const ActiveSets sets = active_sets(masks);
    const torch::Tensor up = grads[0].contiguous();
    std::vector<torch::Tensor> dw;
    for (int k = 0; k < L; ++k) dw.push_back(torch::zeros({shapes[size_t(2 * k)], shapes[size_t(2 * k + 1)]}, buffer.options()));
    AT_DISPATCH_FLOATING_TYPES(buffer.scalar_type(), "relu_mlp_jacobian_sq_norm_backward", [&] {
      std::vector<scalar_t*> dp;
      std::vector<int64_t> fan_in;
      for (auto& t : dw) dp.push_back(t.data_ptr<scalar_t>()), fan_in.push_back(t.size(1));
      std::vector<scalar_t> u, v, scratch;
      const scalar_t* g = up.data_ptr<scalar_t>();
      for (int64_t b = 0; b < sets.batch; ++b) {
        if (g[b] == 0) continue;  // e.g. the rows of a pass whose values only a metric reads
        sample_backward(sets, b, g[b], fan_in, dw[0].size(0), buffer.data_ptr<scalar_t>() + sets.buffer_at[size_t(b)],
                        dp[0], dp, u, v, scratch);
      }
    });
    variable_list out(dw.begin(), dw.end());
    for (int k = 0; k < L; ++k) out.emplace_back();  // the masks
    out.emplace_back();                               // `layers`
    out.emplace_back();                               // `keep`
    return out;
  }
};

}  // namespace

torch::Tensor GramCache::find(const torch::Tensor& w1) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (w1.unsafeGetTensorImpl() != weight_ || w1.data_ptr() != data_ || w1._version() != version_) return {};
  return g_;
}

void GramCache::store(const torch::Tensor& w1, const torch::Tensor& g) {
  std::lock_guard<std::mutex> lock(mutex_);
  weight_ = w1.unsafeGetTensorImpl();
  data_ = w1.data_ptr();
  version_ = w1._version();
  g_ = g.detach();
}

torch::Tensor relu_mlp_jacobian_sq_norm(const std::vector<torch::Tensor>& weights,
                                        const std::vector<torch::Tensor>& masks, GramCache* cache) {
  if (weights.empty() || weights.size() != masks.size())
    throw InputError("relu_mlp_jacobian_sq_norm: one mask per layer");
  const bool grad = torch::GradMode::is_enabled();
  torch::Tensor g;
  if (cache && !(grad && weights[0].requires_grad())) g = cache->find(weights[0]);
  if (!g.defined()) {
    const torch::Tensor g0 = torch::matmul(weights[0], weights[0].t());
    g = 0.5 * (g0 + g0.t());  // exactly symmetric: d/dQ = 2 Q G
    if (cache) cache->store(weights[0], g);
  }
  std::vector<torch::Tensor> inputs{g};
  for (size_t k = 1; k < weights.size(); ++k) inputs.push_back(weights[k]);
  bool keep = false;
  if (grad)
    for (const auto& w : weights) keep = keep || w.requires_grad();
  for (const auto& m : masks) inputs.push_back(m.detach());
  return JacobianSqNorm::apply(at::TensorList(inputs), int64_t(weights.size()), keep);
}

}  // namespace sapps
