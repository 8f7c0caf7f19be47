#pragma once
// Adam (torch.optim.Adam's defaults: β = (0.9, 0.999), ε = 1e-8, no weight decay) with the global
// gradient-norm clip of clip_grad_norm_, one fused pass per parameter tensor. Torch's C++ Adam and
// clip take about ten passes over the ~10⁶ parameters of the AO networks per gradient step.
// Parameter groups share the step count and have their own learning rate (LipsNet's K).
// Included by rl/ppo.cpp only (it needs LibTorch).
#include <torch/torch.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/thread_pool.hpp"
#include "rl/adam_kernel.hpp"

namespace sapps {

class Adam {
 public:
  struct Group {
    std::vector<torch::Tensor> params;
    double lr = 1e-3;
  };

  explicit Adam(std::vector<Group> groups) : groups_(std::move(groups)) {
    for (const Group& g : groups_)
      for (const torch::Tensor& p : g.params) {
        // The fused pass walks each tensor as one flat float array.
        TORCH_CHECK(p.is_contiguous() && p.scalar_type() == torch::kFloat32, "Adam: parameters must be contiguous float32");
        m_.push_back(torch::zeros_like(p));
        v_.push_back(torch::zeros_like(p));
      }
  }

  size_t groups() const { return groups_.size(); }
  // Parameter tensors per group: what a saved state must match, beyond the tensors' sizes.
  std::vector<int64_t> group_sizes() const {
    std::vector<int64_t> n;
    for (const Group& g : groups_) n.push_back(int64_t(g.params.size()));
    return n;
  }
  void set_lr(size_t group, double lr) { groups_.at(group).lr = lr; }

  // Gradients to zero in place (what torch 1.13's C++ zero_grad does).
  void zero_grad() {
    for (const Group& g : groups_)
      for (const torch::Tensor& p : g.params)
        if (p.grad().defined()) p.mutable_grad().zero_();
  }

  // The same step with `parts` threads of `pool` (part h of every tensor on thread h): the update is
  // elementwise, so only ‖g‖ changes, in its last bits (its partial sums are added in part order;
  // the same for the same part count).
  double step(double max_norm, ThreadPool& pool) {
    const int parts = pool.size();
    std::vector<double> partial(size_t(parts), 0.0);
    auto range = [&](const torch::Tensor& p, int h) {
      const size_t n = size_t(p.numel());
      return std::pair<size_t, size_t>{n * size_t(h) / size_t(parts), n * size_t(h + 1) / size_t(parts)};
    };
    pool.parallel_for(parts, [&](int h) {
      for (const Group& g : groups_)
        for (const torch::Tensor& p : g.params)
          if (p.grad().defined()) {
            TORCH_CHECK(p.grad().is_contiguous(), "Adam: gradients must be contiguous");
            const auto [a, b] = range(p, h);
            partial[size_t(h)] += adam_sum_of_squares(p.grad().data_ptr<float>() + a, b - a);
          }
    });
    double sum_sq = 0;
    for (double x : partial) sum_sq += x;
    const double norm = std::sqrt(sum_sq);
    AdamStep a;
    a.step = ++step_;
    a.grad_scale = max_norm > 0 ? float(std::min(1.0, max_norm / (norm + 1e-6))) : 1.0f;
    torch::NoGradGuard no_grad;
    pool.parallel_for(parts, [&](int h) {
      AdamStep ah = a;
      size_t k = 0;
      for (const Group& g : groups_) {
        ah.lr = float(g.lr);
        for (const torch::Tensor& p : g.params) {
          const size_t i = k++;
          if (!p.grad().defined()) continue;
          const auto [lo, hi] = range(p, h);
          adam_update(p.data_ptr<float>() + lo, p.grad().data_ptr<float>() + lo, m_[i].data_ptr<float>() + lo,
                      v_[i].data_ptr<float>() + lo, hi - lo, ah);
        }
      }
    });
    bump_versions();
    return norm;
  }

  // Scales the gradients by min(1, max_norm / (‖g‖ + 1e-6)) when max_norm > 0 (clip_grad_norm_),
  // then one Adam update of every parameter that has a gradient. Returns ‖g‖ before the clip.
  double step(double max_norm) {
    double sum_sq = 0;
    for (const Group& g : groups_)
      for (const torch::Tensor& p : g.params)
        if (p.grad().defined()) {
          TORCH_CHECK(p.grad().is_contiguous(), "Adam: gradients must be contiguous");
          sum_sq += adam_sum_of_squares(p.grad().data_ptr<float>(), size_t(p.numel()));
        }
    const double norm = std::sqrt(sum_sq);
    AdamStep a;
    a.step = ++step_;
    a.grad_scale = max_norm > 0 ? float(std::min(1.0, max_norm / (norm + 1e-6))) : 1.0f;
    torch::NoGradGuard no_grad;
    size_t k = 0;
    for (const Group& g : groups_) {
      a.lr = float(g.lr);
      for (const torch::Tensor& p : g.params) {
        const size_t i = k++;
        if (!p.grad().defined()) continue;
        adam_update(p.data_ptr<float>(), p.grad().data_ptr<float>(), m_[i].data_ptr<float>(), v_[i].data_ptr<float>(),
                    size_t(p.numel()), a);
      }
    }
    bump_versions();
    return norm;
  }

  void save(torch::serialize::OutputArchive& out) const {
    out.write("step", torch::tensor({step_}, torch::kInt64));
    for (size_t i = 0; i < m_.size(); ++i) {
      out.write(key('m', i), m_[i]);
      out.write(key('v', i), v_[i]);
    }
  }

  void load(torch::serialize::InputArchive& in) {
    torch::Tensor t;
    in.read("step", t);
    step_ = t.item<int64_t>();
    for (size_t i = 0; i < m_.size(); ++i) {
      torch::Tensor m, v;
      in.read(key('m', i), m);
      in.read(key('v', i), v);
      if (!m.sizes().equals(m_[i].sizes()) || !v.sizes().equals(v_[i].sizes()))
        throw std::runtime_error("Adam state " + std::to_string(i) + " does not match the network");
      m_[i].copy_(m);
      v_[i].copy_(v);
    }
  }

 private:
  // The update writes through data_ptr, which LibTorch does not see: bump each updated parameter's
  // version counter as an in-place op would, so that whatever keys on it (autograd's saved-tensor
  // check, rl/relu_jacobian_norm's GramCache) knows the weights changed.
  void bump_versions() {
    for (const Group& g : groups_)
      for (const torch::Tensor& p : g.params)
        if (p.grad().defined()) p.unsafeGetTensorImpl()->bump_version();
  }

  // Archive keys m0, v0, m1, ... (built by append: GCC 12 warns falsely on "m" + std::to_string).
  static std::string key(char moment, size_t i) {
    std::string k(1, moment);
    k.append(std::to_string(i));
    return k;
  }

  std::vector<Group> groups_;
  std::vector<torch::Tensor> m_, v_;  // one per parameter, in group order
  int64_t step_ = 0;
};

}  // namespace sapps
