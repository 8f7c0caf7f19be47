#include "deploy/policy.hpp"

#include <cpuid.h>
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/float16.hpp"

namespace sapps {

namespace {

constexpr int kPanel = 64;  // outputs per panel: eight ymm accumulators

// y[0 .. 8V) = b + W·x for one panel of 8V outputs (w: in rows of 8V weights). The accumulators are
// named, not an array: GCC 12 spills an array of __m256 to the stack on every iteration. Load turns
// eight stored weights into eight floats: a plain load (float32) or F16C's conversion (float16).
#define SAPPS_PANEL_BODY(LOAD)                                                                                   \
  const __m256 zero = _mm256_setzero_ps();                                                                       \
  __m256 a0 = _mm256_loadu_ps(b), a1 = zero, a2 = zero, a3 = zero, a4 = zero, a5 = zero, a6 = zero, a7 = zero;   \
  if constexpr (V > 1) a1 = _mm256_loadu_ps(b + 8);                                                              \
  if constexpr (V > 2) a2 = _mm256_loadu_ps(b + 16);                                                             \
  if constexpr (V > 3) a3 = _mm256_loadu_ps(b + 24);                                                             \
  if constexpr (V > 4) a4 = _mm256_loadu_ps(b + 32);                                                             \
  if constexpr (V > 5) a5 = _mm256_loadu_ps(b + 40);                                                             \
  if constexpr (V > 6) a6 = _mm256_loadu_ps(b + 48);                                                             \
  if constexpr (V > 7) a7 = _mm256_loadu_ps(b + 56);                                                             \
  for (int i = 0; i < in; ++i, w += 8 * V) {                                                                     \
    const __m256 xi = _mm256_broadcast_ss(x + i);                                                                \
    a0 = _mm256_fmadd_ps(xi, LOAD(w), a0);                                                                       \
    if constexpr (V > 1) a1 = _mm256_fmadd_ps(xi, LOAD(w + 8), a1);                                              \
    if constexpr (V > 2) a2 = _mm256_fmadd_ps(xi, LOAD(w + 16), a2);                                             \
    if constexpr (V > 3) a3 = _mm256_fmadd_ps(xi, LOAD(w + 24), a3);                                             \
    if constexpr (V > 4) a4 = _mm256_fmadd_ps(xi, LOAD(w + 32), a4);                                             \
    if constexpr (V > 5) a5 = _mm256_fmadd_ps(xi, LOAD(w + 40), a5);                                             \
    if constexpr (V > 6) a6 = _mm256_fmadd_ps(xi, LOAD(w + 48), a6);                                             \
    if constexpr (V > 7) a7 = _mm256_fmadd_ps(xi, LOAD(w + 56), a7);                                             \
  }                                                                                                              \
  _mm256_storeu_ps(y, a0);                                                                                       \
  if constexpr (V > 1) _mm256_storeu_ps(y + 8, a1);                                                              \
  if constexpr (V > 2) _mm256_storeu_ps(y + 16, a2);                                                             \
  if constexpr (V > 3) _mm256_storeu_ps(y + 24, a3);                                                             \
  if constexpr (V > 4) _mm256_storeu_ps(y + 32, a4);                                                             \
  if constexpr (V > 5) _mm256_storeu_ps(y + 40, a5);                                                             \
  if constexpr (V > 6) _mm256_storeu_ps(y + 48, a6);                                                             \
  if constexpr (V > 7) _mm256_storeu_ps(y + 56, a7);

#define SAPPS_LOAD_F32(p) _mm256_load_ps(p)
#define SAPPS_LOAD_F16(p) _mm256_cvtph_ps(_mm_load_si128(reinterpret_cast<const __m128i*>(p)))

template <int V>
void panel_matvec(const float* w, const float* x, int in, const float* b, float* y) {
  SAPPS_PANEL_BODY(SAPPS_LOAD_F32)
}

// float16 weights: the same sums of the same float32 values (a binary16 converts exactly), so the
// results equal the float32 kernel's on the rounded weights bit for bit. F16C only here: the loader
// checks the CPU before it packs a layer this way.
template <int V>
__attribute__((target("avx2,fma,f16c"))) void panel_matvec_f16(const uint16_t* w, const float* x, int in, const float* b,
                                                               float* y) {
  SAPPS_PANEL_BODY(SAPPS_LOAD_F16)
}

#undef SAPPS_LOAD_F16
#undef SAPPS_LOAD_F32
#undef SAPPS_PANEL_BODY

using PanelKernel = void (*)(const float*, const float*, int, const float*, float*);
constexpr PanelKernel kKernels[9] = {nullptr,           panel_matvec<1>, panel_matvec<2>, panel_matvec<3>, panel_matvec<4>,
                                     panel_matvec<5>, panel_matvec<6>, panel_matvec<7>, panel_matvec<8>};
using PanelKernelF16 = void (*)(const uint16_t*, const float*, int, const float*, float*);
constexpr PanelKernelF16 kKernelsF16[9] = {nullptr,
                                           panel_matvec_f16<1>,
                                           panel_matvec_f16<2>,
                                           panel_matvec_f16<3>,
                                           panel_matvec_f16<4>,
                                           panel_matvec_f16<5>,
                                           panel_matvec_f16<6>,
                                           panel_matvec_f16<7>,
                                           panel_matvec_f16<8>};

// CPUID leaf 1, ECX bit 29 (clang 14's __builtin_cpu_supports has no "f16c").
bool cpu_has_f16c() {
  static const bool has = [] {
    unsigned a = 0, b = 0, c = 0, d = 0;
    return __get_cpuid(1, &a, &b, &c, &d) && (c & (1u << 29)) != 0;
  }();
  return has;
}

AlignedVector<float> aligned(const std::vector<float>& v) { return AlignedVector<float>(v.begin(), v.end()); }

}  // namespace

Policy::Layer Policy::pack(const DenseLayer& l) {
  Layer p;
  p.in = l.in;
  p.out = l.out;
  p.padded = (l.out + 7) / 8 * 8;
  p.activation = l.activation;
  p.bias.assign(size_t(p.padded), 0.0f);
  std::copy(l.bias.begin(), l.bias.end(), p.bias.begin());
  // A float16 layer keeps its binary16 weights where the CPU converts them (F16C); elsewhere it runs
  // their float32 values, which gives the same actions.
  const bool halves = l.weight_format == WeightFormat::f16 && cpu_has_f16c();
  (halves ? p.halves.assign(size_t(p.padded) * size_t(p.in), 0) : p.panels.assign(size_t(p.padded) * size_t(p.in), 0.0f));
  size_t at = 0;
  for (int start = 0; start < p.padded; start += kPanel) {
    const int width = std::min(kPanel, p.padded - start);
    for (int i = 0; i < p.in; ++i)
      for (int o = 0; o < width; ++o, ++at) {
        if (start + o >= l.out) continue;
        const float w = l.weight[size_t(start + o) * size_t(l.in) + size_t(i)];
        if (halves) {
          p.halves[at] = float16_bits(double(w));
        } else {
          p.panels[at] = w;
        }
      }
  }
  return p;
}

void Policy::partial(const Layer& l, int from, int to, const float* x, const float* init, float* y) {
  // Within a panel the weights of inputs [from, to) are contiguous rows of `width`.
  if (!l.halves.empty()) {
    const uint16_t* w = l.halves.data();
    for (int start = 0; start < l.padded; start += kPanel) {
      const int width = std::min(kPanel, l.padded - start);
      kKernelsF16[width / 8](w + size_t(from) * size_t(width), x + from, to - from, init + start, y + start);
      w += size_t(width) * size_t(l.in);
    }
    return;
  }
  const float* w = l.panels.data();
  for (int start = 0; start < l.padded; start += kPanel) {
    const int width = std::min(kPanel, l.padded - start);
    kKernels[width / 8](w + size_t(from) * size_t(width), x + from, to - from, init + start, y + start);
    w += size_t(width) * size_t(l.in);
  }
}

void Policy::activate(const Layer& l, float* y) {
  if (l.activation == Activation::relu) {
    for (int o = 0; o < l.out; ++o) y[o] = std::max(y[o], 0.0f);
  } else if (l.activation == Activation::tanh) {
    for (int o = 0; o < l.out; ++o) y[o] = std::tanh(y[o]);
  }
}

void Policy::forward(const Layer& l, const float* x, float* y) {
  partial(l, 0, l.in, x, l.bias.data(), y);
  activate(l, y);
}

void Policy::run(const std::vector<Layer>& layers, const float* x, float* y, size_t first) {
  // Alternate between the two scratch buffers; the last layer writes y. With first = 1, x is layer
  // 0's output in ping_.
  const float* in = x;
  for (size_t k = first; k < layers.size(); ++k) {
    float* out = k + 1 == layers.size() ? y : (k % 2 == 0 ? ping_.data() : pong_.data());
    forward(layers[k], in, out);
    in = out;
  }
}

Policy::Policy(const PolicyModel& m)
    : kind_(m.kind), obs_dim_(m.obs_dim), action_dim_(m.action_dim), stack_(m.stack), max_action_(m.max_action),
      mean_offset_(m.mean_offset) {
  validate_policy(m, "Policy");
  obs_offset_ = aligned(m.obs_offset);
  obs_scale_ = aligned(m.obs_scale);
  low_ = aligned(m.action_low);
  high_ = aligned(m.action_high);
  size_t widest = 0;
  for (const DenseLayer& l : m.layers) {
    widest = std::max(widest, size_t((l.out + 7) / 8 * 8));
    switch (l.group) {
      case LayerGroup::trunk: trunk_.push_back(pack(l)); break;
      case LayerGroup::obs_head: obs_head_.push_back(pack(l)); break;
      case LayerGroup::act_head: act_head_.push_back(pack(l)); break;
      case LayerGroup::combiner: combiner_.push_back(pack(l)); break;
      case LayerGroup::mean: mean_layer_ = pack(l); break;
      case LayerGroup::k_net: k_net_.push_back(pack(l)); break;
      case LayerGroup::k_out: k_out_.push_back(pack(l)); break;
    }
    if (l.group == LayerGroup::combiner) comb_w_.push_back(aligned(l.weight));
  }
  const int state = kind_ == PolicyKind::ao ? stack_ * (obs_dim_ + action_dim_) : obs_dim_;
  state_.assign(size_t(state), 0.0f);
  last_action_.assign(size_t(action_dim_), 0.0f);
  ping_.assign(widest, 0.0f);
  pong_.assign(widest, 0.0f);
  head_.assign(widest, 0.0f);
  features_.assign(widest, 0.0f);
  // ao: the heads' outputs side by side (each layer writes its padded width, hence the room).
  joined_.assign(2 * widest, 0.0f);
  mean_.assign(size_t(mean_layer_.padded), 0.0f);
  if (kind_ == PolicyKind::ao) {
    obs_partial_.assign(size_t(obs_head_.front().padded), 0.0f);
    comb_partial_.assign(size_t(combiner_.front().padded), 0.0f);
  }
  lipsnet_ = m.lipsnet, lipsnet_eps_ = m.lipsnet_eps, lipsnet_k_ = m.lipsnet_k;
  if (lipsnet_ != LipsNetKind::none) {
    size_t f = 0;
    for (const Layer& l : combiner_) {
      comb_y_.emplace_back(size_t(l.padded), 0.0f);
      f = std::max(f, size_t(l.out));
    }
    // G = W1·W1ᵀ (F1 × F1): ‖J‖_F² = Σ (P·G) ⊙ P with P = D_n W_n ... W_2 D_1 (what rl/networks.cpp computes).
    const Layer& first = combiner_.front();
    const float* w1 = comb_w_.front().data();
    gram_.assign(size_t(first.out) * first.out, 0.0f);
    for (int a = 0; a < first.out; ++a)
      for (int b = 0; b < first.out; ++b) {
        float sum = 0;
        for (int k = 0; k < first.in; ++k) sum += w1[size_t(a) * first.in + k] * w1[size_t(b) * first.in + k];
        gram_[size_t(a) * first.out + b] = sum;
      }
    p_.assign(f * f, 0.0f);
    p2_.assign(f * f, 0.0f);
    q_.assign(f, 0.0f);  // one row of P·G at a time
  }
}

float Policy::combiner_jacobian_norm() {
  const int n = int(combiner_.size());
  // P = D_n W_n (rows of W_n where layer n's output is positive), F_n × F_{n-1}; for n = 1, P = D_1.
  int rows = combiner_.back().out, cols;
  const auto mask = [&](int layer, int i) { return comb_y_[size_t(layer)][size_t(i)] > 0.0f; };
  if (n == 1) {
    cols = rows;
    std::fill(p_.begin(), p_.begin() + size_t(rows) * cols, 0.0f);
    for (int i = 0; i < rows; ++i) p_[size_t(i) * cols + i] = mask(0, i) ? 1.0f : 0.0f;
  } else {
    cols = combiner_.back().in;
    const float* w = comb_w_.back().data();
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) p_[size_t(i) * cols + j] = mask(n - 1, i) ? w[size_t(i) * cols + j] : 0.0f;
    // P ← (P·D_k)·W_k for k = n−1 .. 2, in axpy form (a row of W_k per nonzero P entry).
    for (int k = n - 2; k >= 1; --k) {
      const int next = combiner_[size_t(k)].in;
      const float* wk = comb_w_[size_t(k)].data();
      for (int i = 0; i < rows; ++i) {
        float* out = p2_.data() + size_t(i) * next;
        std::fill(out, out + next, 0.0f);
        for (int j = 0; j < cols; ++j) {
          const float pij = p_[size_t(i) * cols + j];
          if (pij == 0.0f || !mask(k, j)) continue;
          const float* wrow = wk + size_t(j) * next;
          for (int c = 0; c < next; ++c) out[c] += pij * wrow[c];
        }
      }
      std::swap(p_, p2_);
      cols = next;
    }
    for (int i = 0; i < rows; ++i)  // ·D_1
      for (int j = 0; j < cols; ++j)
        if (!mask(0, j)) p_[size_t(i) * cols + j] = 0.0f;
  }
  // ‖J‖² = Σ_ij (P·G)_ij P_ij.
  double sq = 0;
  for (int i = 0; i < rows; ++i) {
    float* qi = q_.data();
    std::fill(qi, qi + cols, 0.0f);
    for (int j = 0; j < cols; ++j) {
      const float pij = p_[size_t(i) * cols + j];
      if (pij == 0.0f) continue;
      const float* g = gram_.data() + size_t(j) * cols;
      for (int c = 0; c < cols; ++c) qi[c] += pij * g[c];
    }
    for (int c = 0; c < cols; ++c) sq += double(qi[c]) * double(p_[size_t(i) * cols + c]);
  }
  return float(std::sqrt(std::max(sq, 1e-30)));
}

