#include "envs/vector_env.hpp"

#include <algorithm>
#include <exception>

#include "core/error.hpp"
#include "envs/plant/plant_link.hpp"

namespace sapps {

VectorEnv::VectorEnv(std::vector<std::unique_ptr<Env>> envs, int num_threads)
    : envs_(std::move(envs)), pool_(num_threads) {
  if (envs_.empty()) throw InputError("vector env: no envs");
  obs_dim_ = envs_[0]->observation_space().size();
  act_dim_ = envs_[0]->action_space().size();
  for (const auto& e : envs_)
    if (e->observation_space().size() != obs_dim_ || e->action_space().size() != act_dim_)
      throw InputError("vector env: all envs must have the same spaces");
}

namespace {

// The first env's error, with its index, as the type it was thrown with (a plant failure stays a
// PlantError, a bad file a FileError, ...).
void rethrow_first(const std::vector<std::exception_ptr>& errors) {
  for (size_t i = 0; i < errors.size(); ++i) {
    if (!errors[i]) continue;
    const std::string at = "env " + std::to_string(i) + ": ";
    try {
      std::rethrow_exception(errors[i]);
    } catch (const PlantError& e) {
      throw PlantError(at + e.what());
    } catch (const InputError& e) {
      throw InputError(at + e.what());
    } catch (const FileError& e) {
      throw FileError(at + e.what());
    } catch (const std::exception& e) {
      throw Error(at + e.what());
    }
  }
}

}  // namespace

void VectorEnv::reset(std::optional<uint64_t> seed, std::vector<double>& obs, std::vector<Info>& infos) {
  const int n = size();
  obs.assign(size_t(n) * obs_dim_, 0.0);
  infos.assign(n, Info());
  std::vector<std::exception_ptr> errors(n);
  pool_.parallel_for(n, [&](int i) {
    try {
      std::vector<double> o;
      envs_[i]->reset(seed, o, infos[i]);
      std::copy(o.begin(), o.end(), obs.begin() + size_t(i) * obs_dim_);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  rethrow_first(errors);
}

void VectorEnv::step(const std::vector<double>& actions, VectorStep& out) {
  const int n = size();
  if (actions.size() != size_t(n) * act_dim_)
    throw InputError("vector env: " + std::to_string(actions.size()) + " action values, expected " +
                     std::to_string(n) + " x " + std::to_string(act_dim_));
  // Validate every action before any env moves, so a bad row leaves all envs untouched.
  for (int i = 0; i < n; ++i) {
    std::vector<double> a(actions.begin() + size_t(i) * act_dim_, actions.begin() + size_t(i + 1) * act_dim_);
    try {
      check_action(a, size_t(act_dim_));
    } catch (const InputError& e) {
      throw InputError("env " + std::to_string(i) + ": " + e.what());
    }
  }
  out.obs.assign(size_t(n) * obs_dim_, 0.0);
  out.rewards.assign(n, 0.0);
  out.terminated.assign(n, 0);
  out.truncated.assign(n, 0);
  out.final_obs.assign(n, {});
  out.infos.resize(n);
  std::vector<std::exception_ptr> errors(n);
  pool_.parallel_for(n, [&](int i) {
    try {
      thread_local Transition t;
      t.info.clear();  // the thread's last env may have been another kind, with other keys
      std::vector<double> a(actions.begin() + size_t(i) * act_dim_, actions.begin() + size_t(i + 1) * act_dim_);
      envs_[i]->step(a, t);
      out.rewards[i] = t.reward;
      out.terminated[i] = t.terminated;
      out.truncated[i] = t.truncated;
      out.infos[i] = t.info;
      if (t.terminated || t.truncated) {
        out.final_obs[i] = t.obs;
        Info reset_info;
        envs_[i]->reset(std::nullopt, t.obs, reset_info);
      }
      std::copy(t.obs.begin(), t.obs.end(), out.obs.begin() + size_t(i) * obs_dim_);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  rethrow_first(errors);
}

}  // namespace sapps
