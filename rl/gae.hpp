#pragma once
// Generalised advantage estimation, exactly as Tianshou 0.5.1 computes it in PPO's process_fn
// (docs/reference-code.md R§5.1), over one env's sub-buffer of T consecutive transitions.
#include <cstdint>
#include <string>

#include "core/error.hpp"

namespace sapps {

// delta_t = r_t + gamma·next_value_t·(1 − terminated_t) − value_t
// adv_t   = delta_t + gamma·lambda·(1 − end_t)·adv_{t+1},  end_t = terminated_t || truncated_t
// The last index T−1 is always an end: an episode still running there bootstraps from its
// next_value, and the recursion never reaches into the next env's transitions.
// returns_t = adv_t + value_t. Accumulated in double, stored as float.
inline void compute_gae(const float* rewards, const float* values, const float* next_values,
                        const uint8_t* terminated, const uint8_t* truncated, int T, double gamma,
                        double lambda, float* advantages, float* returns) {
  if (T < 0) throw InputError("compute_gae: T = " + std::to_string(T) + " < 0");
  double adv_next = 0;  // adv_{t+1}, cut to 0 at every end
  for (int t = T - 1; t >= 0; --t) {
    // A terminal next value is skipped, not multiplied by 0: a NaN there must not leak in.
    const double bootstrap = terminated[t] ? 0.0 : gamma * double(next_values[t]);
    const double delta = double(rewards[t]) + bootstrap - double(values[t]);
    const bool end = terminated[t] || truncated[t] || t == T - 1;
    const double adv = delta + (end ? 0.0 : gamma * lambda * adv_next);
    advantages[t] = float(adv);
    returns[t] = float(adv + double(values[t]));  // Tianshou adds in float64, then casts
    adv_next = adv;
  }
}

}  // namespace sapps
