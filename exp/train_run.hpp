#pragma once
// A training run from a TrainConfig, for every env kind (AO, MuJoCo, quadcopter, plant) and algorithm
// (PPO, SAC, DDPG, TD3): the training envs (for AO one shared optical system, frame-stacked), the
// test envs (seeded eval.seed_offset apart from training, 0 meaning the training envs' own screens;
// the same episodes at every evaluation), per-epoch logs (CSV and JSONL in the output folder, trimmed
// back to the checkpoint on --resume), and the final summary JSON. Also evaluation of a saved
// checkpoint, and the classical controllers on the same test screens.
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exp/train_config.hpp"
#include "rl/ppo.hpp"

namespace sapps {

// The PPO settings of a config.
PpoRun make_ppo_run(const TrainConfig& c, uint64_t seed);
// The [offpolicy] section (and the regulariser, run length, seed) as rl/offpolicy.hpp's run.
struct OffPolicyRun;
OffPolicyRun make_offpolicy_run(const TrainConfig& c, uint64_t seed);

// Trains; writes out_dir/{config.toml, metrics.csv, metrics.jsonl, checkpoint.pt, replay.bin}.
// Returns the summary: test_coupling_mean, test_action_fluctuation, test_return, test_sm, steps,
// wall_s, steps_per_s, epochs, seed, resumed_from_epoch. `progress` gets status text; tty selects a
// rewritten progress line rather than one line per epoch. A new PPO run with init_from set starts
// from that checkpoint's networks, optimiser state and return statistics (a fine-tune, or the next
// stage of a pipeline), with this run's own counters, seed and learning-rate schedule.
nlohmann::json run_training(const TrainConfig& c, uint64_t seed, const std::string& out_dir, bool resume,
                            std::ostream& progress, bool tty, const std::string& init_from = "");

// The seed of a run's test envs: apart from its training envs by eval.seed_offset.
uint64_t test_seed(const TrainConfig& c, uint64_t seed);

class TrainEnvs;
// Deterministic test episodes of a policy on the config's test envs (eval.episodes, or `episodes` if > 0),
// built from `envs` when given (a plant must be the training run's own). On a plant the episodes
// are flown one after another, episode e reset with the test seed + e.
EvalResult evaluate_policy(const TrainConfig& c, uint64_t seed, PolicyView& policy, int episodes = 0,
                           const TrainEnvs* envs = nullptr);

// The same test envs and steps driven by a classical controller ("flat", "shack-hartmann", ...).
EvalResult evaluate_controller(const TrainConfig& c, uint64_t seed, const std::string& controller, int episodes = 0);

// The configuration stored in a checkpoint, loaded and checked.
TrainConfig checkpoint_config(const std::string& checkpoint, const std::string& config_dir,
                              const std::vector<std::string>& overrides = {});

// `sapps eval`: loads the checkpoint and the config stored in it, and evaluates (episodes > 0
// overrides eval.episodes). `overrides` ("section.key=value") may change the test conditions, the
// eval.*, atmosphere.* and pass.* keys (other test screens: eval.seed_offset, atmosphere.screens;
// another wind or r0; a LEO pass); any other key is a ConfigError naming it. The JSON has the test metrics and the
// flat-mirror figures beside them, and the overrides.
// per_episode: each episode's coupling too, beside the flat mirror's, Shack–Hartmann's and the
// oracle's on the same screens, and a pass's windows (a coupling-against-elevation curve).
nlohmann::json evaluate_checkpoint(const std::string& checkpoint, int episodes, uint64_t seed,
                                   const std::string& config_dir, const std::vector<std::string>& overrides = {},
                                   bool per_episode = false);

nlohmann::json eval_json(const EvalResult& r);

}  // namespace sapps
