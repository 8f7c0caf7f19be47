#pragma once
// `sapps export`: a PPO checkpoint's actor as a `.sapps` policy file (deploy/policy_model.hpp),
// with the env's action box and frame-stack layout from the configuration stored in the checkpoint.
#include <string>

#include <nlohmann/json.hpp>

namespace sapps {

// Writes `out` atomically; returns {out, bytes, kind, obs_dim, action_dim, stack, layers, macs,
// weights, weight_bytes}. weights: "f32" (the default) or "f16" (every weight matrix stored and run as
// binary16, file format version 3: half the bytes, the actions within about 1e-3).
nlohmann::json export_checkpoint(const std::string& checkpoint, const std::string& out, const std::string& config_dir,
                                 const std::string& weights = "f32");

}  // namespace sapps
