// Teacher–student training, top to bottom: collect (teacher or student acting, teacher labelling),
// aggregate, fit the actor's mean to the labels, test, record, checkpoint; repeat.
#include "rl/imitation.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <numeric>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "rl/epoch_log.hpp"
#include "rl/networks.hpp"
#include "rl/torch_util.hpp"

namespace sapps {

namespace {

class MeanPolicy : public PolicyView {
 public:
  explicit MeanPolicy(ActorCritic& m) : model_(m) {}
  void mean_actions(const std::vector<double>& states, int n, std::vector<double>& actions) override {
    c10::InferenceMode guard;
    const int64_t sd = int64_t(states.size()) / n;
    const torch::Tensor mu = model_->mean(float_tensor(states, n, sd)).to(torch::kFloat64).contiguous();
    actions.assign(mu.data_ptr<double>(), mu.data_ptr<double>() + mu.numel());
  }

 private:
  ActorCritic& model_;
};

// The offline rows must be states of this env's layout and actions of its action space.
void check_offline(const TeacherDataset& d, const PpoRun& run, int S, int A, const std::string& path) {
  auto mismatch = [&](uint64_t at, const std::string& what, int file, int env) {
    throw MalformedFileError(path, at, what + " " + std::to_string(file) + ", the run's env has " + std::to_string(env) +
                                         " (the dataset was recorded with another env or env.stack)");
  };
  if (d.state_dim != S) mismatch(32, "state_dim", d.state_dim, S);
  if (d.action_dim != A) mismatch(36, "action_dim", d.action_dim, A);
  if (d.stack != run.stack) mismatch(40, "stack", d.stack, run.stack);
  if (run.stack > 0 && d.obs_dim != run.frame_obs_dim) mismatch(44, "obs_dim", d.obs_dim, run.frame_obs_dim);
}

}  // namespace

TrainSummary train_imitation(const PpoRun& run, const ImitationConfig& im, VectorEnv& envs, Teacher& teacher,
                             const TeacherDataset& offline, const Evaluator& evaluate, const EpochSink& on_epoch,
                             const std::function<void(int64_t, int64_t, double)>& progress, TeacherDataset* recorded) {
  use_blas_threads(1);
  torch::manual_seed(run.seed);  // the student's initial networks
  const int N = envs.size(), S = envs.observation_space().size(), A = envs.action_space().size();
  if (offline.rows() > 0) check_offline(offline, run, S, A, im.dataset);
  ActorCritic model = make_ppo_model(run, S, A);
  // The student is the actor's mean: its trunk and mean layer (the critic and log σ are PPO's later).
  std::vector<torch::Tensor> params = model->actor->parameters();
  for (const auto& p : model->mu->parameters()) params.push_back(p);
  torch::optim::Adam adam(params, torch::optim::AdamOptions(im.lr));
  MeanPolicy student(model);
  Rng rng(run.seed, 0x1317);  // which action runs, minibatch order

  std::vector<float> states = offline.states, labels = offline.labels;  // the aggregated data, row-major
  std::vector<double> obs, mu, label(static_cast<size_t>(A)), act(static_cast<size_t>(N) * A);
  std::vector<Info> infos;
  VectorStep vs;
  envs.reset(run.seed, obs, infos);
  const auto& low = envs.action_space().low;
  const auto& high = envs.action_space().high;
  int64_t steps = 0;
  TrainSummary summary;
  EpochLog log;
  std::vector<double> episode_return(static_cast<size_t>(N), 0.0);
  const std::string ckpt = run.out_dir.empty() ? "" : run.out_dir + "/checkpoint.pt";
  const int64_t total = im.clone_steps + int64_t(im.rounds) * im.round_steps;
  const bool relabel = im.label == "scored";
  if (relabel && !teacher.can_relabel())
    throw ConfigError("imitation.label", "the " + teacher.name() + " teacher cannot label the scored atmosphere (oracle only)");

  // One collection of `n_steps` env steps; the teacher acts with probability `share`.
  auto collect = [&](int64_t n_steps, double share) {
    for (int64_t t = 0; t < (n_steps + N - 1) / N; ++t) {
      if (share < 1) student.mean_actions(obs, N, mu);
      for (int i = 0; i < N; ++i) {
        teacher.label(envs, i, label);
        states.insert(states.end(), obs.begin() + int64_t(i) * S, obs.begin() + int64_t(i + 1) * S);
        labels.insert(labels.end(), label.begin(), label.end());
        const bool teacher_acts = share >= 1 || rng.uniform() < share;
        for (int j = 0; j < A; ++j)
          act[size_t(i) * A + j] = std::clamp(teacher_acts ? label[size_t(j)] : mu[size_t(i) * A + j], low[j], high[j]);
      }
      envs.step(act, vs);
      const size_t first_row = labels.size() - size_t(N) * A;
      for (int i = 0; i < N; ++i) {
        // An ended episode was reset inside the step: its env no longer holds the scored atmosphere.
        if (relabel && !vs.terminated[size_t(i)] && !vs.truncated[size_t(i)]) {
          teacher.relabel(envs, i, label);
          std::copy(label.begin(), label.end(), labels.begin() + int64_t(first_row) + int64_t(i) * A);
        }
        episode_return[size_t(i)] += vs.rewards[size_t(i)];
        if (vs.terminated[size_t(i)] || vs.truncated[size_t(i)]) {
          log.episode_ended(episode_return[size_t(i)]), episode_return[size_t(i)] = 0;
          teacher.episode_ended(i);
        }
      }
      obs = vs.obs;
      steps += N;
      if (progress) progress(steps, total, log.steps_per_s(steps));
    }
  };

  // Epochs of minibatch MSE between μ(s) and the labels over all data so far; the last epoch's mean
  // loss, and into `per_action` its mean squared error per action value (which modes the fit misses).
  std::vector<double> per_action(static_cast<size_t>(A));
  auto fit = [&]() {
    const int64_t n = int64_t(labels.size()) / A;
    std::vector<int64_t> order(static_cast<size_t>(n));
    double last = 0;
    torch::Tensor squared = torch::zeros({A}, torch::kFloat64);
    for (int e = 0; e < im.epochs; ++e) {
      const bool last_epoch = e + 1 == im.epochs;
      std::iota(order.begin(), order.end(), 0);
      for (int64_t i = n - 1; i > 0; --i) std::swap(order[size_t(i)], order[size_t(rng.next_u64() % uint64_t(i + 1))]);
      double sum = 0;
      int64_t batches = 0;
      for (int64_t b = 0; b < n; b += im.batch_size) {
        const int64_t m = std::min<int64_t>(im.batch_size, n - b);
        torch::Tensor x = torch::empty({m, S}), y = torch::empty({m, A});
        float* px = x.data_ptr<float>();
        float* py = y.data_ptr<float>();
        for (int64_t r = 0; r < m; ++r) {
          const int64_t k = order[size_t(b + r)];
          std::copy_n(states.data() + k * S, S, px + r * S);
          std::copy_n(labels.data() + k * A, A, py + r * A);
        }
        const torch::Tensor mu = model->mean(x);
        const torch::Tensor loss = torch::mse_loss(mu, y);
        if (last_epoch) squared += (mu.detach() - y).square().sum(0).to(torch::kFloat64);
        adam.zero_grad();
        loss.backward();
        adam.step();
        sum += loss.item<double>(), ++batches;
      }
      last = batches ? sum / double(batches) : 0;
    }
    const double* sq = squared.data_ptr<double>();
    for (int j = 0; j < A; ++j) per_action[size_t(j)] = n > 0 ? sq[j] / double(n) : 0;
    return last;
  };

  for (int round = 0; round <= im.rounds; ++round) {
    collect(round == 0 ? im.clone_steps : im.round_steps, round == 0 ? 1.0 : std::pow(im.teacher_share, round));
    const double loss = fit();
    nlohmann::json rec = log.begin(round, steps);
    rec["loss_bc"] = loss;
    rec["dataset"] = int64_t(labels.size()) / A;
    // One pass over the labels, by column: each action value's variance (beside the fit's error per
    // action value), and the pooled variance — the loss a student that ignored its observations would have.
    const int64_t rows = int64_t(labels.size()) / A;
    std::vector<double> c1(static_cast<size_t>(A), 0.0), c2(static_cast<size_t>(A), 0.0), column_variance(static_cast<size_t>(A), 0.0);
    for (int64_t r = 0; r < rows; ++r)
      for (int j = 0; j < A; ++j) {
        const double v = labels[size_t(r * A + j)];
        c1[size_t(j)] += v, c2[size_t(j)] += v * v;
      }
    double m1 = 0, m2 = 0;
    for (int j = 0; j < A; ++j) {
      m1 += c1[size_t(j)], m2 += c2[size_t(j)];
      if (rows > 0) column_variance[size_t(j)] = c2[size_t(j)] / double(rows) - std::pow(c1[size_t(j)] / double(rows), 2);
    }
    m1 /= double(labels.size()), m2 /= double(labels.size());
    rec["label_variance"] = m2 - m1 * m1;
    rec["loss_bc_per_action"] = per_action;
    rec["label_variance_per_action"] = column_variance;
    if (evaluate) {
      summary.last_eval = evaluate(student);
      EpochLog::add_test(rec, summary.last_eval);
    }
    log.finish(rec, steps);
    if (!ckpt.empty()) save_as_ppo_checkpoint(model, run, S, A, round, steps, ckpt);
    if (on_epoch) on_epoch(rec);
  }
  if (recorded) {
    recorded->teacher = offline.rows() > 0 && offline.teacher != teacher.name() ? offline.teacher + "+" + teacher.name()
                                                                             : teacher.name();
    recorded->state_dim = S, recorded->action_dim = A, recorded->stack = run.stack;
    recorded->obs_dim = run.stack > 0 ? run.frame_obs_dim : S;
    recorded->states = std::move(states), recorded->labels = std::move(labels);
  }
  summary.steps = steps;
  summary.epochs = im.rounds + 1;
  summary.wall_s = log.wall_s();
  summary.steps_per_s = log.steps_per_s(steps);
  return summary;
}

}  // namespace sapps
