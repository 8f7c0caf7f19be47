#pragma once
// Everything a training run reads: the env (an AO preset plus its keys, a MuJoCo task, the quadcopter
// hover task, or an external plant), the networks, PPO or the off-policy algorithms and the smoothness
// terms, run length and threads, evaluation. Plain data; exp/train_config_io.hpp loads it from TOML
// (the presets of configs/) with `--set` overrides and range checks.
#include <cstdint>
#include <string>

#include "core/typed_store.hpp"
#include "envs/ao/ao_config.hpp"
#include "envs/mujoco/mujoco_config.hpp"
#include "envs/quadcopter/quadcopter_config.hpp"
#include "rl/imitation_config.hpp"
#include "rl/offpolicy_config.hpp"
#include "rl/ppo_config.hpp"

namespace sapps {

struct TrainConfig {
  struct Env {
    std::string kind = "ao";          // ao: the WSL-AO env (frame-stacked); mujoco: a MuJoCo task; quadcopter: the hover task;
                                      // plant: an external plant over the plant protocol (docs/plant-protocol.md)
    std::string preset = "thesis";    // ao: the preset the [sim], [atmosphere], ... sections of this file override
    int stack = 7;                    // ao: frame stack k of observations and actions (R§4.1)
  } env;
  AoConfig ao;                        // env.kind = ao: the env's own keys (sections sim, atmosphere, dm, ...)
  MujocoConfig mujoco;                // env.kind = mujoco: the [mujoco] section
  QuadcopterConfig quadcopter;        // env.kind = quadcopter: the [quadcopter] section
  TypedStore tasks;                   // the sections of tasks added through exp/task_registry.cpp ([toy])
  // env.kind = plant: where the plant is (a command sapps starts, or a TCP address) and how long each
  // reply may take. The plant announces its spaces; it is one env, and test episodes fly one by one.
  struct Plant {
    std::string command;              // argv split at spaces; "{tools}" = sapps's tools/ folder; "" = TCP
    std::string host = "127.0.0.1";
    int port = 0;                     // TCP port when command is ""
    double connect_timeout = 10.0;    // s
    double hello_timeout = 10.0;      // s, the handshake (a bridge may be opening its radio)
    double reset_timeout = 30.0;      // s, a hardware reset takes off (≈ 4 s in the thesis)
    double step_timeout = 1.0;        // s, a 10 Hz plant answers after ≈ 0.1 s
    double stop_timeout = 10.0;       // s, the stop is acknowledged after landing (≈ 3 s)
  } plant;
  NetworkConfig network;
  PpoConfig ppo;
  RegulariserConfig regulariser;
  SappsConfig sapps;
  CapsConfig caps;
  LipsNetConfig lipsnet;
  // The off-policy algorithms (train.algorithm = sac | td3 | ddpg; rl/offpolicy.hpp), CleanRL's defaults.
  OffPolicyConfig offpolicy;
  // Teacher–student training (train.algorithm = imitation; rl/imitation.hpp).
  ImitationConfig imitation;

  struct Train {
    std::string algorithm = "ppo";    // ppo | sac | td3 | ddpg | imitation
    int64_t total_steps = 3'840'000;  // env steps (1200 epochs × 3200 in the thesis)
    int64_t steps_per_epoch = 3200;
    int envs = 50;                    // training envs
    int threads = 1;                  // env stepping threads
    int learner_threads = 1;          // BLAS threads of the gradient steps (torch's own pool stays at one)
    int checkpoint_every_epochs = 10;
  } train;
  struct Eval {
    int episodes = 50;                // deterministic test episodes per evaluation, one per test env
    int every_epochs = 1;
    uint64_t seed_offset = 1'000'000'007;  // test envs are seeded with seed + offset: apart from training
  } eval;
};

}  // namespace sapps