void Policy::reset() { fresh_ = true, prepared_ = false; }

size_t Policy::weight_bytes() const {
  size_t bytes = 0;
  const auto add = [&](const Layer& l) { bytes += l.panels.size() * sizeof(float) + l.halves.size() * sizeof(uint16_t); };
  for (const auto* group : {&trunk_, &obs_head_, &act_head_, &combiner_, &k_net_, &k_out_})
    for (const Layer& l : *group) add(l);
  add(mean_layer_);
  return bytes;
}

void Policy::prepare() {
  if (prepared_) return;
  prepared_ = true;
  if (kind_ == PolicyKind::mlp) return;
  const int O = obs_dim_, A = action_dim_;
  float* obs_frames = state_.data();
  float* act_frames = obs_frames + size_t(stack_) * O;
  if (fresh_) {
    std::fill(state_.begin(), state_.end(), 0.0f);
  } else {
    // Oldest frame out, the applied action of the last act() in (FrameStack's order: oldest first).
    std::memmove(obs_frames, obs_frames + O, sizeof(float) * size_t(stack_ - 1) * O);
    std::memmove(act_frames, act_frames + A, sizeof(float) * size_t(stack_ - 1) * A);
    std::copy(last_action_.begin(), last_action_.end(), act_frames + size_t(stack_ - 1) * A);
  }
  fresh_ = false;
  // The obs head's first layer over the older frames; the newest frame's columns are added by act().
  const Layer& first = obs_head_.front();
  partial(first, 0, (stack_ - 1) * O, obs_frames, first.bias.data(), obs_partial_.data());
  // The whole action head (it reads only applied actions) and its columns of the combiner's first layer.
  const int obs_out = obs_head_.back().out, act_out = act_head_.back().out;
  run(act_head_, act_frames, head_.data());
  std::copy(head_.data(), head_.data() + act_out, joined_.data() + obs_out);
  const Layer& c0 = combiner_.front();
  partial(c0, obs_out, obs_out + act_out, joined_.data(), c0.bias.data(), comb_partial_.data());
}

