#include "rl/offpolicy_common.hpp"
#include "rl/torch_util.hpp"

#include <c10/core/InferenceMode.h>

#include <chrono>
#include <filesystem>
#include <numeric>
#include <sstream>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "rl/epoch_log.hpp"
#include "rl/regularisers.hpp"

namespace sapps {

namespace {

using Clock = std::chrono::steady_clock;

torch::Tensor activate(const torch::Tensor& x, const std::string& activation) {
  if (activation == "relu") return torch::relu(x);
  if (activation == "tanh") return torch::tanh(x);
  throw InputError("unknown activation '" + activation + "' (relu | tanh)");
}

torch::Tensor row_tensor(const std::vector<double>& v) {
  return torch::tensor(v, torch::kFloat64).to(torch::kFloat32).reshape({1, int64_t(v.size())});
}

}  // namespace

void actor_actions(DeterministicActor& actor, const std::vector<double>& states, int n, std::vector<double>& actions) {
  c10::InferenceMode guard;
  to_doubles(actor->forward(states_tensor(states, n)), actions);
}

void deterministic_actor_step(const OffPolicyRun& run, Rng& rng, const Batch& b, DeterministicActor& actor, QNetwork& q,
                              torch::optim::Adam& opt, LossLog& log) {
  const torch::Tensor reg = actor_regulariser(run, rng, b.s, b.s2, [&](const torch::Tensor& s) { return actor->forward(s); });
  const torch::Tensor loss_actor = -q->forward(b.s, actor->forward(b.s)).mean() + reg;
  opt.zero_grad();
  loss_actor.backward();
  opt.step();
  log.add("loss_actor", loss_actor.item<double>());
  log.add("loss_reg", reg.item<double>());
}

Rng start_offpolicy(const OffPolicyRun& run, uint64_t stream) {
  use_blas_threads(1);
  torch::manual_seed(run.seed);
  return Rng(run.seed, stream);
}

// ---- networks ----

MlpImpl::MlpImpl(int in, const std::vector<int>& hidden, int out, const std::string& act) : activation(act) {
  int width = in;
  for (size_t i = 0; i < hidden.size(); ++i) {
    layers.push_back(register_module("linear" + std::to_string(i), torch::nn::Linear(width, hidden[i])));
    width = hidden[i];
  }
  layers.push_back(register_module("out", torch::nn::Linear(width, out)));
  activate(torch::zeros({1}), activation);  // an unknown activation fails here, not mid-run
}

torch::Tensor MlpImpl::forward(torch::Tensor x) {
  for (size_t i = 0; i + 1 < layers.size(); ++i) x = activate(layers[i]->forward(x), activation);
  return layers.back()->forward(x);
}

QNetworkImpl::QNetworkImpl(int S, int A, const OffPolicyConfig& shape) {
  net = register_module("net", Mlp(S + A, shape.hidden_sizes(), 1, shape.activation));
}

torch::Tensor QNetworkImpl::forward(const torch::Tensor& s, const torch::Tensor& a) {
  return net->forward(torch::cat({s, a}, 1)).squeeze(1);
}

ActionBounds::ActionBounds(const Box& box) {
  low = row_tensor(box.low);
  high = row_tensor(box.high);
  scale = (high - low) / 2;
  bias = (high + low) / 2;
}

DeterministicActorImpl::DeterministicActorImpl(int S, int A, const OffPolicyConfig& shape, const ActionBounds& b) {
  net = register_module("net", Mlp(S, shape.hidden_sizes(), A, shape.activation));
  scale = register_buffer("scale", b.scale.clone());
  bias = register_buffer("bias", b.bias.clone());
}

torch::Tensor DeterministicActorImpl::forward(const torch::Tensor& s) {
  return torch::tanh(net->forward(s)) * scale + bias;
}

GaussianActorImpl::GaussianActorImpl(int S, int A, const OffPolicyConfig& shape, const ActionBounds& b)
    : log_std_min(shape.sac_log_std_min), log_std_max(shape.sac_log_std_max) {
  const std::vector<int> hidden = shape.hidden_sizes();
  const std::string& activation = shape.activation;
  if (hidden.empty()) throw InputError("sac: the actor needs at least one hidden layer");
  std::vector<int> trunk_hidden(hidden.begin(), hidden.end() - 1);
  // The trunk's last "output" layer is the last hidden layer; its activation is applied below.
  trunk = register_module("trunk", Mlp(S, trunk_hidden, hidden.back(), activation));
  mean = register_module("mean", torch::nn::Linear(hidden.back(), A));
  log_std = register_module("log_std", torch::nn::Linear(hidden.back(), A));
  scale = register_buffer("scale", b.scale.clone());
  bias = register_buffer("bias", b.bias.clone());
}

std::pair<torch::Tensor, torch::Tensor> GaussianActorImpl::mean_log_std(const torch::Tensor& s) {
  const torch::Tensor h = activate(trunk->forward(s), trunk->activation);
  // log σ squashed smoothly into [min, max] (CleanRL), so σ stays finite.
  const torch::Tensor ls = torch::tanh(log_std->forward(h));
  return {mean->forward(h), log_std_min + 0.5 * (log_std_max - log_std_min) * (ls + 1)};
}

torch::Tensor GaussianActorImpl::deterministic(const torch::Tensor& s) {
  return torch::tanh(mean_log_std(s).first) * scale + bias;
}

std::pair<torch::Tensor, torch::Tensor> GaussianActorImpl::sample(const torch::Tensor& s, const torch::Tensor& noise) {
  const auto [mu, ls] = mean_log_std(s);
  const torch::Tensor u = mu + ls.exp() * noise;
  const torch::Tensor y = torch::tanh(u);
  // log N(u; μ, σ²) minus the log-determinant of a = tanh(u)·scale + bias.
  const torch::Tensor log_normal = -0.5 * noise * noise - ls - 0.5 * std::log(2 * M_PI);
  const torch::Tensor log_jacobian = torch::log(scale * (1 - y * y) + 1e-6);
  return {y * scale + bias, (log_normal - log_jacobian).sum(1)};
}

void hard_update(torch::nn::Module& target, const torch::nn::Module& online) {
  torch::NoGradGuard ng;
  const auto src = online.named_parameters(), src_b = online.named_buffers();
  for (auto& p : target.named_parameters()) p.value().copy_(src[p.key()]);
  for (auto& b : target.named_buffers()) b.value().copy_(src_b[b.key()]);
}

void polyak_update(torch::nn::Module& target, const torch::nn::Module& online, double tau) {
  torch::NoGradGuard ng;
  const auto src = online.named_parameters();
  for (auto& p : target.named_parameters()) p.value().mul_(1 - tau).add_(src[p.key()], tau);
}

torch::Tensor td_target(const torch::Tensor& reward, const torch::Tensor& terminated, const torch::Tensor& next_value,
                        double gamma) {
  return reward + gamma * (1 - terminated) * next_value;
}

torch::Tensor states_tensor(const std::vector<double>& states, int n) {
  const int64_t sd = int64_t(states.size()) / n;
  return torch::from_blob(const_cast<double*>(states.data()), {n, sd}, torch::kFloat64).to(torch::kFloat32);
}

void to_doubles(const torch::Tensor& t, std::vector<double>& out) {
  const torch::Tensor d = t.to(torch::kFloat64).contiguous();
  out.assign(d.data_ptr<double>(), d.data_ptr<double>() + d.numel());
}

std::vector<torch::Tensor> parameters_of(const torch::nn::Module& a, const torch::nn::Module& b) {
  std::vector<torch::Tensor> p = a.parameters();
  for (auto& t : b.parameters()) p.push_back(t);
  return p;
}

torch::Tensor normal_tensor(Rng& rng, int64_t rows, int64_t cols) {
  std::vector<float> v(size_t(rows * cols));
  for (auto& x : v) x = float(rng.normal());
  return float_tensor(v, rows, cols);
}

torch::Tensor actor_regulariser(const OffPolicyRun& run, Rng& rng, const torch::Tensor& s, const torch::Tensor& s2,
                                const std::function<torch::Tensor(const torch::Tensor&)>& det) {
  const std::string& kind = run.regulariser.kind;
  if (kind == "none") return torch::zeros({});
  const int64_t B = s.size(0);
  if (kind == "sapps") {
    // μ(s) and μ(s′) in one pass.
    const torch::Tensor mu_all = det(torch::cat({s, s2}));
    const bool frames = run.sapps.distance == "frame_mean" && run.stack > 0;
    const torch::Tensor d = observation_distance(s, s2, frames ? run.stack : 0, run.frame_obs_dim);
    const auto [e1, e2] = sapps_epsilons(run.sapps, B, rng);
    return sapps_term(mu_all.narrow(0, 0, B), mu_all.narrow(0, B, B), d, e1, e2, run.sapps.lambda, run.sapps.c_hm);
  }
  if (kind == "caps") {
    const torch::Tensor s_bar = caps_perturbed_states(s, run.caps, run.stack, run.frame_obs_dim, rng);
    const torch::Tensor mu_all = det(torch::cat({s, s2, s_bar}));
    return caps_term(mu_all.narrow(0, 0, B), mu_all.narrow(0, B, B), mu_all.narrow(0, 2 * B, B), run.caps.lambda_t,
                     run.caps.lambda_s);
  }
  throw InputError("off-policy: regulariser.kind '" + kind + "' is not available (none | sapps | caps)");
}

void add_vector_step(ReplayBuffer& buffer, const std::vector<double>& obs, const std::vector<double>& actions,
                     const VectorStep& vs, int N, int S, int A) {
  for (int i = 0; i < N; ++i) {
    const bool ended = vs.terminated[i] || vs.truncated[i];
    const double* next = ended ? vs.final_obs[i].data() : vs.obs.data() + size_t(i) * S;
    buffer.add(obs.data() + size_t(i) * S, actions.data() + size_t(i) * A, vs.rewards[i], next, vs.terminated[i] != 0);
  }
}

// ---- the training loop ----

TrainSummary run_offpolicy(const std::string& algo, const OffPolicyRun& run, VectorEnv& envs, OffPolicyAgent& agent,
                           Rng& rng, const Evaluator& evaluate, const EpochSink& on_epoch, const ProgressFn& progress) {
  const auto t_start = Clock::now();
  const int N = envs.size();
  const int S = envs.observation_space().size();
  const int A = envs.action_space().size();
  const std::vector<double>& low = envs.action_space().low;
  const std::vector<double>& high = envs.action_space().high;
  if (run.steps_per_epoch <= 0) throw InputError(algo + ": steps_per_epoch must be > 0");
  if (run.offpolicy.batch_size <= 0 || run.offpolicy.train_frequency <= 0 || run.offpolicy.gradient_steps < 0)
    throw InputError(algo + ": batch_size and train_frequency must be > 0, gradient_steps >= 0");
  const std::string& kind = run.regulariser.kind;
  if (kind != "none" && kind != "sapps" && kind != "caps")
    throw InputError(algo + ": regulariser.kind '" + kind + "' is not available off-policy (none | sapps | caps)");

  ReplayBuffer buffer(run.offpolicy.buffer_size, S, A);
  std::vector<double> obs;
  std::vector<Info> infos;
  envs.reset(run.seed, obs, infos);

  int64_t steps = 0, vector_steps = 0;
  int epoch = 0;
  std::vector<double> episode_return(N, 0.0);
  LossLog log;
  TrainSummary summary;
  const std::string ckpt_path = run.out_dir.empty() ? "" : run.out_dir + "/checkpoint.pt";

  auto save_checkpoint = [&]() {
    if (ckpt_path.empty()) return;
    torch::serialize::OutputArchive out, nets;
    agent.save(nets);
    out.write("nets", nets);
    out.write("algo", bytes_tensor(algo));
    out.write("steps", torch::tensor({steps}, torch::kInt64));
    out.write("epoch", torch::tensor({int64_t(epoch)}, torch::kInt64));
    finish_checkpoint(out, ckpt_path, run.config_toml, S, A);
  };

  EpochLog epoch_log;  // also this epoch's finished training episodes
  auto end_epoch = [&](bool evaluate_now) {
    nlohmann::json rec = epoch_log.begin(epoch, steps);
    for (const auto& [key, sum] : log.sums) rec[key] = sum.first / double(sum.second);
    log.sums.clear();
    if (evaluate_now && evaluate) {
      summary.last_eval = evaluate(agent);
      EpochLog::add_test(rec, summary.last_eval);
    }
    epoch_log.finish(rec, steps);
    if (on_epoch) on_epoch(rec);
  };

  end_epoch(true);  // epoch 0: the untrained policy

  std::vector<double> actions(size_t(N) * A);
  std::vector<float> bs, ba, br, bs2, bterm;
  VectorStep vs;
  while (steps < run.total_steps) {
    if (steps < run.offpolicy.learning_starts) {
      for (int i = 0; i < N; ++i)
        for (int j = 0; j < A; ++j) actions[size_t(i) * A + j] = rng.uniform(low[j], high[j]);
    } else {
      agent.explore(obs, N, actions);
    }
    envs.step(actions, vs);
    add_vector_step(buffer, obs, actions, vs, N, S, A);
    for (int i = 0; i < N; ++i) {
      episode_return[i] += vs.rewards[i];
      if (vs.terminated[i] || vs.truncated[i]) {
        epoch_log.episode_ended(episode_return[i]);
        episode_return[i] = 0;
        agent.episode_ended(i);
      }
    }
    obs = vs.obs;
    steps += N;
    ++vector_steps;

    if (steps >= run.offpolicy.learning_starts && vector_steps % run.offpolicy.train_frequency == 0) {
      for (int g = 0; g < run.offpolicy.gradient_steps; ++g) {
        buffer.sample(run.offpolicy.batch_size, rng, bs, ba, br, bs2, bterm);
        const int64_t B = run.offpolicy.batch_size;
        const Batch batch{float_tensor(bs, B, S), float_tensor(ba, B, A), float_tensor(br, B, 1).squeeze(1),
                          float_tensor(bs2, B, S), float_tensor(bterm, B, 1).squeeze(1)};
        agent.update(batch, log);
      }
    }

    const bool last = steps >= run.total_steps;
    if (steps >= int64_t(epoch + 1) * run.steps_per_epoch || last) {
      ++epoch;
      end_epoch(epoch % run.eval_every_epochs == 0 || last);
      if (epoch % run.checkpoint_every_epochs == 0 || last) save_checkpoint();
    }
    if (progress) {
      progress(steps, run.total_steps, epoch_log.steps_per_s(steps));
    }
  }
  if (run.total_steps <= 0) save_checkpoint();  // the untrained networks
  summary.steps = steps;
  summary.epochs = epoch;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  summary.steps_per_s = summary.wall_s > 0 ? double(steps) / summary.wall_s : 0.0;
  return summary;
}

// ---- evaluation from a checkpoint ----

namespace {
class LoadedOffPolicy : public PolicyView {
 public:
  explicit LoadedOffPolicy(std::function<torch::Tensor(const torch::Tensor&)> det) : det_(std::move(det)) {}
  void mean_actions(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    c10::InferenceMode guard;
    to_doubles(det_(states_tensor(states, n)), actions);
  }

