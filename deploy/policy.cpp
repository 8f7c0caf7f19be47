#include "deploy/policy.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace sapps {

namespace {

constexpr int kPanel = 64;  // outputs per panel: eight ymm accumulators

// y[0 .. 8V) = b + W·x for one panel of 8V outputs (w: in rows of 8V weights). The accumulators are
// named, not an array: GCC 12 spills an array of __m256 to the stack on every iteration.
template <int V>
void panel_matvec(const float* w, const float* x, int in, const float* b, float* y) {
  const __m256 zero = _mm256_setzero_ps();
  __m256 a0 = _mm256_loadu_ps(b), a1 = zero, a2 = zero, a3 = zero, a4 = zero, a5 = zero, a6 = zero, a7 = zero;
  if constexpr (V > 1) a1 = _mm256_loadu_ps(b + 8);
  if constexpr (V > 2) a2 = _mm256_loadu_ps(b + 16);
  if constexpr (V > 3) a3 = _mm256_loadu_ps(b + 24);
  if constexpr (V > 4) a4 = _mm256_loadu_ps(b + 32);
  if constexpr (V > 5) a5 = _mm256_loadu_ps(b + 40);
  if constexpr (V > 6) a6 = _mm256_loadu_ps(b + 48);
  if constexpr (V > 7) a7 = _mm256_loadu_ps(b + 56);
  for (int i = 0; i < in; ++i, w += 8 * V) {
    const __m256 xi = _mm256_broadcast_ss(x + i);
    a0 = _mm256_fmadd_ps(xi, _mm256_load_ps(w), a0);
    if constexpr (V > 1) a1 = _mm256_fmadd_ps(xi, _mm256_load_ps(w + 8), a1);
    if constexpr (V > 2) a2 = _mm256_fmadd_ps(xi, _mm256_load_ps(w + 16), a2);
    if constexpr (V > 3) a3 = _mm256_fmadd_ps(xi, _mm256_load_ps(w + 24), a3);
    if constexpr (V > 4) a4 = _mm256_fmadd_ps(xi, _mm256_load_ps(w + 32), a4);
    if constexpr (V > 5) a5 = _mm256_fmadd_ps(xi, _mm256_load_ps(w + 40), a5);
    if constexpr (V > 6) a6 = _mm256_fmadd_ps(xi, _mm256_load_ps(w + 48), a6);
    if constexpr (V > 7) a7 = _mm256_fmadd_ps(xi, _mm256_load_ps(w + 56), a7);
  }
  _mm256_storeu_ps(y, a0);
  if constexpr (V > 1) _mm256_storeu_ps(y + 8, a1);
  if constexpr (V > 2) _mm256_storeu_ps(y + 16, a2);
  if constexpr (V > 3) _mm256_storeu_ps(y + 24, a3);
  if constexpr (V > 4) _mm256_storeu_ps(y + 32, a4);
  if constexpr (V > 5) _mm256_storeu_ps(y + 40, a5);
  if constexpr (V > 6) _mm256_storeu_ps(y + 48, a6);
  if constexpr (V > 7) _mm256_storeu_ps(y + 56, a7);
}

using PanelKernel = void (*)(const float*, const float*, int, const float*, float*);
constexpr PanelKernel kKernels[9] = {nullptr,           panel_matvec<1>, panel_matvec<2>, panel_matvec<3>, panel_matvec<4>,
                                     panel_matvec<5>, panel_matvec<6>, panel_matvec<7>, panel_matvec<8>};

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
  p.panels.assign(size_t(p.padded) * size_t(p.in), 0.0f);
  size_t at = 0;
  for (int start = 0; start < p.padded; start += kPanel) {
    const int width = std::min(kPanel, p.padded - start);
    for (int i = 0; i < p.in; ++i)
      for (int o = 0; o < width; ++o, ++at)
        if (start + o < l.out) p.panels[at] = l.weight[size_t(start + o) * size_t(l.in) + size_t(i)];
  }
  return p;
}

void Policy::forward(const Layer& l, const float* x, float* y) {
  const float* w = l.panels.data();
  for (int start = 0; start < l.padded; start += kPanel) {
    const int width = std::min(kPanel, l.padded - start);
    kKernels[width / 8](w, x, l.in, l.bias.data() + start, y + start);
    w += size_t(width) * size_t(l.in);
  }
  if (l.activation == Activation::relu) {
    for (int o = 0; o < l.out; ++o) y[o] = std::max(y[o], 0.0f);
  } else if (l.activation == Activation::tanh) {
    for (int o = 0; o < l.out; ++o) y[o] = std::tanh(y[o]);
  }
}

void Policy::run(const std::vector<Layer>& layers, const float* x, float* y) {
  // Alternate between the two scratch buffers; the last layer writes y.
  const float* in = x;
  for (size_t k = 0; k < layers.size(); ++k) {
    float* out = k + 1 == layers.size() ? y : (k % 2 == 0 ? ping_.data() : pong_.data());
    forward(layers[k], in, out);
    in = out;
  }
}

Policy::Policy(const PolicyModel& m)
    : kind_(m.kind), obs_dim_(m.obs_dim), action_dim_(m.action_dim), stack_(m.stack), max_action_(m.max_action) {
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
    }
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
}

void Policy::reset() { fresh_ = true; }

void Policy::act(const double* obs, double* action) {
  const int O = obs_dim_, A = action_dim_;
  float* s = state_.data();
  if (kind_ == PolicyKind::mlp) {
    for (int k = 0; k < O; ++k) s[k] = float((obs[k] - double(obs_offset_[k])) * double(obs_scale_[k]));
  } else {
    float* obs_frames = s;
    float* act_frames = s + size_t(stack_) * O;
    if (fresh_) {
      std::fill(state_.begin(), state_.end(), 0.0f);
    } else {
      // Oldest frame out, the applied action of the last act() in (FrameStack's order: oldest first).
      std::memmove(obs_frames, obs_frames + O, sizeof(float) * size_t(stack_ - 1) * O);
      std::memmove(act_frames, act_frames + A, sizeof(float) * size_t(stack_ - 1) * A);
      std::copy(last_action_.begin(), last_action_.end(), act_frames + size_t(stack_ - 1) * A);
    }
    float* newest = obs_frames + size_t(stack_ - 1) * O;
    for (int k = 0; k < O; ++k) newest[k] = float((obs[k] - double(obs_offset_[k])) * double(obs_scale_[k]));
  }
  fresh_ = false;

  if (kind_ == PolicyKind::mlp) {
    run(trunk_, s, features_.data());
  } else {
    // The combiner reads the obs head's outputs followed by the action head's.
    run(obs_head_, s, joined_.data());
    run(act_head_, s + size_t(stack_) * O, head_.data());
    std::copy(head_.data(), head_.data() + act_head_.back().out, joined_.data() + obs_head_.back().out);
    run(combiner_, joined_.data(), features_.data());
  }
  const float* features = features_.data();
  forward(mean_layer_, features, mean_.data());
  for (int j = 0; j < A; ++j) {
    const float mu = max_action_ > 0 ? max_action_ * std::tanh(mean_[j]) : mean_[j];
    mean_[j] = mu;
    const float applied = std::clamp(mu, low_[j], high_[j]);
    last_action_[j] = applied;
    action[j] = double(applied);
  }
}

}  // namespace sapps