void Policy::act(const double* obs, double* action) {
  prepare();
  prepared_ = false;
  const int O = obs_dim_, A = action_dim_;
  float* s = state_.data();
  float* newest = kind_ == PolicyKind::mlp ? s : s + size_t(stack_ - 1) * O;
  for (int k = 0; k < O; ++k) newest[k] = float((obs[k] - double(obs_offset_[k])) * double(obs_scale_[k]));

  if (kind_ == PolicyKind::mlp) {
    run(trunk_, s, features_.data());
  } else {
    // The newest frame's columns on top of prepare()'s sum, then the rest of the obs head.
    const Layer& first = obs_head_.front();
    float* y0 = obs_head_.size() == 1 ? head_.data() : ping_.data();
    partial(first, (stack_ - 1) * O, stack_ * O, s, obs_partial_.data(), y0);
    activate(first, y0);
    run(obs_head_, y0, head_.data(), 1);
    // The combiner reads the obs head's outputs followed by the action head's (already in joined_).
    const int obs_out = obs_head_.back().out;
    std::copy(head_.data(), head_.data() + obs_out, joined_.data());
    const Layer& c0 = combiner_.front();
    if (lipsnet_ == LipsNetKind::none) {
      float* c = combiner_.size() == 1 ? features_.data() : ping_.data();
      partial(c0, 0, obs_out, joined_.data(), comb_partial_.data(), c);
      activate(c0, c);
      run(combiner_, c, features_.data(), 1);
    } else {
      // Every combiner layer's output is kept: its signs are the Jacobian's masks.
      partial(c0, 0, obs_out, joined_.data(), comb_partial_.data(), comb_y_[0].data());
      activate(c0, comb_y_[0].data());
      for (size_t k = 1; k < combiner_.size(); ++k) forward(combiner_[k], comb_y_[k - 1].data(), comb_y_[k].data());
      float k = lipsnet_k_;
      if (lipsnet_ == LipsNetKind::local) {
        run(k_net_, joined_.data(), head_.data());
        forward(k_out_.front(), head_.data(), mean_.data());  // mean_ as scratch: one value
        const float z = mean_[0];
        k = z > 20.0f ? z : std::log1p(std::exp(z));  // softplus, with torch's threshold
      }
      const float scale = k / (combiner_jacobian_norm() + lipsnet_eps_);
      const AlignedVector<float>& f = comb_y_.back();
      for (int i = 0; i < combiner_.back().out; ++i) features_[size_t(i)] = std::tanh(scale * f[size_t(i)]);
    }
  }
  const float* features = features_.data();
  forward(mean_layer_, features, mean_.data());
  // last_action: the newest action frame, which prepare() set to the last act()'s applied action.
  const float* offset = mean_offset_ == MeanOffset::last_action ? s + size_t(stack_) * O + size_t(stack_ - 1) * A : nullptr;
  for (int j = 0; j < A; ++j) {
    const float mu = (max_action_ > 0 ? max_action_ * std::tanh(mean_[j]) : mean_[j]) + (offset ? offset[j] : 0.0f);
    mean_[j] = mu;
    const float applied = std::clamp(mu, low_[j], high_[j]);
    last_action_[j] = applied;
    action[j] = double(applied);
  }
}

}  // namespace sapps
