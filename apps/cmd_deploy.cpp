// sapps export / sapps bench policy / sapps run: a checkpoint's actor as a `.sapps` file, its
// latency on one core, and a fixed-rate control loop on an env (deploy/policy.hpp).
#include <algorithm>
#include <chrono>
#include <memory>

#include "apps/cli.hpp"
#include "core/error.hpp"
#include "core/rng.hpp"
#include "deploy/policy.hpp"
#include "exp/export_checkpoint.hpp"
#include "exp/policy_file_eval.hpp"
#include "exp/policy_loop.hpp"
#include "exp/train_config_io.hpp"

namespace sapps::cli {

namespace {

// Microseconds per action on observations drawn once from N(0, 1), the stack reset every 100 calls.
// p50/p99: act() after prepare() (the decision latency, observation in to action out); step_*: the
// two together (the compute per control period). With whole_step, no separate prepare(): act() alone
// does both, and p50/p99 are that.
nlohmann::json bench_policy(const std::string& file, int calls, int warmup, bool whole_step) {
  if (calls < 1) throw ConfigError("--calls", "must be >= 1");
  if (warmup < 0) throw ConfigError("--warmup", "must be >= 0");
  Policy policy = Policy::load(file);
  Rng rng(1, 0);
  std::vector<double> obs(size_t(policy.obs_dim()) * 100), action(size_t(policy.action_dim()));
  for (double& x : obs) x = rng.normal();
  std::vector<double> act_us, step_us;
  act_us.reserve(size_t(calls)), step_us.reserve(size_t(calls));
  using Clock = std::chrono::steady_clock;
  const auto us = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::micro>(b - a).count(); };
  for (int k = 0; k < warmup + calls; ++k) {
    if (k % 100 == 0) policy.reset();
    const double* o = obs.data() + size_t(k % 100) * size_t(policy.obs_dim());
    const auto t0 = Clock::now();
    if (!whole_step) policy.prepare();
    const auto t1 = Clock::now();
    policy.act(o, action.data());
    const auto t2 = Clock::now();
    if (k >= warmup) act_us.push_back(us(t1, t2)), step_us.push_back(us(t0, t2));
  }
  auto q = [](std::vector<double>& v, double p) {
    const size_t k = std::min(v.size() - 1, size_t(p * double(v.size())));
    std::nth_element(v.begin(), v.begin() + long(k), v.end());
    return v[k];
  };
  double mean = 0, worst = 0;
  for (double u : act_us) mean += u / double(act_us.size()), worst = std::max(worst, u);
  return {{"policy", file},
          {"calls", calls},
          {"prepared", !whole_step},
          {"p50_us", q(act_us, 0.5)},
          {"p99_us", q(act_us, 0.99)},
          {"mean_us", mean},
          {"max_us", worst},
          {"step_p50_us", q(step_us, 0.5)},
          {"step_p99_us", q(step_us, 0.99)},
          {"state_dim", policy.state_dim()},
          {"weight_bytes", policy.weight_bytes()}};
}

}  // namespace

void add_deploy_commands(CLI::App& app) {
  struct ExportOptions {
    std::string checkpoint, out, weights = "f32";
  };
  auto e = std::make_shared<ExportOptions>();
  auto* ex = app.add_subcommand("export", "write a checkpoint's actor as a .sapps policy (docs/policy-format.md)");
  ex->add_option("--checkpoint", e->checkpoint, "checkpoint.pt of a PPO run")->required();
  ex->add_option("--out", e->out, "the policy file to write")->required();
  ex->add_option("--weights", e->weights, "f32, or f16: weight matrices as float16 (half the bytes, float32 sums)")
      ->capture_default_str();
  ex->callback([e] { print_json(export_checkpoint(e->checkpoint, e->out, config_dir(), e->weights)); });

  struct EvalPolicyOptions {
    std::string policy, reference, config;
    std::vector<std::string> sets;
    int episodes = 0;
    long long seed = 0;
  };
  auto ep = std::make_shared<EvalPolicyOptions>();
  auto* evp = app.add_subcommand("eval-policy",
                                 "test episodes of a .sapps policy on a config's test screens (those of sapps eval), "
                                 "beside the flat mirror; with --reference, the action error and coupling against another policy");
  evp->add_option("--policy", ep->policy, "the .sapps file")->required();
  evp->add_option("--config", ep->config, "training config whose test envs it flies (e.g. ao/v50/sapps)")->required();
  evp->add_option("--set", ep->sets, "override a key: section.name=value (repeatable)");
  evp->add_option("--reference", ep->reference, "a second .sapps file to compare with (e.g. the f32 export)");
  evp->add_option("--episodes", ep->episodes, "test episodes (0: the config's eval.episodes)")->capture_default_str();
  evp->add_option("--seed", ep->seed, "the run's seed (test envs: seed + eval.seed_offset)")->capture_default_str();
  evp->callback([ep] {
    if (ep->seed < 0) throw ConfigError("--seed", "must be >= 0");
    print_json(evaluate_policy_file(ep->policy, ep->reference, load_train_config(ep->config, ep->sets, config_dir()),
                                    uint64_t(ep->seed), ep->episodes));
  });

  struct BenchOptions {
    std::string file;
    int calls = 100000, warmup = 2000;
    bool whole_step = false;
  };
  auto b = std::make_shared<BenchOptions>();
  CLI::App* bench = app.get_subcommand("bench");
  auto* bp = bench->add_subcommand("policy", "microseconds per deterministic action of a .sapps policy, one core");
  bp->add_option("policy", b->file, "the .sapps file")->required();
  bp->add_option("--calls", b->calls, "timed calls")->capture_default_str();
  bp->add_option("--warmup", b->warmup, "untimed calls first")->capture_default_str();
  bp->add_flag("--whole-step", b->whole_step, "time act() alone, doing prepare()'s share too (no slack used)");
  bp->callback([b] { print_json(bench_policy(b->file, b->calls, b->warmup, b->whole_step)); });

  struct RunOptions {
    std::string policy, config;
    std::vector<std::string> sets;
    PolicyLoopOptions loop;
    long long seed = 0;
  };
  auto r = std::make_shared<RunOptions>();
  auto* run = app.add_subcommand("run", "close the loop: a .sapps policy on a config's env at a fixed rate");
  run->add_option("--policy", r->policy, "the .sapps file")->required();
  run->add_option("--config", r->config, "training config whose env the policy drives (e.g. ao/v50/sapps)")->required();
  run->add_option("--set", r->sets, "override a key: section.name=value (repeatable)");
  run->add_option("--rate-hz", r->loop.rate_hz, "control periods per second")->capture_default_str();
  run->add_option("--steps", r->loop.steps, "periods to run")->capture_default_str();
  run->add_option("--seed", r->seed, "env seed")->capture_default_str();
  run->callback([r] {
    if (r->seed < 0) throw ConfigError("--seed", "must be >= 0");
    r->loop.seed = uint64_t(r->seed);
    print_json(run_policy_loop(r->policy, load_train_config(r->config, r->sets, config_dir()), r->loop));
  });
}

}  // namespace sapps::cli
