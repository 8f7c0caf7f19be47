// PPO as the thesis's experiments ran it (Tianshou 0.5.1 semantics, R§5.1), with the SAPPS,
// CAPS and LipsNet terms. Read top to bottom: set-up, collect, returns (GAE), learn, epoch
// bookkeeping, checkpoints.
#include "rl/ppo.hpp"

#include <c10/core/InferenceMode.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <tuple>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/rng.hpp"
#include "core/thread_pool.hpp"
#include "rl/adam.hpp"
#include "rl/epoch_log.hpp"
#include "rl/gae.hpp"
#include "rl/learner_shards.hpp"
#include "rl/networks.hpp"
#include "rl/regularisers.hpp"
#include "rl/replay_log.hpp"
#include "rl/running_mean_std.hpp"
#include "rl/torch_util.hpp"

namespace sapps {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kLog2Pi = 1.8378770664093453;

// Σ over action dimensions of log N(a; μ, σ²) (the reference's Independent(Normal, 1)).
torch::Tensor log_prob(const torch::Tensor& a, const torch::Tensor& mu, const torch::Tensor& log_std) {
  const torch::Tensor z = (a - mu) * torch::exp(-log_std);
  return (-0.5 * z * z - log_std - 0.5 * kLog2Pi).sum(1);
}

StateLayout layout_of(const PpoRun& run, int state_dim, int action_dim) {
  StateLayout l;
  l.state_dim = state_dim;
  if (run.stack > 0) {
    l.stack = run.stack;
    l.obs_dim = run.frame_obs_dim;
    l.act_dim = action_dim;
    if (run.stack * (run.frame_obs_dim + action_dim) != state_dim)
      throw InputError("ppo: state of " + std::to_string(state_dim) + " values is not stack " +
                       std::to_string(run.stack) + " x (obs " + std::to_string(run.frame_obs_dim) + " + action " +
                       std::to_string(action_dim) + ")");
  }
  return l;
}

void set_torch_threads() { use_blas_threads(1); }

// A learner shard's loss (its terms weighted by its shares of the minibatch's actor and critic rows)
// and its terms (unweighted means over its rows), for the logs.
struct ShardLoss {
  torch::Tensor loss, clip, vf, entropy, reg, k;  // undefined where the shard has no rows of that network
  torch::Tensor mu, mu_next;  // detached μ(s), μ(s′) of the shard's actor rows, for the reference's fluctuation measure
  double actor_weight = 1, critic_weight = 1;
};

// The reference's "action fluctuation" (R§6.1, Table 6.7's column): over a minibatch, the mean of
// ‖ã′ − ã‖ with ã ~ π(·|s), ã′ ~ π(·|s′) freshly sampled from the current policy (the sampling noise
// included: about σ√(2d)). Its own random stream per minibatch, so training draws nothing for it.
double sampled_action_fluctuation(const torch::Tensor& mu, const torch::Tensor& mu_next, const torch::Tensor& log_std,
                                  uint64_t seed, uint64_t stream) {
  const torch::Tensor a = mu.contiguous(), b = mu_next.contiguous(), sigma = log_std.detach().exp().contiguous();
  const int64_t n = a.size(0), d = a.size(1);
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  const float* ps = sigma.data_ptr<float>();
  Rng rng(seed, stream);
  double sum = 0;
  for (int64_t i = 0; i < n; ++i) {
    double sq = 0;
    for (int64_t j = 0; j < d; ++j) {
      const double diff = double(pb[i * d + j]) - double(pa[i * d + j]) + double(ps[j]) * (rng.normal() - rng.normal());
      sq += diff * diff;
    }
    sum += std::sqrt(sq);
  }
  return n > 0 ? sum / double(n) : 0.0;
}

// Adam groups: the policy (and, without ppo.value_lr, the critic), LipsNet's K at its own learning
// rate, and the critic at ppo.value_lr when that is set (the reference QC's separate value Adam).
struct OptimiserGroups {
  int k = -1, value = -1;  // group indices; -1 = not a group of their own
};

bool is_one_of(const torch::Tensor& p, const std::vector<torch::Tensor>& set) {
  for (const auto& q : set)
    if (p.is_same(q)) return true;
  return false;
}

std::unique_ptr<Adam> make_optimiser(ActorCritic& model, const PpoRun& run, OptimiserGroups& ids) {
  std::vector<torch::Tensor> critic;
  if (run.ppo.value_lr > 0) {
    critic = model->critic->parameters();
    for (const auto& p : model->v->parameters()) critic.push_back(p);
  }
  std::vector<Adam::Group> groups(1);
  groups[0].lr = run.ppo.lr;
  for (const auto& p : model->other_parameters())
    if (!is_one_of(p, critic)) groups[0].params.push_back(p);
  const auto ks = model->k_parameters();
  if (!ks.empty()) {
    ids.k = int(groups.size());
    groups.push_back({ks, run.lipsnet.lr_k});
  }
  if (!critic.empty()) {
    ids.value = int(groups.size());
    groups.push_back({critic, run.ppo.value_lr});
  }
  return std::make_unique<Adam>(std::move(groups));
}

// Linear decay to zero over the run (ppo.lr_decay), after `updates` of `total` collects.
void set_learning_rates(Adam& opt, const PpoRun& run, const OptimiserGroups& ids, int64_t updates, int64_t total) {
  const double scale = std::max(0.0, 1.0 - double(updates) / double(total));
  opt.set_lr(0, run.ppo.lr * scale);
  if (ids.k >= 0) opt.set_lr(size_t(ids.k), run.lipsnet.lr_k * scale);
  if (ids.value >= 0) opt.set_lr(size_t(ids.value), run.ppo.value_lr * scale);
}

// ---- checkpoint helpers ----
torch::Tensor i64(int64_t v) { return torch::tensor({v}, torch::kInt64); }
torch::Tensor f64s(const std::vector<double>& v) {
  return torch::from_blob(const_cast<double*>(v.data()), {int64_t(v.size())}, torch::kFloat64).clone();
}
std::vector<double> read_f64s(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous().to(torch::kFloat64);
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}
torch::Tensor rng_tensor(const Rng& rng) {
  const Rng::State s = rng.state();
  torch::Tensor t = torch::empty({6}, torch::kInt64);
  auto* p = t.data_ptr<int64_t>();
  for (int i = 0; i < 4; ++i) p[i] = int64_t(s.s[i]);
  p[4] = s.has_spare;
  std::memcpy(&p[5], &s.spare, sizeof(double));
  return t;
}
void restore_rng(Rng& rng, const torch::Tensor& t) {
  const auto* p = t.contiguous().data_ptr<int64_t>();
  Rng::State s;
  for (int i = 0; i < 4; ++i) s.s[i] = uint64_t(p[i]);
  s.has_spare = p[4] != 0;
  std::memcpy(&s.spare, &p[5], sizeof(double));
  rng.set_state(s);
}
int64_t read_i64(torch::serialize::InputArchive& in, const std::string& key) {
  torch::Tensor t;
  in.read(key, t);
  return t.item<int64_t>();
}

class ModelPolicy : public PolicyView {
 public:
  explicit ModelPolicy(ActorCritic m) : model_(std::move(m)) {}
  void mean_actions(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    c10::InferenceMode guard;
    const int64_t sd = int64_t(states.size()) / n;
    const torch::Tensor mu = model_->mean(float_tensor(states, n, sd)).to(torch::kFloat64).contiguous();
    actions.assign(mu.data_ptr<double>(), mu.data_ptr<double>() + mu.numel());
  }
  ActorCritic& model() { return model_; }

