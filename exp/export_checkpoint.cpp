#include "exp/export_checkpoint.hpp"

#include <fstream>

#include "core/error.hpp"
#include "exp/train_envs.hpp"
#include "exp/train_run.hpp"
#include "rl/policy_export.hpp"

namespace sapps {

nlohmann::json export_checkpoint(const std::string& checkpoint, const std::string& out, const std::string& config_dir,
                                 const std::string& weights) {
  if (weights != "f32" && weights != "f16") throw ConfigError("--weights", "must be f32 or f16, not '" + weights + "'");
  const TrainConfig c = checkpoint_config(checkpoint, config_dir);
  if (c.train.algorithm != "ppo" && c.train.algorithm != "imitation")
    throw InputError(checkpoint + ": only PPO (and imitation) actors can be exported so far (train.algorithm = " + c.train.algorithm + ")");
  // The spaces come from the env (for a plant: its handshake, no flight).
  const std::unique_ptr<Env> probe = TrainEnvs(c).make(0, 0);
  const Box& a = probe->action_space();
  PolicyModel m = export_ppo_policy(checkpoint, probe->observation_space().size(), a.size(), make_ppo_run(c, 0),
                                          a.low, a.high, "sapps export of " + checkpoint);
  if (weights == "f16") store_weights_as_f16(m);
  write_policy_file(out, m);
  int64_t macs = 0, weight_bytes = 0;
  for (const DenseLayer& l : m.layers)
    macs += int64_t(l.in) * l.out, weight_bytes += int64_t(l.weight.size()) * (l.weight_format == WeightFormat::f16 ? 2 : 4);
  std::ifstream f(out, std::ios::binary | std::ios::ate);
  return {{"out", out},
          {"bytes", int64_t(f.tellg())},
          {"kind", m.kind == PolicyKind::ao ? "ao" : "mlp"},
          {"obs_dim", m.obs_dim},
          {"action_dim", m.action_dim},
          {"stack", m.stack},
          {"layers", m.layers.size()},
          {"mean_offset", m.mean_offset == MeanOffset::last_action ? "last_action" : "none"},
          {"macs", macs},
          {"weights", weights},
          {"weight_bytes", weight_bytes}};
}

}  // namespace sapps
