// libFuzzer target: any bytes given to the policy loader either load, or are refused with
// PolicyFileError; nothing crashes, hangs or reads out of bounds (built with ASan and UBSan by
// scripts/fuzz.sh policy_file). A policy that loads must also act without fault.
// Built with FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION the checksum is still computed but a mismatch
// is ignored, so that mutations reach the checks behind it.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "deploy/policy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const sapps::PolicyModel m = sapps::parse_policy(data, size, "fuzz");
    if (size_t(m.obs_dim) * size_t(m.action_dim) > (1u << 20)) return 0;
    sapps::Policy p(m);
    std::vector<double> obs(size_t(p.obs_dim()), 0.5), action(size_t(p.action_dim()));
    p.reset();
    p.act(obs.data(), action.data());
    p.prepare();  // the split path too
    p.act(obs.data(), action.data());
  } catch (const sapps::PolicyFileError&) {
  }
  return 0;
}
