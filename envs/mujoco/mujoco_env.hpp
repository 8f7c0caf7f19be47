#pragma once
// The MuJoCo locomotion tasks with Gymnasium v4 semantics (docs/reference-code.md M§): one env's mjData
// over a shared MujocoModel. This class holds the mechanics every task shares (ctrl, frame skip,
// mj_rnePostConstraint, the step limit, reset with mj_resetData + noise + mj_forward); each task
// adds its observation, reward, health rule and reset noise (mujoco_tasks.cpp).
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <mujoco/mujoco.h>

#include "core/rng.hpp"
#include "envs/env.hpp"
#include "envs/mujoco/mujoco_config.hpp"
#include "envs/mujoco/mujoco_model.hpp"

namespace sapps {

class MujocoEnv : public Env {
 public:
  // Env `index` of a vector env built from `seed`: its random stream is (seed, index). The model
  // must have been loaded for config.task. Randomness comes from sapps::Rng, so resets match
  // Gymnasium's in distribution and draw order, not NumPy's PCG64 values bit for bit.
  static std::unique_ptr<MujocoEnv> create(std::shared_ptr<const MujocoModel> model, const MujocoConfig& config,
                                           int index = 0, uint64_t seed = 0);
  // Loads the model of config.task (mujoco_model_path) and builds one env.
  static std::unique_ptr<MujocoEnv> create(const MujocoConfig& config, int index = 0, uint64_t seed = 0);
  ~MujocoEnv() override;
  MujocoEnv(const MujocoEnv&) = delete;
  MujocoEnv& operator=(const MujocoEnv&) = delete;

  const Box& observation_space() const override { return obs_space_; }
  const Box& action_space() const override { return action_space_; }
  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) override;
  void step(const std::vector<double>& action, Transition& out) override;

  // Gymnasium's set_state: writes qpos (nq) and qvel (nv), then mj_forward.
  void set_state(const std::vector<double>& qpos, const std::vector<double>& qvel);
  // The observation of the current state.
  void observe(std::vector<double>& obs) const;
  // The task's health rule on the current state (true for tasks that never terminate).
  virtual bool healthy() const { return true; }

  const mjModel* model() const { return model_->get(); }
  const mjData* data() const { return data_; }
  // Direct access for controllers and tests that write states mj_forward would reject (NaN).
  mjData* mutable_data() { return data_; }
  const MujocoConfig& config() const { return config_; }
  double dt() const { return model()->opt.timestep * config_.frame_skip; }
  int episode_step() const { return episode_step_; }

 protected:
  MujocoEnv(std::shared_ptr<const MujocoModel> model, const MujocoConfig& config, int index, uint64_t seed,
            int obs_dim);

  // The per-task part. Reset: qpos holds qpos0 and qvel zeros; add the noise from rng_.
  virtual void add_reset_noise(std::vector<double>& qpos, std::vector<double>& qvel) = 0;
  virtual void write_observation(double* obs) const = 0;
  // Before the simulation: read what the reward compares against.
  virtual void before_step(const std::vector<double>& action) = 0;
  // After mj_step x frame_skip and mj_rnePostConstraint: reward, terminated, info.
  virtual void after_step(const std::vector<double>& action, Transition& out) = 0;

  // ctrl_cost_weight · ‖a‖² on the raw action.
  double ctrl_cost(const std::vector<double>& action) const;
  // Gymnasium v4: the healthy term is paid whenever terminate_when_unhealthy is set, even on the
  // terminating step; only without it does it depend on health.
  double healthy_reward() const;
  bool terminated() const { return config_.terminate_when_unhealthy && !healthy(); }

  std::shared_ptr<const MujocoModel> model_;
  MujocoConfig config_;
  int index_;
  mjData* data_;
  Rng rng_;
  Box obs_space_, action_space_;
  int episode_step_ = 0;
};

}  // namespace sapps
