// Reading, checking, writing and documenting TrainConfig: the registry of its own keys (the AO
// sections are AoConfig's registry, nested), the preset rules and the cross-key checks. The
// machinery is core/config_registry.hpp.
#include "exp/train_config_io.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/config_registry.hpp"
#include "core/error.hpp"
#include "core/file_probe.hpp"
#include "core/preset_file.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/mujoco/mujoco_config_io.hpp"
#include "envs/quadcopter/quadcopter_config_io.hpp"
#include "exp/task_config.hpp"

namespace sapps {
namespace {

using namespace limits;
using config_detail::format_number;
using config_detail::toml_quote;

#define KEY(section, member, ...) config_key<TrainConfig>(SAPPS_CONFIG_KEY(TrainConfig, section, member), __VA_ARGS__)

// ---------------------------------------------------------------------------------------------------
// THE REGISTRY: every key of TrainConfig's own sections, in struct order. Ranges are sanity bounds;
// defaults are read from TrainConfig{}. Every integer key has finite limits that fit its type.
// ---------------------------------------------------------------------------------------------------
std::vector<ConfigKey<TrainConfig>> train_keys() {
  return {
    // [env]
    KEY(env, kind, {}, task_kind_choices(), task_kind_doc()),
    KEY(env, preset, {}, "", "ao: the AO env preset (a configs/ name such as thesis, or a .toml path) loaded before the file's AO sections"),
    KEY(env, stack, closed(1, 64), "", "ao: frame stack k of observations and actions (R§4.1)"),

    // [plant]
    KEY(plant, command, {}, "", "env.kind = plant: the plant to start, its argv split at spaces ({tools} = sapps's tools/ folder), e.g. \"/usr/bin/python3 {tools}/plant_bridge.py --backend crazyflie\"; empty: connect to plant.host:plant.port"),
    KEY(plant, host, {}, "", "TCP host of a plant that listens (plant.command empty)"),
    KEY(plant, port, closed(0, 65535), "", "TCP port of a plant that listens; 0 with plant.command empty is an error"),
    KEY(plant, connect_timeout, open_closed(0, 3600), "", "seconds to connect over TCP"),
    KEY(plant, hello_timeout, open_closed(0, 3600), "", "seconds for the handshake's reply"),
    KEY(plant, reset_timeout, open_closed(0, 3600), "", "seconds for a reset's reply (hardware takes off)"),
    KEY(plant, step_timeout, open_closed(0, 3600), "", "seconds for a step's reply; later is a failure and a safe stop"),
    KEY(plant, stop_timeout, open_closed(0, 3600), "", "seconds for the safe stop's acknowledgement (after landing)"),

    // [network]
    KEY(network, kind, {}, "ao|mlp", "ao: observation and action encoders + combiner (R§4.2); mlp: [H, H] (R§4.3)"),
    KEY(network, hidden, closed(2, 8192), "", "hidden size H"),
    KEY(network, activation, {}, "tanh|relu", "mlp only: hidden activation"),
    KEY(network, max_action, closed(0, 1e6), "", "ao: mean = max_action·tanh(·), must be > 0; mlp: 0 = unbounded mean"),
    KEY(network, log_std_init, closed(-20, 20), "", "initial state-independent log σ"),
    KEY(network, last_layer_scale, closed(0, 10), "", "the mean layer's weights are multiplied by this after the orthogonal init"),
    KEY(network, mean_offset, {}, "none|last_action", "ao only: last_action adds the newest action of the state's history to the mean (μ = a_{t-1} + max_action·tanh(·): an integrator, the network learns the correction); none: the mean alone"),

    // [ppo]
    KEY(ppo, lr, open_closed(0, 1), "", "Adam learning rate"),
    KEY(ppo, value_lr, closed(0, 1), "", "the critic's own Adam learning rate (a parameter group of its own); 0 = ppo.lr for both"),
    KEY(ppo, lr_decay, {}, "", "linear decay of the learning rate to 0 over the run, stepped once per collect"),
    KEY(ppo, gamma, closed(0, 1), "", "discount γ"),
    KEY(ppo, gae_lambda, closed(0, 1), "", "GAE λ"),
    KEY(ppo, bootstrap_truncated, {}, "", "an episode cut by its time limit bootstraps from V(s′); false: the return stops there, as at a terminal state (the reference quadcopter PPO)"),
    KEY(ppo, clip, open(0, 1), "", "policy ratio clip ε, also the value clip"),
    KEY(ppo, value_clip, {}, "", "clip the value update to ±ε around the old value"),
    KEY(ppo, norm_adv, {}, "", "per-minibatch advantage normalisation"),
    KEY(ppo, recompute_adv, {}, "", "recompute GAE with the current critic at every repeat after the first"),
    KEY(ppo, rew_norm, {}, "", "value targets scaled by the running std of the returns"),
    KEY(ppo, vf_coef, closed(0, 100), "", "weight of the value loss"),
    KEY(ppo, ent_coef, closed(0, 100), "", "weight of the entropy bonus"),
    KEY(ppo, max_grad_norm, closed(0, 1e6), "", "global gradient norm clip over actor and critic; 0 = off"),
    KEY(ppo, steps_per_collect, closed(1, 10'000'000), "", "env steps per collect, over all training envs; a multiple of train.envs"),
    KEY(ppo, repeat_per_collect, closed(1, 10'000), "", "passes over each collected batch"),
    KEY(ppo, batch_size, closed(1, 10'000'000), "", "minibatch size; the remainder joins the last minibatch, and a batch smaller than 2·batch_size is one minibatch"),
    KEY(ppo, action_bound_method, {}, "clip|none", "clip: the env receives clip(sample, low, high) (the reference); none: the raw sample"),
    KEY(ppo, reset_log_std, {}, "", "with --init-from: log σ starts at network.log_std_init instead of the checkpoint's (a cloned actor's σ was never trained)"),
    KEY(ppo, critic_warmup_steps, closed(0, 1e12), "", "env steps at the start during which only the critic learns (the actor's loss terms left out): a critic fitted to a cloned actor before the actor moves"),

    // [regulariser]
    KEY(regulariser, kind, {}, "none|sapps|caps|lipsnet_g|lipsnet_l", "smoothness term added to every minibatch loss; lipsnet_* put a LipsNet block on the actor's combiner (R§3)"),

    // [sapps]
    KEY(sapps, lambda, closed(0, 1000), "", "λ_P, weight of the SAPPS term (R§1.2)"),
    KEY(sapps, c_hm, open_closed(0, 1e6), "", "c_hm: the target is ‖Δμ‖ = ‖Δs‖/c_hm"),
    KEY(sapps, eta, open_closed(0, 1), "", "η, scale of the epsilons ε1, ε2"),
    KEY(sapps, epsilon, {}, "half_normal|constant", "half_normal: ε = η·|N(0,1)| per element and call (the reference); constant: ε = η"),
    KEY(sapps, distance, {}, "frame_mean|full", "‖Δs‖: frame_mean = mean over the stacked observation frames of the per-frame L2 (the reference); full = L2 of the whole state"),

    // [caps]
    KEY(caps, lambda_t, closed(0, 1000), "", "λ_T, weight of the temporal term ‖μ(s′)−μ(s)‖ (R§2)"),
    KEY(caps, lambda_s, closed(0, 1000), "", "λ_S, weight of the spatial term ‖μ(s)−μ(s̄)‖"),
    KEY(caps, sigma, closed(0, 1e6), "", "standard deviation of s̄ ~ N(s, σ²), in observation units"),
    KEY(caps, noise_on, {}, "observations|state", "observations: noise on the stacked observation block only (the reference); state: on everything"),

    // [lipsnet]
    KEY(lipsnet, k_init, closed(-100, 100), "", "G: pre-softplus initial K; L: offset of the K-net's output bias (R§3.2)"),
    KEY(lipsnet, lambda, closed(0, 1000), "", "weight of mean(K²)"),
    KEY(lipsnet, eps, open_closed(0, 1), "", "ε of K·f(x)/(‖J‖_F + ε)"),
    KEY(lipsnet, lr_k, open_closed(0, 1), "", "learning rate of K (its own Adam parameter group)"),
    KEY(lipsnet, k_hidden, closed(2, 8192), "", "LipsNet-L: K-net sizes [2H, k_hidden, k_hidden/2, 1]"),
    KEY(lipsnet, apply_k_regulariser, {}, "", "add λ·mean(K²) to the loss; false reproduces the reference, where it never reached the gradient"),

    // [offpolicy]
    KEY(offpolicy, hidden, closed(2, 8192), "", "sac/td3/ddpg: width of each hidden layer (actor and Q networks)"),
    KEY(offpolicy, hidden_layers, closed(1, 16), "", "hidden layers of each network"),
    KEY(offpolicy, activation, {}, "relu|tanh", "hidden activation"),
    KEY(offpolicy, actor_lr, open_closed(0, 1), "", "actor Adam learning rate"),
    KEY(offpolicy, critic_lr, open_closed(0, 1), "", "Q networks' Adam learning rate"),
    KEY(offpolicy, gamma, closed(0, 1), "", "discount γ"),
    KEY(offpolicy, tau, open_closed(0, 1), "", "Polyak: target ← (1 − τ)·target + τ·online after each update"),
    KEY(offpolicy, batch_size, closed(1, 1'000'000), "", "minibatch from the replay buffer"),
    KEY(offpolicy, buffer_size, closed(1, 1e9), "", "replay buffer capacity, transitions"),
    KEY(offpolicy, learning_starts, closed(0, 1e12), "", "transitions with uniform random actions before any update"),
    KEY(offpolicy, train_frequency, closed(1, 1'000'000), "", "vector-env steps between learning phases"),
    KEY(offpolicy, gradient_steps, closed(1, 1'000'000), "", "updates per learning phase"),
    KEY(offpolicy, exploration_noise, {}, "gaussian|ou", "td3/ddpg exploration noise (ou: ddpg only)"),
    KEY(offpolicy, exploration_sigma, closed(0, 10), "", "exploration noise σ, a fraction of the action half-range"),
    KEY(offpolicy, ou_theta, closed(0, 1), "", "OU mean reversion θ"),
    KEY(offpolicy, ou_reset_on_episode_end, {}, "", "reset the OU process at episode ends (false: the thesis's old DDPG)"),
    KEY(offpolicy, policy_delay, closed(1, 1000), "", "td3 only: critic updates per actor and target update (sac updates its actor at every step)"),
    KEY(offpolicy, target_noise, closed(0, 10), "", "td3 target policy smoothing σ (fraction of the action half-range)"),
    KEY(offpolicy, target_noise_clip, closed(0, 10), "", "td3 target noise clip (fraction of the action half-range)"),
    KEY(offpolicy, sac_autotune, {}, "", "sac: learn the temperature α"),
    KEY(offpolicy, sac_alpha_init, open_closed(0, 1e6), "", "sac: initial α (the fixed α without autotune)"),
    KEY(offpolicy, sac_alpha_lr, open_closed(0, 1), "", "sac: learning rate of log α"),
    KEY(offpolicy, sac_target_entropy_auto, {}, "", "sac: target entropy −action_dim (false: offpolicy.sac_target_entropy)"),
    KEY(offpolicy, sac_target_entropy, closed(-1e6, 1e6), "", "sac: target entropy when not automatic"),
    KEY(offpolicy, sac_alpha_floor, closed(0, 1e6), "", "sac: α used = max(exp(log α), floor); 0.4 = the thesis's semi-learned α"),
    KEY(offpolicy, sac_log_std_min, closed(-20, 20), "", "sac: lower bound of log σ"),
    KEY(offpolicy, sac_log_std_max, closed(-20, 20), "", "sac: upper bound of log σ"),

    // [imitation]
    KEY(imitation, teacher, {}, "oracle|shack_hartmann", "who labels the states (the student sees only the detector): oracle, the least-squares mirror of the true phase; shack_hartmann, the integrator's next command from its own wavefront sensor (shack_hartmann.* keys); both asked for through the action space"),
    KEY(imitation, dataset, {}, "", "a recorded teacher dataset (docs/teacher-dataset.md) whose rows round 0 fits before the teacher's own rollouts; empty: none"),
    KEY(imitation, record, {}, "", "write every state and label of the run to this teacher dataset file when it ends (atomically); empty: don't"),
    KEY(imitation, clone_steps, closed(0, 1e10), "", "env steps (all envs) of teacher rollouts before the first fit (behaviour cloning); 0 with imitation.dataset: clone from the file alone"),
    KEY(imitation, rounds, closed(0, 1000), "", "DAgger rounds after behaviour cloning: the student acts, the teacher labels"),
    KEY(imitation, round_steps, closed(1, 1e10), "", "env steps per DAgger round"),
    KEY(imitation, teacher_share, closed(0, 1), "", "round r executes the teacher's action with probability teacher_share^r, the student's mean otherwise"),
    KEY(imitation, epochs, closed(1, 10000), "", "passes over all data so far after each collection"),
    KEY(imitation, batch_size, closed(1, 1'000'000), "", "minibatch of the fit"),
    KEY(imitation, lr, open_closed(0, 1), "", "Adam learning rate of the actor's mean (MSE to the teacher's actions)"),
    KEY(imitation, label, {}, "state|scored", "state: the teacher's action on the visited state (asked before the step); scored: the oracle asked again after the step, for the atmosphere that state's action was scored on — one atmosphere.time_step later, as the oracle baseline acts (rows whose episode ended keep the first label)"),

    // [train]
    KEY(train, algorithm, {}, "ppo|sac|td3|ddpg|imitation", "ppo: the [ppo] section (on-policy, rl/ppo.cpp); sac, td3, ddpg: the [offpolicy] section (rl/offpolicy.hpp); imitation: a detector-only student of a privileged teacher (the [imitation] section, rl/imitation.hpp), saved as a PPO checkpoint"),
    KEY(train, total_steps, closed(1, 1e12), "", "env steps of the whole run; >= train.steps_per_epoch"),
    KEY(train, steps_per_epoch, closed(1, 1e10), "", "env steps between evaluations; a multiple of ppo.steps_per_collect"),
    KEY(train, envs, closed(1, 4096), "", "training envs"),
    KEY(train, threads, closed(1, 256), "", "env stepping threads; results do not depend on it"),
    KEY(train, learner_threads, closed(1, 256), "", "learner threads (the env threads are idle then): each minibatch in that many row shards, one per thread, gradients summed in shard order (LipsNet: BLAS threads instead); results are repeatable for the same value, 1 is the single-core arithmetic; set it to the cores"),
    KEY(train, checkpoint_every_epochs, closed(1, 1'000'000), "", "epochs between checkpoints"),

    // [eval]
    KEY(eval, episodes, closed(1, 100'000), "", "deterministic test episodes per evaluation, one per test env"),
    KEY(eval, every_epochs, closed(1, 1'000'000), "", "epochs between evaluations"),
    KEY(eval, seed_offset, closed(0, 9e18), "", "test envs are seeded with sim.seed + offset, apart from the training envs"),
  };
}

#undef KEY

// TrainConfig's own keys (docs, TOML output of its sections).
const ConfigRegistry<TrainConfig>& own_registry() {
  static const ConfigRegistry<TrainConfig> registry(train_keys());
  return registry;
}

// Every key a training file or override may name: TrainConfig's, then each task's sections
// (exp/tasks/tasks.def: the AO env's, the MuJoCo task's, ...).
const ConfigRegistry<TrainConfig>& file_registry() {
  static const ConfigRegistry<TrainConfig> registry = [] {
    ConfigRegistry<TrainConfig> r(train_keys());
    for (const TaskConfig* task : task_configs()) task->add_keys(r);
    return r;
  }();
  return registry;
}

std::string preset_list(const std::vector<std::string>& presets) {
  std::string list;
  for (const std::string& p : presets) list += (list.empty() ? "" : ", ") + p;
  return list.empty() ? "(none)" : list;
}

// An experiment folder (configs/ao/v50/) holds one experiment.toml for all its methods: the preset
// <folder>/<method> is that file with the method's regulariser.kind.
constexpr const char* kExperimentFile = "experiment.toml";
const std::vector<std::pair<std::string, std::string>>& experiment_methods() {
  static const std::vector<std::pair<std::string, std::string>> methods{
      {"ppo", "none"}, {"sapps", "sapps"}, {"caps", "caps"}, {"lipsnet_g", "lipsnet_g"}, {"lipsnet_l", "lipsnet_l"}};
  return methods;
}

// A preset resolved: its file and the assignment its name implies (an experiment's method), if any.
struct ResolvedPreset {
  std::string file;
  std::string implied;  // "regulariser.kind=..." or ""
};

// Preset name → file; a name ending in ".toml" is a path.
ResolvedPreset resolve_file(const std::string& name_or_file, const std::string& config_dir) {
  namespace fs = std::filesystem;
  const std::string file = preset_file(name_or_file, config_dir);
  if (is_config_path(name_or_file)) {
    if (!names_regular_file(file)) throw ConfigError(name_or_file, "no such config file");
    return {file, ""};
  }
  if (names_regular_file(file) && fs::path(file).filename() != kExperimentFile) return {file, ""};
  const fs::path name(name_or_file);
  const fs::path experiment = fs::path(config_dir) / name.parent_path() / kExperimentFile;
  if (name.has_parent_path() && names_regular_file(experiment))
    for (const auto& [method, kind] : experiment_methods())
      if (name.filename() == method) return {experiment.string(), "regulariser.kind=" + kind};
  throw ConfigError(name_or_file, "unknown training preset; available presets: " +
                                      preset_list(train_config_presets(config_dir)) + " (the .toml files under " +
                                      config_dir + "/*/, and each experiment.toml's methods)");
}

// Training presets have a [train] section (a line beginning "[train]"); env presets in the same
// folders (configs/mujoco/hopper.toml) do not.
bool has_train_section(const std::string& file) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("[train]", 0) == 0) return true;
  return false;
}

}  // namespace

std::vector<std::string> train_config_presets(const std::string& config_dir) {
  namespace fs = std::filesystem;
  std::vector<std::string> names;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(config_dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (!it->is_regular_file(ec) || it->path().extension() != ".toml") continue;
    const fs::path rel = it->path().lexically_relative(config_dir);
    if (!rel.has_parent_path() || !has_train_section(it->path().string())) continue;
    if (rel.filename() == kExperimentFile) {
      for (const auto& m : experiment_methods()) names.push_back((rel.parent_path() / m.first).generic_string());
    } else {
      names.push_back((rel.parent_path() / rel.stem()).generic_string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

bool names_training_config(const std::string& name_or_file, const std::string& config_dir) {
  try {
    return has_train_section(resolve_file(name_or_file, config_dir).file);
  } catch (const ConfigError&) {
    return false;  // not a training preset or file (perhaps an env preset)
  }
}

std::vector<std::string> train_config_keys() { return own_registry().names(); }

TrainConfig load_train_config(const std::string& name_or_file, const std::vector<std::string>& overrides,
                              const std::string& config_dir) {
  const ResolvedPreset preset = name_or_file.empty() ? ResolvedPreset{} : resolve_file(name_or_file, config_dir);
  const std::string& file = preset.file;
  // The name's implied assignment (an experiment's method) comes before the caller's overrides.
  std::vector<std::string> all;
  if (!preset.implied.empty()) all.push_back(preset.implied);
  all.insert(all.end(), overrides.begin(), overrides.end());

  // The env first: the AO preset (from the last env.preset override, else the file) or the MuJoCo
  // task's v4 defaults; the file's env keys and the overrides apply on top of it. The scratch pass
  // also checks every key of the file.
  TrainConfig scratch;
  if (!file.empty()) file_registry().apply_file(scratch, file);
  std::vector<std::string> first_keys{"env.preset", "env.kind"};
  for (const TaskConfig* task : task_configs())
    for (const std::string& k : task->first_keys()) first_keys.push_back(k);
  for (const std::string& o : all) {
    const std::string key = config_detail::split_assignment(o, " (in override '" + o + "')").first;
    if (std::find(first_keys.begin(), first_keys.end(), key) != first_keys.end()) apply_train_override(scratch, o);
  }
  TrainConfig c;
  task_config(scratch.env.kind).start(scratch, c, config_dir);
  if (!file.empty()) file_registry().apply_file(c, file);
  for (const std::string& o : all) apply_train_override(c, o);
  const std::string tools = (std::filesystem::path(config_dir) / ".." / "tools").lexically_normal().string();
  for (size_t at; (at = c.plant.command.find("{tools}")) != std::string::npos;) c.plant.command.replace(at, 7, tools);
  validate_train_config(c);
  return c;
}

void apply_train_override(TrainConfig& c, const std::string& assignment) {
  file_registry().apply_override(c, assignment);
}

void validate_train_config(const TrainConfig& c) {
  own_registry().check_ranges(c);
  const TaskConfig& task = task_config(c.env.kind);
  task.validate(c);
  if (!task.is_ao() && c.train.algorithm == "ppo" && c.network.kind == "ao")
    throw ConfigError("network.kind", "must be mlp with env.kind = " + c.env.kind +
                                          " (the ao network reads a frame-stacked AO state)");

  // Cross-key checks: what the collector, the trainer and the networks need.
  const auto n = [](long long v) { return std::to_string(v); };
  if (c.train.algorithm != "ppo" && c.train.steps_per_epoch % c.train.envs != 0)
    throw ConfigError("train.steps_per_epoch", "must be a multiple of train.envs (every env steps equally), got " +
                                                   n(c.train.steps_per_epoch) + " with train.envs = " + n(c.train.envs));
  if (c.train.algorithm == "ppo" && c.ppo.steps_per_collect % c.train.envs != 0)
    throw ConfigError("ppo.steps_per_collect", "must be a multiple of train.envs (every env steps equally per collect), got " +
                                                   n(c.ppo.steps_per_collect) + " with train.envs = " + n(c.train.envs));
  if (c.train.algorithm == "ppo" && c.train.steps_per_epoch % c.ppo.steps_per_collect != 0)
    throw ConfigError("train.steps_per_epoch", "must be a multiple of ppo.steps_per_collect, got " +
                                                   n(c.train.steps_per_epoch) + " with ppo.steps_per_collect = " +
                                                   n(c.ppo.steps_per_collect));
  if (c.train.total_steps < c.train.steps_per_epoch)
    throw ConfigError("train.total_steps", "must be >= train.steps_per_epoch = " + n(c.train.steps_per_epoch) + ", got " +
                                               n(c.train.total_steps));
  if (c.network.kind == "ao" && c.network.max_action <= 0)
    throw ConfigError("network.max_action", "must be > 0 with network.kind = ao (mean = max_action·tanh), got " +
                                                format_number(c.network.max_action));
  if (c.network.mean_offset != "none" && c.train.algorithm != "ppo" && c.train.algorithm != "imitation")
    throw ConfigError("network.mean_offset", "is an option of the [network] actor (ppo, imitation); " + c.train.algorithm +
                                                 " builds its own networks from [offpolicy]");
  if (c.network.kind != "ao" && c.network.mean_offset != "none")
    throw ConfigError("network.mean_offset", "last_action needs network.kind = ao (its state holds the action history), got network.kind = " +
                                                 c.network.kind);
  if (c.train.algorithm != "ppo" && c.regulariser.kind.starts_with("lipsnet"))
    throw ConfigError("regulariser.kind", "sac, td3 and ddpg take none, sapps or caps, got " + toml_quote(c.regulariser.kind));
  if (c.train.algorithm != "ddpg" && c.offpolicy.exploration_noise == "ou" && c.train.algorithm != "ppo")
    throw ConfigError("offpolicy.exploration_noise", "ou is for ddpg only, got train.algorithm = " + c.train.algorithm);
  if (c.offpolicy.sac_log_std_min >= c.offpolicy.sac_log_std_max)
    throw ConfigError("offpolicy.sac_log_std_min", "must be < offpolicy.sac_log_std_max");
  if (c.train.algorithm == "imitation" && c.imitation.clone_steps == 0 && c.imitation.dataset.empty())
    throw ConfigError("imitation.clone_steps", "0 leaves round 0 nothing to fit: give imitation.dataset or clone_steps > 0");
  if (c.train.algorithm == "imitation" && c.imitation.label == "scored" && c.imitation.teacher != "oracle")
    throw ConfigError("imitation.label", "scored needs the oracle teacher (imitation.teacher = oracle): the " +
                                             c.imitation.teacher + " teacher labels states, not atmospheres");
  if (c.train.algorithm == "imitation" && (!task.is_ao() || c.regulariser.kind != "none"))
    throw ConfigError(task.is_ao() ? "regulariser.kind" : "train.algorithm",
                      "imitation learns from an AO teacher (env.kind = ao) with regulariser.kind = none; fine-tune with PPO "
                      "(+SAPPS) from its checkpoint (--init-from)");
  if (c.regulariser.kind.starts_with("lipsnet") && c.network.kind != "ao")
    throw ConfigError("regulariser.kind", "lipsnet_g and lipsnet_l need network.kind = ao (LipsNet sits on its combiner), got " +
                                              toml_quote(c.network.kind));
}

// The env's sections follow TrainConfig's: those of the task env.kind names.
std::string train_config_to_toml(const TrainConfig& c) {
  return "# Training configuration, every key (written by sapps::train_config_to_toml).\n" + own_registry().to_toml(c) +
         "\n" + task_config(c.env.kind).to_toml(c);
}

std::string train_config_reference_markdown() {
  std::ostringstream out;
  out << "# Training configuration keys\n\n"
         "<!-- Generated by sapps::train_config_reference_markdown() from the registry in exp/train_config_io.cpp.\n"
         "     Do not edit by hand: run `SAPPS_REGENERATE_DOCS=1 <build>/tests/test_exp` to rewrite it. -->\n\n"
         "A training configuration is a preset of `configs/` named by its path without `.toml` "
         "(`mujoco/walker2d/sapps` is `configs/mujoco/walker2d/sapps.toml`; in an experiment folder with one "
         "`experiment.toml` for every method, `ao/v50/sapps` is `configs/ao/v50/experiment.toml` with "
         "`regulariser.kind = sapps`, and `ppo` stands for `none`) or any `.toml` file, followed by overrides "
         "`section.name=value` applied in order. Besides the sections below, a file may hold any section of the "
         "AO environment (`[sim]`, `[atmosphere]`, `[dm]`, ...: `docs/config.md`), and an override may name any "
         "AO key (`atmosphere.velocity=500`). With `env.kind = mujoco` the env is a MuJoCo task instead: the file's "
         "`[mujoco]` section (`docs/mujoco-config.md`), starting from the task's Gymnasium v4 defaults; with "
         "`env.kind = quadcopter` the hover task's `[quadcopter]` section (`docs/quadcopter-config.md`); with "
         "`env.kind = plant` an external plant (a real quadcopter) over the plant protocol (`docs/plant-protocol.md`), "
         "as `[plant]` below says: `train.envs` = 1, test episodes flown one after another, no `--resume`.\n\n"
         "Order: the defaults below (those of `TrainConfig` in `exp/train_config.hpp` and `rl/ppo_config.hpp`); "
         "the AO environment loaded from `env.preset` (taken from the last `env.preset=` override, else from the "
         "file), or the MuJoCo task's defaults; every other key of the file; the overrides; then the checks. Unknown keys, wrong types, values "
         "outside the allowed range and unknown enum values are errors naming the key. An integer is accepted for "
         "a float.\n\n"
         "Cross-key checks: `ppo.steps_per_collect` is a multiple of `train.envs`; `train.steps_per_epoch` is a "
         "multiple of `ppo.steps_per_collect`; `train.total_steps` >= `train.steps_per_epoch`; with "
         "`network.kind = ao`, `network.max_action` > 0; `regulariser.kind = lipsnet_g` or `lipsnet_l` needs "
         "`network.kind = ao`, which needs `env.kind = ao`.\n\n"
         "The presets of `configs/ao/` (`v5`, `v50`, `v500`: the thesis's dynamic 5, 50 and 500 m/s runs; "
         "`quasi_static_dr0_2`, `quasi_static_dr0_5`: frozen screens at D/r0 = 2 and 5), each as `ppo`, `sapps`, "
         "`caps`, `lipsnet_g` and `lipsnet_l`, write out the values of docs/reference-code.md R§5.2.\n";
  out << own_registry().reference_tables(TrainConfig{});
  return out.str();
}

}  // namespace sapps
