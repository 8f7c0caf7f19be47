#pragma once
// The actor of a PPO checkpoint as a deploy/ PolicyModel (what `sapps export` writes): the networks
// of rl/networks.hpp, layer by layer, in float32; LipsNet actors with their K (LipsNet-G's constant or
// LipsNet-L's K-net) and ε (format version 2).
// Torch-free header; the implementation is in rl/.
#include <string>
#include <vector>

#include "deploy/policy_model.hpp"
#include "rl/ppo.hpp"

namespace sapps {

// state_dim, action_dim: the env's (frame-stacked) sizes; run.stack and run.frame_obs_dim say the
// layout. low, high: the env's action box.
PolicyModel export_ppo_policy(const std::string& checkpoint, int state_dim, int action_dim, const PpoRun& run,
                              const std::vector<double>& low, const std::vector<double>& high, const std::string& source);

}  // namespace sapps
