#pragma once
// A FIFO replay buffer of (s, a, r, s′, terminated) in flat float arrays, sampled uniformly with a
// sapps::Rng. Only `terminated` is kept: a truncated transition is stored with terminated = 0 and
// its true last observation as s′, so the TD target bootstraps through it.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/rng.hpp"

namespace sapps {

class ReplayBuffer {
 public:
  ReplayBuffer(int64_t capacity, int state_dim, int action_dim)
      : capacity_(capacity), S_(state_dim), A_(action_dim) {
    if (capacity <= 0) throw InputError("replay buffer: capacity " + std::to_string(capacity) + " <= 0");
    s_.resize(size_t(capacity) * S_);
    s2_.resize(size_t(capacity) * S_);
    a_.resize(size_t(capacity) * A_);
    r_.resize(size_t(capacity));
    term_.resize(size_t(capacity));
  }

  void add(const double* s, const double* a, double r, const double* s2, bool terminated) {
    const size_t i = size_t(next_);
    for (int k = 0; k < S_; ++k) s_[i * S_ + k] = float(s[k]), s2_[i * S_ + k] = float(s2[k]);
    for (int k = 0; k < A_; ++k) a_[i * A_ + k] = float(a[k]);
    r_[i] = float(r);
    term_[i] = terminated ? 1.0f : 0.0f;
    next_ = (next_ + 1) % capacity_;
    if (size_ < capacity_) ++size_;
  }

  // n rows drawn uniformly with replacement into the flat outputs (n×S, n×A, n, n×S, n).
  void sample(int n, Rng& rng, std::vector<float>& s, std::vector<float>& a, std::vector<float>& r,
              std::vector<float>& s2, std::vector<float>& term) const {
    if (size_ == 0) throw InputError("replay buffer: sample from an empty buffer");
    s.resize(size_t(n) * S_), s2.resize(size_t(n) * S_), a.resize(size_t(n) * A_), r.resize(n), term.resize(n);
    for (int k = 0; k < n; ++k) {
      const size_t i = size_t(rng.next_u64() % uint64_t(size_));
      std::copy_n(&s_[i * S_], S_, &s[size_t(k) * S_]);
      std::copy_n(&s2_[i * S_], S_, &s2[size_t(k) * S_]);
      std::copy_n(&a_[i * A_], A_, &a[size_t(k) * A_]);
      r[k] = r_[i];
      term[k] = term_[i];
    }
  }

  int64_t size() const { return size_; }
  // Row i (0 = the oldest slot written first), for tests.
  const float* state(int64_t i) const { return &s_[size_t(i) * S_]; }
  const float* next_state(int64_t i) const { return &s2_[size_t(i) * S_]; }
  float terminated(int64_t i) const { return term_[size_t(i)]; }
  float reward(int64_t i) const { return r_[size_t(i)]; }

 private:
  int64_t capacity_, size_ = 0, next_ = 0;
  int S_, A_;
  std::vector<float> s_, s2_, a_, r_, term_;
};

}  // namespace sapps
