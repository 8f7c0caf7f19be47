#pragma once
// The AO teachers of train.algorithm = imitation (rl/imitation.hpp): privileged controllers asked
// for their action through the action space, env by env.
#include <memory>
#include <string>

#include "envs/ao/ao_system.hpp"
#include "rl/imitation.hpp"

namespace sapps {

// imitation.teacher: "oracle" (the least-squares mirror of the true phase now) or "shack_hartmann"
// (each env's own integrator loop, its next command; it starts over when the env's episode ends).
// The envs of `envs` must be frame-stacked AO envs of `system`; `seed` seeds the sensors' noise.
std::unique_ptr<Teacher> make_ao_teacher(const std::string& name, const AoSystem& system, int envs, uint64_t seed);

}  // namespace sapps
