#pragma once
// Smoothness of executed action sequences: the FFT measure Sm of the CAPS paper as the thesis's
// MuJoCo code computes it (docs/reference-code.md R§6.2), and the mean step-to-step action change.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace sapps {

// The length every episode is cut to: int(np.median(lengths)) as the CAPS-derived code computes it.
// For an even count that is the floor of the mean of the two middle lengths (not the lower of them),
// so an episode of the lower middle length can be shorter than it and be dropped.
inline int smoothness_cut_length(std::vector<size_t> lengths) {
  if (lengths.empty()) throw InputError("smoothness: no episodes");
  const size_t m = lengths.size() / 2;
  std::nth_element(lengths.begin(), lengths.begin() + m, lengths.end());
  const size_t upper = lengths[m];
  if (lengths.size() % 2 == 1) return int(upper);
  const size_t lower = *std::max_element(lengths.begin(), lengths.begin() + m);
  return int((lower + upper) / 2);
}

// One-sided amplitudes A_k = (2/N)·|Y_k|, k = 0 .. floor(N/2)−1, of the unnormalised DFT
// Y_k = Σ_n x_n·exp(−2πi·k·n/N) of x[0..N). A direct O(N²) sum: N is an episode length (≤ a few
// thousand). The twiddle index k·n mod N is reduced exactly in integers, so every phase comes from
// one table of N angles in [−π, π) and large N loses no accuracy.
inline std::vector<double> one_sided_amplitudes(const double* x, int N) {
  std::vector<double> cos_table(N), sin_table(N);
  for (int m = 0; m < N; ++m) {
    const int centred = 2 * m < N ? m : m - N;  // same angle, smaller argument
    const double angle = 2 * std::numbers::pi * double(centred) / double(N);
    cos_table[m] = std::cos(angle);
    sin_table[m] = std::sin(angle);
  }
  std::vector<double> amplitudes(N / 2);
  for (int k = 0; k < N / 2; ++k) {
    double re = 0, im = 0;
    int m = 0;  // k·n mod N
    for (int n = 0; n < N; ++n) {
      re += x[n] * cos_table[m];
      im -= x[n] * sin_table[m];
      m += k;
      if (m >= N) m -= N;
    }
    amplitudes[k] = 2.0 / double(N) * std::hypot(re, im);
  }
  return amplitudes;
}

// Sm (MuJoCo variant): episodes shorter than the cut length N (smoothness_cut_length) are dropped,
// the rest cut to N; Abar_k = the mean of A_k over the episodes kept; nu_k = k/(floor(N/2)−1);
// Sm = mean_k(Abar_k·nu_k). No mean is removed (the DC bin has weight 0 anyway).
inline double smoothness_sm(const std::vector<std::vector<double>>& episodes) {
  std::vector<size_t> lengths;
  for (const auto& e : episodes) lengths.push_back(e.size());
  const int N = smoothness_cut_length(lengths);
  const int bins = N / 2;
  if (bins - 1 <= 0)
    throw InputError("smoothness: cut length " + std::to_string(N) +
                     " < 4 leaves no frequency axis (floor(N/2) - 1 <= 0)");
  std::vector<double> mean_amplitudes(bins, 0.0);
  int kept = 0;
  for (const auto& e : episodes) {
    if (e.size() < size_t(N)) continue;
    const auto a = one_sided_amplitudes(e.data(), N);
    for (int k = 0; k < bins; ++k) mean_amplitudes[k] += a[k];
    ++kept;
  }
  double sum = 0;
  for (int k = 0; k < bins; ++k) {
    const double nu = double(k) / double(bins - 1);
    sum += mean_amplitudes[k] / double(kept) * nu;
  }
  return sum / double(bins);
}

namespace detail {
// Σ_{t≥1} ‖a_t − a_{t−1}‖₂ over T rows of dimension d.
inline double summed_action_steps(const double* actions, int T, int d) {
  double sum = 0;
  for (int t = 1; t < T; ++t) {
    double sq = 0;
    for (int j = 0; j < d; ++j) {
      const double diff = actions[size_t(t) * d + j] - actions[size_t(t - 1) * d + j];
      sq += diff * diff;
    }
    sum += std::sqrt(sq);
  }
  return sum;
}

inline void check_action_shape(int T, int d) {
  if (d <= 0) throw InputError("action_fluctuation: action dimension d = " + std::to_string(d) + " <= 0");
  if (T < 0) throw InputError("action_fluctuation: T = " + std::to_string(T) + " < 0");
}
}  // namespace detail

// Mean over t ≥ 1 of ‖a_t − a_{t−1}‖₂ over one episode's executed actions (T rows of d, row-major);
// 0 when T < 2 (no step pair).
inline double action_fluctuation(const double* actions, int T, int d) {
  detail::check_action_shape(T, d);
  if (T < 2) return 0;
  return detail::summed_action_steps(actions, T, d) / double(T - 1);
}

// The same over several episodes (each a flat row-major T×d list), every step pair weighted
// equally: long episodes count more than short ones. 0 when no episode has two steps.
inline double action_fluctuation(const std::vector<std::vector<double>>& episodes, int d) {
  detail::check_action_shape(0, d);
  double sum = 0;
  size_t pairs = 0;
  for (size_t e = 0; e < episodes.size(); ++e) {
    if (episodes[e].size() % size_t(d) != 0)
      throw InputError("action_fluctuation: episode " + std::to_string(e) + " has " +
                       std::to_string(episodes[e].size()) + " values, not a multiple of d = " +
                       std::to_string(d));
    const int T = int(episodes[e].size() / size_t(d));
    if (T < 2) continue;
    sum += detail::summed_action_steps(episodes[e].data(), T, d);
    pairs += size_t(T - 1);
  }
  return pairs == 0 ? 0.0 : sum / double(pairs);
}

}  // namespace sapps
