#pragma once
// `sapps eval-policy`: a deployed `.sapps` policy (deploy/policy.hpp, no LibTorch) on a config's test
// episodes — the screens and seeds of `sapps eval` and of a training run's tests — and, given a
// reference policy (e.g. the float32 export of the same checkpoint beside its float16 one), how far
// the two differ: the action error on the reference's own observations and the test coupling of each.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "exp/train_config.hpp"

namespace sapps {

// Episode e runs on test env e (seed `seed` + eval.seed_offset), `episodes` of them (0: eval.episodes).
// Returns {policy, episodes, steps, coupling_mean, return_mean, flat_coupling_mean (AO)} and, with a
// reference, {reference: {policy, coupling_mean, return_mean}, coupling_difference_points (100 ×
// (policy − reference)), action_error_max, action_error_mean, mean_error_max}: the errors are
// |a − a_ref| over every step of the reference's episodes, the policy shadowing it (the same
// observations, its own action history), and the same for μ before the clip.
nlohmann::json evaluate_policy_file(const std::string& policy_file, const std::string& reference_file, const TrainConfig& c,
                                    uint64_t seed, int episodes);

}  // namespace sapps