 private:
  ActorCritic model_;
};

}  // namespace

// PpoRun::init_from: the networks, the Adam state and the return statistics of another run's
// checkpoint, which must have the same state and action sizes and the same networks.
void start_from(const std::string& path, int S, int A, ActorCritic& model, Adam& optimiser, RunningMeanStd& ret_rms,
                const PpoRun& run) {
  torch::serialize::InputArchive in;
  load_verified_archive(in, path);
  torch::Tensor layout;
  in.read("layout", layout);
  const int64_t s0 = layout[0].item<int64_t>(), a0 = layout[1].item<int64_t>();
  if (s0 != S || a0 != A)
    throw FileError(path + ": its policy reads " + std::to_string(s0) + " state values and acts on " + std::to_string(a0) +
                    "; this env has " + std::to_string(S) + " and " + std::to_string(A) + " (--init-from)");
  torch::serialize::InputArchive m, o;
  in.read("model", m);
  try {
    model->load(m);
  } catch (const c10::Error&) {
    throw FileError(path + ": its networks differ from this config's [network] / [regulariser] (--init-from)");
  }
  torch::Tensor marker;  // the same tensors, another forward: load() does not see a marker it was not asked for
  if (m.try_read("mean_offset_last_action", marker, /*is_buffer=*/true) != model->has_mean_offset())
    throw FileError(path + ": its actor's network.mean_offset differs from this config's (--init-from)");
  torch::Tensor sizes;
  const std::vector<int64_t> want = optimiser.group_sizes();
  const bool same_groups = in.try_read("optimiser_groups", sizes) && sizes.numel() == int64_t(want.size()) &&
                           std::equal(want.begin(), want.end(), sizes.data_ptr<int64_t>());
  in.read("optimiser", o);
  try {
    if (!same_groups) throw std::runtime_error("parameter groups differ");
    optimiser.load(o);
  } catch (const std::exception&) {
    throw FileError(path + ": its optimiser state does not fit this run's parameter groups (ppo.value_lr, LipsNet's K) "
                           "(--init-from)");
  }
  torch::Tensor r;
  in.read("ret_rms", r);
  const auto v = read_f64s(r);
  ret_rms.mean = v[0], ret_rms.var = v[1], ret_rms.count = v[2];
  if (run.ppo.reset_log_std) {
    torch::NoGradGuard no_grad;
    model->log_std.fill_(run.network.log_std_init);
  }
}

