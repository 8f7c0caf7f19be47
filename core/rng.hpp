#pragma once
// Seeded random streams: xoshiro256** seeded by SplitMix64 from (seed, stream).
// Deterministic across platforms: the normal and geometric variates are computed here,
// not by <random>'s implementation-defined distributions.
#include <cmath>
#include <cstdint>

namespace sapps {

inline uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class Rng {
 public:
  // Independent streams: the same (seed, stream) always gives the same sequence.
  explicit Rng(uint64_t seed = 0, uint64_t stream = 0) {
    uint64_t sm = seed ^ (0xD1B54A32D192ED03ull * (stream + 1));
    for (auto& s : s_) s = splitmix64(sm);
  }

  // The whole generator state, for checkpoints: set_state(state()) continues the same sequence.
  struct State {
    uint64_t s[4];
    bool has_spare;
    double spare;
  };
  State state() const { return {{s_[0], s_[1], s_[2], s_[3]}, has_spare_, spare_}; }
  void set_state(const State& st) {
    for (int i = 0; i < 4; ++i) s_[i] = st.s[i];
    has_spare_ = st.has_spare;
    spare_ = st.spare;
  }

  uint64_t next_u64() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return double(next_u64() >> 11) * 0x1.0p-53; }
  // Uniform in (0, 1]: safe for log().
  double uniform_open0() { return double((next_u64() >> 11) + 1) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  // Standard normal by the Box-Muller transform (pairs cached).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(uniform_open0()));
    const double t = 6.283185307179586 * uniform();
    spare_ = r * std::sin(t);
    has_spare_ = true;
    return r * std::cos(t);
  }

  // Number of Bernoulli(p) trials up to and including the first success (>= 1).
  int64_t geometric(double p) {
    if (p >= 1.0) return 1;
    return int64_t(std::ceil(std::log(uniform_open0()) / std::log1p(-p)));
  }

  // Poisson draw; a normal approximation rounded to an integer above 1e6 expected counts.
  double poisson(double mean) {
    if (mean <= 0) return 0;
    if (mean > 1e6) return std::max(0.0, std::round(mean + std::sqrt(mean) * normal()));
    if (mean < 30) {
      const double l = std::exp(-mean);
      double k = 0, p = uniform_open0();
      while (p > l) {
        p *= uniform_open0();
        k += 1;
      }
      return k;
    }
    // Transformed rejection (PTRS, Hormann 1993) for moderate means.
    const double slam = std::sqrt(mean), loglam = std::log(mean);
    const double b = 0.931 + 2.53 * slam, a = -0.059 + 0.02483 * b;
    const double invalpha = 1.1239 + 1.1328 / (b - 3.4), vr = 0.9277 - 3.6224 / (b - 2);
    while (true) {
      const double u = uniform() - 0.5, v = uniform_open0();
      const double us = 0.5 - std::fabs(u);
      const double k = std::floor((2 * a / us + b) * u + mean + 0.43);
      if (us >= 0.07 && v <= vr) return k;
      if (k < 0 || (us < 0.013 && v > us)) continue;
      if (std::log(v) + std::log(invalpha) - std::log(a / (us * us) + b) <=
          -mean + k * loglam - std::lgamma(k + 1))
        return k;
    }
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace sapps