 private:
  std::function<torch::Tensor(const torch::Tensor&)> det_;
};
}  // namespace

std::unique_ptr<PolicyView> load_offpolicy_policy(const std::string& path, int S, int A, const OffPolicyRun& run) {
  use_blas_threads(1);
  if (!std::filesystem::exists(path)) throw FileError(path + ": checkpoint not found");
  // The bounds are placeholders: the actor's scale and bias buffers come from the checkpoint.
  const ActionBounds bounds(Box::uniform({A}, -1, 1));
  torch::serialize::InputArchive in, nets, actor_in;
  load_verified_archive(in, path);
  try {
    torch::Tensor t;
    in.read("algo", t);
    const std::string algo = read_bytes(t);
    in.read("nets", nets);
    nets.read("actor", actor_in);
    if (algo == "sac") {
      auto actor = GaussianActor(S, A, run.offpolicy, bounds);
      actor->load(actor_in);
      return std::make_unique<LoadedOffPolicy>([actor](const torch::Tensor& s) mutable { return actor->deterministic(s); });
    }
    if (algo == "td3" || algo == "ddpg") {
      auto actor = DeterministicActor(S, A, run.offpolicy, bounds);
      actor->load(actor_in);
      return std::make_unique<LoadedOffPolicy>([actor](const torch::Tensor& s) mutable { return actor->forward(s); });
    }
    throw FileError(path + ": unknown algorithm '" + algo + "' in the checkpoint");
  } catch (const c10::Error& e) {
    throw FileError(path + ": not an off-policy checkpoint or it does not match the config: " +
                    std::string(e.what_without_backtrace()));
  }
}

}  // namespace sapps