TrainSummary train_ppo(const PpoRun& run, VectorEnv& envs, const Evaluator& evaluate, const EpochSink& on_epoch,
                       const std::function<void(int64_t, int64_t, double)>& progress) {
  const auto t_start = Clock::now();
  set_torch_threads();
  torch::manual_seed(run.seed);  // network initialisation only; every later draw comes from `rng`

  const int N = envs.size();
  const int S = envs.observation_space().size();
  const int A = envs.action_space().size();
  const PpoConfig& P = run.ppo;
  if (P.steps_per_collect % N != 0)
    throw InputError("ppo: steps_per_collect " + std::to_string(P.steps_per_collect) + " is not a multiple of " +
                     std::to_string(N) + " envs");
  const int T = P.steps_per_collect / N;
  const int B = T * N;
  const StateLayout layout = layout_of(run, S, A);
  const std::vector<double>& low = envs.action_space().low;
  const std::vector<double>& high = envs.action_space().high;

  auto model = ActorCritic(run.network, run.regulariser, run.lipsnet, layout, A);
  OptimiserGroups groups;
  auto optimiser = make_optimiser(model, run, groups);
  ModelPolicy policy(model);
  Rng rng(run.seed, 0x9907);  // sampling, minibatch order, regulariser noise
  RunningMeanStd ret_rms;

  const bool sapps = run.regulariser.kind == "sapps", caps = run.regulariser.kind == "caps";
  const bool lipsnet = run.regulariser.kind == "lipsnet_g" || run.regulariser.kind == "lipsnet_l";
  // Learner shards (train.learner_threads): each minibatch's rows in that many contiguous parts, each
  // part's forward and backward on its own core, with single-threaded BLAS (two BLAS threads on
  // 128-row products gave only 1.14-1.3x). LipsNet's K comes back from each shard's own forward.
  const int n_shards = std::max(1, run.learner_threads);
  // The work of one actor row against one critic row, for cutting minibatches into equal shards:
  // the rows per sample of the actor's pass (μ(s′) and μ(s̄) too), the extra no-grad μ(s′) pass of the
  // fluctuation measure where the loss has none (about a third of a forward and backward), and
  // LipsNet's Jacobian norm (about 8 actor rows' work in bench_learner's LipsNet step).
  const double actor_cost = (sapps ? 2.0 : caps ? 3.0 : 4.0 / 3.0) * (lipsnet ? 8.0 : 1.0);
  const std::unique_ptr<ThreadPool> learner_pool = n_shards > 1 ? std::make_unique<ThreadPool>(n_shards) : nullptr;
  // μ of many states outside the loss (the rollout's, the old log-probabilities'): with learner
  // shards, their rows in parts on the shards' threads (LipsNet's Jacobian norm is per row).
  auto means_without_grad = [&](const torch::Tensor& states) {
    const int64_t n = states.size(0);
    if (n_shards == 1 || n < 2 * n_shards) {
      torch::NoGradGuard ng;
      return model->mean(states).contiguous();
    }
    std::vector<torch::Tensor> parts(static_cast<size_t>(n_shards));
    learner_pool->parallel_for(n_shards, [&](int h) {
      at::set_num_threads(1);
      torch::NoGradGuard ng;
      const int64_t r0 = n * h / n_shards, r1 = n * (h + 1) / n_shards;
      parts[size_t(h)] = model->mean(states.narrow(0, r0, r1 - r0));
    });
    return torch::cat(parts).contiguous();
  };
  const std::vector<torch::Tensor> trainable = model->parameters();
  const int64_t collects_total = (run.total_steps + B - 1) / B;

  // ---- state of the run (all of it goes into a checkpoint) ----
  std::vector<double> obs;
  std::vector<Info> infos;
  int64_t steps = 0, updates = 0;
  int epoch = 0;
  std::vector<double> episode_return(N, 0.0);
  TrainSummary summary;

  const std::string ckpt_path = run.out_dir.empty() ? "" : run.out_dir + "/checkpoint.pt";
  const std::string replay_path = run.out_dir.empty() ? "" : run.out_dir + "/replay.bin";
  ReplayLog replay;

  envs.reset(run.seed, obs, infos);
  if (run.resume && !ckpt_path.empty() && std::filesystem::exists(ckpt_path)) {
    torch::serialize::InputArchive in;
    load_verified_archive(in, ckpt_path);
    torch::serialize::InputArchive m, o;
    in.read("model", m);
    model->load(m);
    in.read("optimiser", o);
    try {
      optimiser->load(o);
    } catch (const c10::Error&) {
      throw FileError(ckpt_path + ": " + "its optimiser state is not this version's (checkpoints from before the fused "
                                 "Adam of 2026-12-14 cannot be resumed; sapps eval still reads them)");
    }
    steps = read_i64(in, "steps");
    updates = read_i64(in, "updates");
    if (P.lr_decay) set_learning_rates(*optimiser, run, groups, updates, collects_total);
    epoch = int(read_i64(in, "epoch"));
    const int64_t replay_bytes = read_i64(in, "replay_bytes");
    // A fresh tensor per key: InputArchive::read copies into a defined tensor (and its dtype).
    auto read = [&](const char* key) {
      torch::Tensor t;
      in.read(key, t);
      return t;
    };
    const auto r = read_f64s(read("ret_rms"));
    ret_rms.mean = r[0], ret_rms.var = r[1], ret_rms.count = r[2];
    restore_rng(rng, read("rng"));
    episode_return = read_f64s(read("episode_return"));
    const torch::Tensor t = read("obs");
    const std::vector<double> saved_obs = read_f64s(t);
    // Rebuild the envs' states by replaying every action they received.
    const std::vector<double> actions = read_replay(replay_path, replay_bytes);
    VectorStep vs;
    std::vector<double> row(size_t(N) * A);
    for (size_t k = 0; k + row.size() <= actions.size(); k += row.size()) {
      std::copy(actions.begin() + k, actions.begin() + k + row.size(), row.begin());
      envs.step(row, vs);
    }
    if (!actions.empty()) obs = vs.obs;
    if (obs != saved_obs)
      throw FileError(ckpt_path + ": " + "replaying the logged actions did not reproduce the saved observations "
                                 "(different build, config or env version?)");
    replay = ReplayLog(replay_path, replay_bytes);
    summary.resumed_from_epoch = epoch;
  } else {
    if (!run.init_from.empty()) start_from(run.init_from, S, A, model, *optimiser, ret_rms, run);
    if (!replay_path.empty()) replay = ReplayLog(replay_path, -1);
  }

  auto save_checkpoint = [&]() {
    if (ckpt_path.empty()) return;
    torch::serialize::OutputArchive out, m, o;
    model->save(m);
    optimiser->save(o);
    out.write("model", m);
    out.write("optimiser", o);
    const std::vector<int64_t> group_sizes = optimiser->group_sizes();
    out.write("optimiser_groups", torch::tensor(group_sizes, torch::kInt64));
    out.write("steps", i64(steps));
    out.write("updates", i64(updates));
    out.write("epoch", i64(epoch));
    out.write("replay_bytes", i64(replay.sync()));
    out.write("ret_rms", f64s({ret_rms.mean, ret_rms.var, ret_rms.count}));
    out.write("rng", rng_tensor(rng));
    out.write("episode_return", f64s(episode_return));
    out.write("obs", f64s(obs));
    finish_checkpoint(out, ckpt_path, run.config_toml, S, A);
  };

  nlohmann::json losses;  // this epoch's mean losses
  double loss_sums[5] = {0, 0, 0, 0, 0};
  int64_t loss_count = 0;
  double fluctuation_sum = 0;  // the reference's per-minibatch action fluctuation, summed over the epoch
  const int64_t steps_at_start = steps;
  EpochLog epoch_log(steps_at_start);  // also this epoch's finished training episodes

  auto end_epoch = [&](bool evaluate_now) {
    nlohmann::json rec = epoch_log.begin(epoch, steps);
    if (loss_count > 0) {
      rec["loss_clip"] = loss_sums[0] / double(loss_count);
      rec["loss_vf"] = loss_sums[1] / double(loss_count);
      rec["entropy"] = loss_sums[2] / double(loss_count);
      rec["loss_reg"] = loss_sums[3] / double(loss_count);
      if (lipsnet) rec["lipsnet_k"] = loss_sums[4] / double(loss_count);
      rec["update_action_fluctuation"] = fluctuation_sum / double(loss_count);
    }
    std::fill(std::begin(loss_sums), std::end(loss_sums), 0.0);
    loss_count = 0, fluctuation_sum = 0;
    if (evaluate_now && evaluate) {
      summary.last_eval = evaluate(policy);
      EpochLog::add_test(rec, summary.last_eval);
      if (run.reset_after_eval) {
        // The test episodes flew the training envs' plant: the interrupted training episodes are
        // dropped (the last collected row bootstraps, as at any collect boundary) and start afresh.
        envs.reset(std::nullopt, obs, infos);
        std::fill(episode_return.begin(), episode_return.end(), 0.0);
      }
    }
    epoch_log.finish(rec, steps);
    if (on_epoch) on_epoch(rec);
  };

  if (summary.resumed_from_epoch < 0) end_epoch(true);  // epoch 0: the untrained policy

  // Rollout storage, time-major: index t * N + env.
  std::vector<float> s_buf(size_t(B) * S), s2_buf(size_t(B) * S), a_buf(size_t(B) * A), r_buf(B);
  std::vector<uint8_t> term_buf(B), trunc_buf(B);
  std::vector<double> env_actions(size_t(N) * A);
  VectorStep vs;

  for (int64_t collect = steps / B; collect < collects_total; ++collect) {
    // ---- collect T steps from each of the N envs ----
    use_blas_threads(1);
    for (int t = 0; t < T; ++t) {
      const torch::Tensor mu_t = means_without_grad(float_tensor(obs, N, S));
      const float* mu = mu_t.data_ptr<float>();
      const std::vector<double> sigma = read_f64s(model->std().detach());
      for (int i = 0; i < N; ++i)
        for (int j = 0; j < A; ++j) {
          const double a = double(mu[i * A + j]) + sigma[j] * rng.normal();
          a_buf[size_t(t * N + i) * A + j] = float(a);
          // The env receives the clipped sample; the buffer keeps the raw one (the reference).
          env_actions[size_t(i) * A + j] =
              P.action_bound_method == "clip" ? std::clamp(double(float(a)), low[j], high[j]) : double(float(a));
        }
      for (int k = 0; k < N * S; ++k) s_buf[size_t(t) * N * S + k] = float(obs[k]);
      envs.step(env_actions, vs);
      replay.append(env_actions);
      for (int i = 0; i < N; ++i) {
        const size_t idx = size_t(t * N + i);
        const bool ended = vs.terminated[i] || vs.truncated[i];
        const double* next = ended ? vs.final_obs[i].data() : vs.obs.data() + size_t(i) * S;
        for (int k = 0; k < S; ++k) s2_buf[idx * S + k] = float(next[k]);
        r_buf[idx] = float(vs.rewards[i]);
        term_buf[idx] = vs.terminated[i];
        trunc_buf[idx] = vs.truncated[i];
        episode_return[i] += vs.rewards[i];
        if (ended) {
          epoch_log.episode_ended(episode_return[i]);
          episode_return[i] = 0;
        }
      }
      obs = vs.obs;
    }
    steps += B;
    use_blas_threads(n_shards > 1 ? 1 : run.learner_threads);

    const torch::Tensor states = float_tensor(s_buf, B, S), next_states = float_tensor(s2_buf, B, S);
    const torch::Tensor actions = float_tensor(a_buf, B, A);

    // ---- returns and advantages (GAE per env, with return normalisation) ----
    torch::Tensor v_old, returns_t, adv_t;
    auto compute_returns = [&]() {
      // V(s′) of a step that did not end an episode is V(s) of the env's next step: only the last
      // step's and the ended steps' next states need their own critic pass (~1/8 of the rows).
      std::vector<float> v(B), v2(B);
      std::vector<int64_t> own;  // rows whose next state is not the following row's state
      for (int idx = 0; idx < B; ++idx) {
        const bool follows = idx + N < B && std::memcmp(&s2_buf[size_t(idx) * S], &s_buf[size_t(idx + N) * S],
                                                        sizeof(float) * size_t(S)) == 0;
        if (!follows) own.push_back(idx);
      }
      if (n_shards == 1) {
        c10::InferenceMode guard;
        for (int c0 = 0; c0 < B; c0 += 256) {  // chunks of 256, as the reference
          const int n = std::min(256, B - c0);
          const torch::Tensor a = model->value(states.narrow(0, c0, n)).contiguous();
          std::copy(a.data_ptr<float>(), a.data_ptr<float>() + n, v.begin() + c0);
        }
        const torch::Tensor rows = torch::from_blob(own.data(), {int64_t(own.size())}, torch::kInt64);
        const torch::Tensor b = model->value(next_states.index_select(0, rows)).contiguous();
        for (size_t k = 0; k < own.size(); ++k) v2[size_t(own[k])] = b.data_ptr<float>()[k];
      } else {
        // Each shard's thread the critic on its part of the rows and of the own next states.
        learner_pool->parallel_for(n_shards, [&](int h) {
          at::set_num_threads(1);
          c10::InferenceMode guard;
          const int64_t r0 = int64_t(B) * h / n_shards, r1 = int64_t(B) * (h + 1) / n_shards;
          const torch::Tensor a = model->value(states.narrow(0, r0, r1 - r0)).contiguous();
          std::copy(a.data_ptr<float>(), a.data_ptr<float>() + (r1 - r0), v.begin() + r0);
          const int64_t n_own = int64_t(own.size()), o0 = n_own * h / n_shards, o1 = n_own * (h + 1) / n_shards;
          if (o1 == o0) return;
          const torch::Tensor rows = torch::from_blob(own.data() + o0, {o1 - o0}, torch::kInt64);
          const torch::Tensor b = model->value(next_states.index_select(0, rows)).contiguous();
          for (int64_t k = 0; k < o1 - o0; ++k) v2[size_t(own[size_t(o0 + k)])] = b.data_ptr<float>()[k];
        });
      }
      for (int idx = 0; idx + N < B; ++idx)
        if (!std::binary_search(own.begin(), own.end(), int64_t(idx))) v2[size_t(idx)] = v[size_t(idx + N)];
      v_old = torch::from_blob(v.data(), {B}, torch::kFloat32).clone();
      const double scale = P.rew_norm ? std::sqrt(ret_rms.var + 1e-8) : 1.0;
      // Per env: its T transitions, gathered from the time-major buffers.
      std::vector<float> ret(B), adv(B);
      std::vector<float> rr(T), vv(T), vn(T), aa(T), re(T);
      std::vector<uint8_t> te(T), tr(T);
      for (int i = 0; i < N; ++i) {
        for (int t = 0; t < T; ++t) {
          const int idx = t * N + i;
          rr[t] = r_buf[idx], vv[t] = float(v[idx] * scale), vn[t] = float(v2[idx] * scale);
          // Without bootstrap_truncated a time limit ends the return like a terminal state (the QC reference).
          te[t] = term_buf[idx] || (!P.bootstrap_truncated && trunc_buf[idx]), tr[t] = trunc_buf[idx];
        }
        compute_gae(rr.data(), vv.data(), vn.data(), te.data(), tr.data(), T, P.gamma, P.gae_lambda, aa.data(),
                    re.data());
        for (int t = 0; t < T; ++t) adv[t * N + i] = aa[t], ret[t * N + i] = re[t];
      }
      std::vector<double> unnormalised(ret.begin(), ret.end());
      std::vector<float> target(B);
      for (int k = 0; k < B; ++k) target[k] = float(double(ret[k]) / scale);
      if (P.rew_norm) ret_rms.update(unnormalised.data(), unnormalised.size());
      returns_t = torch::from_blob(target.data(), {B}, torch::kFloat32).clone();
      adv_t = torch::from_blob(adv.data(), {B}, torch::kFloat32).clone();
    };
    compute_returns();
    torch::Tensor logp_old;
    {
      const torch::Tensor mu_old = means_without_grad(states);
      torch::NoGradGuard ng;
      logp_old = log_prob(actions, mu_old, model->log_std);
    }

    // ---- learn: repeat_per_collect passes over shuffled minibatches ----
    const bool actor_learns = steps > P.critic_warmup_steps;  // ppo.critic_warmup_steps: the critic alone first
    std::vector<int64_t> perm(B);
    int64_t minibatch_in_collect = 0;
    for (int rep = 0; rep < P.repeat_per_collect; ++rep) {
      if (P.recompute_adv && rep > 0) compute_returns();
      std::iota(perm.begin(), perm.end(), int64_t(0));
      for (int k = B - 1; k > 0; --k) std::swap(perm[k], perm[int(rng.next_u64() % uint64_t(k + 1))]);
      // Minibatches of batch_size; the remainder joins the last one (Tianshou's merge_last).
      for (int start = 0; start < B;) {
        const int len = (start + 2 * P.batch_size > B) ? B - start : P.batch_size;
        const torch::Tensor idx = torch::from_blob(perm.data() + start, {len}, torch::kInt64).clone();
        start += len;
        // Everything random or normalised over the whole minibatch is drawn here, once, in the
        // same order for any shard count: the advantages' normalisation, SAPPS's ε, CAPS's s̄.
        torch::Tensor adv_all = adv_t.index_select(0, idx);
        if (P.norm_adv) adv_all = (adv_all - adv_all.mean()) / (adv_all.std() + 1e-8);
        torch::Tensor e1_all, e2_all, s_bar_all;
        if (sapps) std::tie(e1_all, e2_all) = sapps_epsilons(run.sapps, len, rng);
        if (caps) s_bar_all = caps_perturbed_states(states.index_select(0, idx), run.caps, run.stack, run.frame_obs_dim, rng);
        // One shard's share of the loss: its rows' terms, weighted by its shares of the minibatch, so
        // that the shards' losses sum to the minibatch's (each term is a mean over rows).
        auto shard_loss = [&](const ShardRows& part) {
          ShardLoss out;
          const bool whole = part.actor_n == len && part.critic_n == len;
          out.actor_weight = double(part.actor_n) / double(len);
          out.critic_weight = double(part.critic_n) / double(len);
          torch::Tensor actor_loss;
          if (part.actor_n > 0) {
            const int64_t from = part.actor_from, n = part.actor_n;
            const torch::Tensor rows = idx.narrow(0, from, n);
            const torch::Tensor s = states.index_select(0, rows);
            // μ(s) and, for SAPPS and CAPS, μ(s′) (and μ(s̄)) in one actor pass: fewer, larger products.
            torch::Tensor s2;
            if (sapps || caps) s2 = next_states.index_select(0, rows);
            const torch::Tensor mu_all = model->mean(
                sapps ? torch::cat({s, s2}) : caps ? torch::cat({s, s2, s_bar_all.narrow(0, from, n)}) : s,
                lipsnet ? &out.k : nullptr);
            const torch::Tensor mu = mu_all.narrow(0, 0, n);
            out.mu = mu.detach();
            if (sapps || caps) {
              out.mu_next = mu_all.narrow(0, n, n).detach();
            } else {
              torch::NoGradGuard ng;  // a pass of its own, outside the loss
              out.mu_next = model->mean(next_states.index_select(0, rows));
            }
            const torch::Tensor ratio =
                torch::exp(log_prob(actions.index_select(0, rows), mu, model->log_std) - logp_old.index_select(0, rows));
            const torch::Tensor adv = adv_all.narrow(0, from, n);
            out.clip = -torch::min(ratio * adv, torch::clamp(ratio, 1 - P.clip, 1 + P.clip) * adv).mean();
            out.entropy = (0.5 + 0.5 * kLog2Pi + model->log_std).sum();  // the same for every state
            out.reg = torch::zeros({}, torch::kFloat32);
            if (sapps || caps) {
              const torch::Tensor mu_next = mu_all.narrow(0, n, n);
              if (sapps) {
                const bool frames = run.sapps.distance == "frame_mean" && run.stack > 0;
                const torch::Tensor d = observation_distance(s, s2, frames ? run.stack : 0, run.frame_obs_dim);
                out.reg = sapps_term(mu, mu_next, d, e1_all.narrow(0, from, n), e2_all.narrow(0, from, n),
                                     run.sapps.lambda, run.sapps.c_hm);
              } else {
                out.reg = caps_term(mu, mu_next, mu_all.narrow(0, 2 * n, n), run.caps.lambda_t, run.caps.lambda_s);
              }
            }
            if (lipsnet && run.lipsnet.apply_k_regulariser) out.reg = lipsnet_k_term(out.k, run.lipsnet.lambda);
          }
          if (part.critic_n > 0) {
            const torch::Tensor rows = idx.narrow(0, part.critic_from, part.critic_n);
            const torch::Tensor value = model->value(states.index_select(0, rows));
            const torch::Tensor ret = returns_t.index_select(0, rows);
            if (P.value_clip) {
              const torch::Tensor vo = v_old.index_select(0, rows);
              const torch::Tensor v_clipped = vo + torch::clamp(value - vo, -P.clip, P.clip);
              out.vf = torch::max((ret - value).pow(2), (ret - v_clipped).pow(2)).mean();
            } else {
              out.vf = (ret - value).pow(2).mean();
            }
          }
          if (!actor_learns) {
            if (part.critic_n > 0) out.loss = whole ? P.vf_coef * out.vf : (P.vf_coef * out.vf) * out.critic_weight;
            return out;  // a shard without critic rows has no loss: its gradients stay undefined
          }
          if (whole) {  // one shard: the loss exactly as written (and rounded) before shards existed
            out.loss = out.clip + P.vf_coef * out.vf - P.ent_coef * out.entropy;
            if (sapps || caps || (lipsnet && run.lipsnet.apply_k_regulariser)) out.loss = out.loss + out.reg;
            return out;
          }
          if (part.actor_n > 0) actor_loss = (out.clip - P.ent_coef * out.entropy + out.reg) * out.actor_weight;
          if (part.critic_n > 0) {
            const torch::Tensor critic_loss = (P.vf_coef * out.vf) * out.critic_weight;
            out.loss = actor_loss.defined() ? actor_loss + critic_loss : critic_loss;
          } else {
            out.loss = actor_loss;
          }
          return out;
        };
        ShardLoss total;
        std::vector<ShardLoss> shard_parts;  // n_shards > 1: each shard's loss terms
        if (n_shards == 1) {
          optimiser->zero_grad();
          total = shard_loss(ShardRows{0, len, 0, len});
          total.loss.backward();
        } else {
          // Each thread its part's forward and backward into its own gradients (rl/learner_shards.hpp).
          const std::vector<ShardRows> split = split_minibatch(len, n_shards, actor_cost);
          std::vector<ShardLoss>& parts = shard_parts;
          parts.resize(static_cast<size_t>(n_shards));
          std::vector<std::vector<torch::Tensor>> grads(static_cast<size_t>(n_shards));
          learner_pool->parallel_for(n_shards, [&](int h) {
            // OpenMP's thread count is per thread: a new thread would start torch's ops on a team of
            // all cores, whose spinning workers take the other shard's core.
            at::set_num_threads(1);
            parts[size_t(h)] = shard_loss(split[size_t(h)]);
            if (!parts[size_t(h)].loss.defined()) {  // no rows at all (a minibatch smaller than the shards)
              grads[size_t(h)].assign(trainable.size(), torch::Tensor());
              return;
            }
            grads[size_t(h)] = torch::autograd::grad({parts[size_t(h)].loss}, trainable, {}, false, false, true);
            for (auto& g : grads[size_t(h)])
              if (g.defined() && !g.is_contiguous()) g = g.contiguous();  // summed and stepped as flat arrays
          });
          const std::vector<torch::Tensor> summed = sum_shard_gradients(grads, *learner_pool);
          for (size_t i = 0; i < trainable.size(); ++i)  // undefined where no shard used it: Adam skips it
            trainable[i].mutable_grad() = summed[i];
          for (const ShardLoss& q : parts) {  // the minibatch's means, from its shards'
            if (q.clip.defined()) {
              loss_sums[0] += q.actor_weight * q.clip.item<double>();
              loss_sums[3] += q.actor_weight * q.reg.item<double>();
              if (lipsnet) loss_sums[4] += q.actor_weight * q.k.mean().item<double>();
              if (!total.entropy.defined()) total.entropy = q.entropy;
            }
            if (q.vf.defined()) loss_sums[1] += q.critic_weight * q.vf.item<double>();
          }
          loss_sums[2] += total.entropy.item<double>();
        }
        // Clip the global gradient norm, then Adam (with the shards' threads when there are several).
        if (n_shards == 1) {
          optimiser->step(P.max_grad_norm);
        } else {
          optimiser->step(P.max_grad_norm, *learner_pool);
        }
        {
          // Before this minibatch's step: its shards' μ(s), μ(s′) in row order.
          torch::Tensor mu_rows = total.mu, mu_next_rows = total.mu_next;
          if (n_shards > 1) {
            std::vector<torch::Tensor> a, b;
            for (const ShardLoss& q : shard_parts)
              if (q.mu.defined()) a.push_back(q.mu), b.push_back(q.mu_next);
            mu_rows = torch::cat(a), mu_next_rows = torch::cat(b);
          }
          fluctuation_sum += sampled_action_fluctuation(mu_rows, mu_next_rows, model->log_std, run.seed ^ 0x4146'4c55ull,
                                                        (uint64_t(updates) << 20) + uint64_t(minibatch_in_collect));
          ++minibatch_in_collect;
        }
        if (n_shards == 1) {
          loss_sums[0] += total.clip.item<double>();
          loss_sums[1] += total.vf.item<double>();
          loss_sums[2] += total.entropy.item<double>();
          loss_sums[3] += total.reg.item<double>();
          if (lipsnet) loss_sums[4] += total.k.mean().item<double>();
        }
        ++loss_count;
      }
    }
    ++updates;
    if (P.lr_decay) set_learning_rates(*optimiser, run, groups, updates, collects_total);

    // ---- epoch bookkeeping ----
    use_blas_threads(1);
    const bool last = collect + 1 == collects_total;
    if (steps >= int64_t(epoch + 1) * run.steps_per_epoch || last) {
      ++epoch;
      end_epoch(epoch % run.eval_every_epochs == 0 || last);
      if (epoch % run.checkpoint_every_epochs == 0 || last) save_checkpoint();
    }
    if (progress) {
      progress(steps, int64_t(collects_total) * B, epoch_log.steps_per_s(steps));
    }
  }
  summary.steps = steps;
  summary.epochs = epoch;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  summary.steps_per_s = summary.wall_s > 0 ? double(steps - steps_at_start) / summary.wall_s : 0.0;
  return summary;
}

