#pragma once
// PPO with the smoothness terms (SAPPS, CAPS, LipsNet) over a VectorEnv, as the thesis's
// experiments ran it (R§5.1). Torch-free interface: exp/ and apps/ include only this.
//
// Checkpoints and resume: every `checkpoint_every_epochs` epochs (and at the end) the networks,
// the optimiser, the return statistics, the random streams and the counters are written atomically
// to out_dir/checkpoint.pt. The envs' states are not serialised: every action sent to the training
// envs is appended to out_dir/replay.bin, and a resumed run re-creates the envs from the seed and
// replays the actions up to the checkpoint (the simulator is a small part of a run), then checks the
// replayed observations against those saved in the checkpoint bit for bit. A resumed run therefore
// ends exactly as an uninterrupted one.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "envs/vector_env.hpp"
#include "rl/ppo_config.hpp"

namespace sapps {

struct PpoRun {
  NetworkConfig network;
  PpoConfig ppo;
  RegulariserConfig regulariser;
  SappsConfig sapps;
  CapsConfig caps;
  LipsNetConfig lipsnet;
  int64_t total_steps = 0;
  int64_t steps_per_epoch = 0;
  int checkpoint_every_epochs = 10;
  int eval_every_epochs = 1;
  uint64_t seed = 0;
  // BLAS threads of the returns and the gradient steps (the env threads are idle then); the collect
  // and evaluation use one. The same value gives the same results; 1 and 2 differ in the last bits.
  int learner_threads = 1;
  // State layout: stack > 0 for the AO frame stack [stack × frame_obs_dim, stack × action_dim].
  int stack = 0, frame_obs_dim = 0;
  std::string out_dir;  // "" = no checkpoints (tests)
  bool resume = false;
  // A new run starts from this checkpoint's networks, Adam state and return statistics ("" = fresh);
  // its counters, random streams and learning-rate schedule are its own. Ignored on resume.
  std::string init_from;
  // The evaluator steps the training envs' own plant (env.kind = plant): reset them after each
  // evaluation.
  bool reset_after_eval = false;
  std::string config_toml;  // the full configuration, stored in the checkpoint for `sapps eval`
};

// The deterministic policy a = μ(s) (before the env's clip), for evaluation.
class PolicyView {
 public:
  virtual ~PolicyView() = default;
  // states: n × state_dim row-major; actions: n × action_dim.
  virtual void mean_actions(const std::vector<double>& states, int n, std::vector<double>& actions) = 0;
};

struct EvalResult {
  double coupling_mean = 0;        // mean over test steps of info "coupling" (NaN if the env has none)
  double return_mean = 0;          // mean episode return
  double action_fluctuation = 0;   // mean ‖a_t − a_{t−1}‖ of the executed (clipped) actions
  double smoothness_sm = 0;        // FFT measure Sm of the executed actions, mean over action dimensions
  int episodes = 0;
  std::vector<double> episode_couplings;  // each episode's mean coupling (test env i = episode i)
};
using Evaluator = std::function<EvalResult(PolicyView&)>;

// One record per epoch (epoch, steps, losses, test metrics, steps/s, ...), as JSON.
using EpochSink = std::function<void(const nlohmann::json&)>;

struct TrainSummary {
  EvalResult last_eval;
  int64_t steps = 0;
  int epochs = 0;
  double wall_s = 0;        // this process's training time (a resumed run counts only its part)
  double steps_per_s = 0;
  int resumed_from_epoch = -1;
};

// Trains on `envs` (their reset and every step happen here). `evaluate` runs at epoch 0 (unless
// resumed) and every eval_every_epochs. `progress` gets a one-line status after every collect.
TrainSummary train_ppo(const PpoRun& run, VectorEnv& envs, const Evaluator& evaluate, const EpochSink& on_epoch,
                       const std::function<void(int64_t steps, int64_t total, double steps_per_s)>& progress = {});

// A trained policy loaded from a checkpoint (its networks and the configuration stored in it).
class LoadedPolicy : public PolicyView {
 public:
  static std::unique_ptr<LoadedPolicy> load(const std::string& checkpoint_path, int state_dim, int action_dim,
                                            const PpoRun& run);
  // The TOML configuration saved in a checkpoint (to rebuild its env).
  static std::string stored_config(const std::string& checkpoint_path);
  // How far the run of a checkpoint had got: env steps and completed epochs.
  struct Progress {
    int64_t steps = 0;
    int epoch = 0;
  };
  static Progress stored_progress(const std::string& checkpoint_path);
  virtual ~LoadedPolicy() = default;
};

// Batch-1 (or batch-n) actor inference time through LibTorch, for the benchmarks: μ(s) with
// c10::InferenceMode. Returns microseconds per call (median of `calls`).
double time_actor_inference_us(const PpoRun& run, int state_dim, int action_dim, int batch, int calls);

}  // namespace sapps
