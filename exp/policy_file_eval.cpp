#include "exp/policy_file_eval.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "deploy/policy.hpp"
#include "exp/task_config.hpp"
#include "exp/train_envs.hpp"
#include "exp/train_run.hpp"

namespace sapps {

namespace {

struct EpisodeSums {
  double coupling = 0, reward = 0;
  int steps = 0;
  bool has_coupling = false;
};

void check_fits(const Policy& p, const Env& env, const std::string& file) {
  if (env.observation_space().size() != p.obs_dim() || env.action_space().size() != p.action_dim())
    throw InputError(file + ": the policy reads " + std::to_string(p.obs_dim()) + " observations and acts on " +
                     std::to_string(p.action_dim()) + "; this env has " + std::to_string(env.observation_space().size()) +
                     " and " + std::to_string(env.action_space().size()));
}

// One deterministic episode of `driver` on `env` (reset with `seed`); `shadow`, when given, acts on
// the same observations and its distance to the driver's actions is accumulated.
EpisodeSums fly(Policy& driver, Env& env, uint64_t seed, Policy* shadow, double& err_max, double& err_sum, double& mu_err_max,
                int64_t& compared) {
  std::vector<double> obs, a(size_t(driver.action_dim())), b(a.size());
  Info info;
  env.reset(seed, obs, info);
  driver.reset();
  if (shadow) shadow->reset();
  EpisodeSums sums;
  Transition t;
  do {
    driver.act(obs.data(), a.data());
    if (shadow) {
      shadow->act(obs.data(), b.data());
      for (size_t j = 0; j < a.size(); ++j) {
        const double e = std::fabs(a[j] - b[j]);
        err_max = std::max(err_max, e), err_sum += e, ++compared;
        mu_err_max = std::max(mu_err_max, double(std::fabs(driver.mean()[j] - shadow->mean()[j])));
      }
    }
    env.step(a, t);
    obs = t.obs;
    sums.reward += t.reward, ++sums.steps;
    if (t.info.has("coupling")) sums.coupling += t.info.get("coupling"), sums.has_coupling = true;
  } while (!t.terminated && !t.truncated);
  return sums;
}

struct Totals {
  double coupling = 0, reward = 0;
  int64_t steps = 0;
  bool has_coupling = false;
  void add(const EpisodeSums& s) {
    coupling += s.coupling, reward += s.reward, steps += s.steps, has_coupling = has_coupling || s.has_coupling;
  }
  nlohmann::json json(int episodes) const {
    return {{"coupling_mean", has_coupling && steps > 0 ? nlohmann::json(coupling / double(steps)) : nlohmann::json(nullptr)},
            {"return_mean", reward / double(std::max(1, episodes))}};
  }
};

}  // namespace

nlohmann::json evaluate_policy_file(const std::string& policy_file, const std::string& reference_file, const TrainConfig& c,
                                    uint64_t seed, int episodes) {
  if (episodes < 0) throw ConfigError("--episodes", "must be >= 0");
  const int n = episodes > 0 ? episodes : c.eval.episodes;
  const TrainEnvs envs(c);
  if (envs.is_single_env()) throw InputError("eval-policy runs simulated envs; a plant is flown with `sapps run`");
  Policy policy = Policy::load(policy_file);
  std::optional<Policy> reference, shadow;
  if (!reference_file.empty()) reference.emplace(Policy::load(reference_file)), shadow.emplace(Policy::load(policy_file));
  const uint64_t ts = test_seed(c, seed);
  Totals own, ref;
  double err_max = 0, err_sum = 0, mu_err_max = 0, unused = 0;
  int64_t compared = 0, none = 0;
  for (int e = 0; e < n; ++e) {
    const std::unique_ptr<Env> env = envs.make_unstacked(e, ts);
    check_fits(policy, *env, policy_file);
    own.add(fly(policy, *env, ts, nullptr, unused, unused, unused, none));
    if (reference) {
      const std::unique_ptr<Env> again = envs.make_unstacked(e, ts);
      check_fits(*reference, *again, reference_file);
      ref.add(fly(*reference, *again, ts, &*shadow, err_max, err_sum, mu_err_max, compared));
    }
  }
  nlohmann::json j = own.json(n);
  j["policy"] = policy_file;
  j["episodes"] = n;
  j["steps"] = own.steps;
  if (task_config(c.env.kind).is_ao()) j["flat_coupling_mean"] = eval_json(evaluate_controller(c, seed, "flat", n))["coupling_mean"];
  if (reference) {
    nlohmann::json r = ref.json(n);
    r["policy"] = reference_file;
    j["reference"] = r;
    if (own.has_coupling && ref.has_coupling)
      j["coupling_difference_points"] = 100.0 * (own.coupling / double(own.steps) - ref.coupling / double(ref.steps));
    j["action_error_max"] = err_max;
    j["action_error_mean"] = compared > 0 ? err_sum / double(compared) : 0.0;
    j["mean_error_max"] = mu_err_max;
  }
  return j;
}

}  // namespace sapps