namespace {
class LoadedPolicyImpl : public LoadedPolicy {
 public:
  LoadedPolicyImpl(ActorCritic m) : policy_(std::move(m)) {}
  void mean_actions(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    policy_.mean_actions(states, n, actions);
  }

 private:
  ModelPolicy policy_;
};
}  // namespace

ActorCritic load_actor_critic(const std::string& path, int state_dim, int action_dim, const PpoRun& run) {
  if (!std::filesystem::exists(path)) throw FileError(path + ": " + "checkpoint not found");
  auto model = ActorCritic(run.network, run.regulariser, run.lipsnet, layout_of(run, state_dim, action_dim), action_dim);
  torch::serialize::InputArchive in, m;
  load_verified_archive(in, path);
  try {
    in.read("model", m);
    model->load(m);
  } catch (const c10::Error& e) {
    throw FileError(path + ": " + "not a sapps checkpoint or it does not match the config: " + std::string(e.what_without_backtrace()));
  }
  model->eval();
  return model;
}

std::unique_ptr<LoadedPolicy> LoadedPolicy::load(const std::string& path, int state_dim, int action_dim,
                                                 const PpoRun& run) {
  set_torch_threads();
  return std::make_unique<LoadedPolicyImpl>(load_actor_critic(path, state_dim, action_dim, run));
}

std::string LoadedPolicy::stored_config(const std::string& path) {
  if (!std::filesystem::exists(path)) throw FileError(path + ": " + "checkpoint not found");
  torch::serialize::InputArchive in;
  torch::Tensor t;
  load_verified_archive(in, path);
  try {
    in.read("config", t);
  } catch (const c10::Error& e) {
    throw FileError(path + ": " + "not a sapps checkpoint: " + std::string(e.what_without_backtrace()));
  }
  return read_bytes(t);
}

LoadedPolicy::Progress LoadedPolicy::stored_progress(const std::string& path) {
  torch::serialize::InputArchive in;
  load_verified_archive(in, path);
  try {
    Progress p;
    p.steps = read_i64(in, "steps");
    p.epoch = int(read_i64(in, "epoch"));
    return p;
  } catch (const c10::Error& e) {
    throw FileError(path + ": " + "not a PPO checkpoint (no steps / epoch): " + std::string(e.what_without_backtrace()));
  }
}

ActorCritic make_ppo_model(const PpoRun& run, int state_dim, int action_dim) {
  return ActorCritic(run.network, run.regulariser, run.lipsnet, layout_of(run, state_dim, action_dim), action_dim);
}

void save_as_ppo_checkpoint(ActorCritic& model, const PpoRun& run, int state_dim, int action_dim, int epoch,
                            int64_t steps, const std::string& path) {
  OptimiserGroups groups;
  const auto fresh = make_optimiser(model, run, groups);  // PPO starts its own Adam from these networks
  torch::serialize::OutputArchive out, m, o;
  model->save(m);
  fresh->save(o);
  out.write("model", m);
  out.write("optimiser", o);
  out.write("optimiser_groups", torch::tensor(fresh->group_sizes(), torch::kInt64));
  out.write("steps", i64(steps));
  out.write("updates", i64(0));
  out.write("epoch", i64(epoch));
  out.write("ret_rms", f64s({0.0, 1.0, 0.0}));  // RunningMeanStd{}: no returns seen yet
  finish_checkpoint(out, path, run.config_toml, state_dim, action_dim);
}

double time_actor_inference_us(const PpoRun& run, int state_dim, int action_dim, int batch, int calls) {
  set_torch_threads();
  torch::manual_seed(run.seed);
  auto model = ActorCritic(run.network, run.regulariser, run.lipsnet, layout_of(run, state_dim, action_dim), action_dim);
  const torch::Tensor x = torch::rand({batch, state_dim});
  std::vector<double> us;
  for (int i = 0; i < calls + 10; ++i) {
    const auto t0 = Clock::now();
    {
      c10::InferenceMode guard;
      const torch::Tensor mu = model->mean(x);
      (void)mu.data_ptr<float>();
    }
    if (i >= 10) us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  std::nth_element(us.begin(), us.begin() + us.size() / 2, us.end());
  return us[us.size() / 2];
}

}  // namespace sapps
