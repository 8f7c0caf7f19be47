// Speed of the learner (issue 3, acceptance item 3, recorded in BENCHMARKS.md): PPO gradient steps
// on the AO actor+critic, the single-core SGEMM peak measured the same way, rollout throughput with
// 50 envs, and batch-1 / batch-50 actor inference through LibTorch. One thread for torch and BLAS
// (train_ppo and time_actor_inference_us set it; BM_SgemmPeak sets it the same way), except the
// learner_threads:2 cases, where the gradient steps use both cores (PpoRun::learner_threads).
//
// The learner is timed through train_ppo (the API has no single-step function) on a synthetic env
// that costs ~nothing, as the difference of two runs: repeat_per_collect 20 (60 gradient steps per
// 400-step collect, as the reference) and repeat_per_collect 1 (3 per collect), over the same
// collects. Everything but the extra 57 gradient steps per collect cancels (network construction,
// the collect, the first GAE pass); what remains per extra gradient step is the minibatch forward,
// backward, gradient-norm clip and Adam step, plus one third of a repeat's GAE recompute with the
// current critic (recompute_adv, the reference's setting; per repeat of three minibatches the critic
// runs on the 400 states and on the ~70 next states that are not another step's state).
//
// FLOP count (analytic; one multiply-add = 2 FLOP; backward = 2 × forward, i.e. 4·MACs, the usual
// convention; the first layers need no input gradient, so the exact backward is ~5 % lower):
//   trunk MACs per sample (R§4.2, H = 320, stack 7, 25 obs + 9 actions per frame):
//     obs head    175·320 + 320·320                = 158 400
//     action head  63·320 + 320·320                = 122 560
//     combiner    640·213 + 213·213 + 213·213      = 227 058
//     trunk                                        = 508 018
//   actor  = trunk + 213·9 = 509 935 MACs;  critic = trunk + 213·1 = 508 231 MACs.
//   One repeat over the 400-sample collect (minibatches 128, 128, 144: Tianshou's merge_last):
//     PPO:   400 · 6 · (actor + critic)
//     SAPPS: + 400 · 6 · actor              (μ(s′), forward and backward)
//     CAPS:  + 400 · 6 · actor · 2          (μ(s′) and μ(s̄))
//     GAE recompute: 470 · 2 · critic       (V(s) of 400 states, V(s′) of the 70 that are not the
//                                            next step's s; forward only)
//   per gradient step = one repeat / 3.
#include <benchmark/benchmark.h>

#include "bench/clock_probe.hpp"
#include "bench/malloc_tuning.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <time.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "envs/ao/ao_config_io.hpp"
#include "envs/ao/ao_env.hpp"
#include "envs/env.hpp"
#include "envs/ao/frame_stack.hpp"
#include "envs/vector_env.hpp"
#include "rl/networks.hpp"
#include "rl/ppo.hpp"

namespace sapps {
namespace {

constexpr int kStack = 7, kObs = 25, kAct = 9, kEnvs = 50;
constexpr int kState = kStack * (kObs + kAct);  // 238

// A trivial env with the AO env's shapes: 25 observations from a cheap deterministic stream, 9
// actions in [-1, 1], 20-step episodes signalled as truncated.
class SyntheticEnv : public Env {
 public:
  explicit SyntheticEnv(int index)
      : index_(index), obs_space_(Box::uniform({kObs}, 0.0, 1.0, "float32")),
        act_space_(Box::uniform({kAct}, -1.0, 1.0)), rng_(1, uint64_t(index)) {}
  const Box& observation_space() const override { return obs_space_; }
  const Box& action_space() const override { return act_space_; }
  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) override {
    if (seed) rng_ = Rng(*seed, uint64_t(index_));
    t_ = 0;
    fill(obs);
    info.clear();
  }
  void step(const std::vector<double>& action, Transition& out) override {
    check_action(action, kAct);
    fill(out.obs);
    double r = 0;
    for (double a : action) r -= a * a;
    out.reward = r / kAct;
    out.terminated = false;
    out.truncated = ++t_ >= 20;
  }

 private:
  void fill(std::vector<double>& obs) {
    obs.resize(kObs);
    for (double& o : obs) o = double(float(rng_.uniform()));
  }
  int index_, t_ = 0;
  Box obs_space_, act_space_;
  Rng rng_;
};

AoConfig thesis_config() {
  return load_ao_config("thesis", {"sim.precision=float32", "atmosphere.velocity=50"}, SAPPS_CONFIG_DIR);
}

std::unique_ptr<VectorEnv> synthetic_envs() {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < kEnvs; ++i) envs.push_back(std::make_unique<FrameStack>(std::make_unique<SyntheticEnv>(i), kStack));
  return std::make_unique<VectorEnv>(std::move(envs), 1);
}

std::unique_ptr<VectorEnv> thesis_envs(const std::shared_ptr<const AoSystem>& system, int threads) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < kEnvs; ++i) envs.push_back(std::make_unique<FrameStack>(AoEnv::create(system, i, 1), kStack));
  return std::make_unique<VectorEnv>(std::move(envs), threads);
}

// The thesis's 50 m/s AO run (configs/ao/v50): H = 320, stack 7, 400 steps per collect, batch 128.
PpoRun ao_run(const std::string& regulariser, int repeat, int batch, int collects, int learner_threads = 1) {
  PpoRun run;
  run.learner_threads = learner_threads;
  run.network.kind = "ao";
  run.network.hidden = 320;
  run.regulariser.kind = regulariser;
  run.ppo.steps_per_collect = 400;
  run.ppo.repeat_per_collect = repeat;
  run.ppo.batch_size = batch;
  run.total_steps = int64_t(collects) * 400;
  run.steps_per_epoch = run.total_steps;  // one epoch, no evaluator, no out_dir
  run.eval_every_epochs = 1;
  run.seed = 3;
  run.stack = kStack;
  run.frame_obs_dim = kObs;
  return run;
}

double process_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Timed {
  double wall = 0, cpu = 0;
};

Timed timed_train(const PpoRun& run, VectorEnv& envs) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = process_cpu_s();
  const TrainSummary s = train_ppo(run, envs, {}, {});
  benchmark::DoNotOptimize(s.steps);
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), process_cpu_s() - c0};
}

constexpr double kActorMacs = 508018.0 + 213.0 * 9, kCriticMacs = 508018.0 + 213.0;
// Critic rows of one GAE recompute: V(s) of the 400 states, V(s′) of the 50 last steps' next states
// and of the 20 (= 50 · 8/20) steps that end a synthetic episode (the others are the next V(s)).
constexpr double kRecomputeRows = 400.0 + 50.0 + 20.0;

// LipsNet's Jacobian norm runs on the active units only, so its FLOPs depend on the data: not counted.
double flop_per_gradient_step(const std::string& reg) {
  if (reg == "lipsnet_g" || reg == "lipsnet_l") return 0;
  double per_repeat = 400.0 * 6.0 * (kActorMacs + kCriticMacs) + kRecomputeRows * 2.0 * kCriticMacs;
  if (reg == "sapps") per_repeat += 400.0 * 6.0 * kActorMacs;
  if (reg == "caps") per_repeat += 2.0 * 400.0 * 6.0 * kActorMacs;
  return per_repeat / 3.0;
}

// Time per gradient step: wall (the reported Time, manual) and process CPU (counter).
void BM_LearnerGradientStep(benchmark::State& state, const std::string& reg) {
  constexpr int kCollects = 3;  // 180 vs 9 gradient steps
  auto envs = synthetic_envs();
  double wall = 0, cpu = 0;
  for (auto _ : state) {
    const int threads = int(state.range(0));
    const Timed full = timed_train(ao_run(reg, 20, 128, kCollects, threads), *envs);
    const Timed base = timed_train(ao_run(reg, 1, 128, kCollects, threads), *envs);
    const double extra_steps = double(kCollects) * 3.0 * (20 - 1);
    wall = (full.wall - base.wall) / extra_steps;
    cpu = (full.cpu - base.cpu) / extra_steps;
    state.SetIterationTime(wall);
  }
  state.counters["us_per_gradient_step"] = wall * 1e6;
  state.counters["cpu_us_per_gradient_step"] = cpu * 1e6;
  state.counters["gradient_steps_per_s"] = 1.0 / wall;
  if (flop_per_gradient_step(reg) == 0) return;
  state.counters["GFLOP_per_s"] = flop_per_gradient_step(reg) / wall / 1e9;
  state.counters["GFLOP_per_s_cpu"] = flop_per_gradient_step(reg) / cpu / 1e9;
  state.counters["GFLOP_per_step"] = flop_per_gradient_step(reg) / 1e9;
}
BENCHMARK_CAPTURE(BM_LearnerGradientStep, ppo, std::string("none"))->ArgName("learner_threads")->Arg(1)->Arg(2)->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LearnerGradientStep, sapps, std::string("sapps"))->ArgName("learner_threads")->Arg(1)->Arg(2)->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LearnerGradientStep, caps, std::string("caps"))->ArgName("learner_threads")->Arg(1)->Arg(2)->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LearnerGradientStep, lipsnet_g, std::string("lipsnet_g"))->ArgName("learner_threads")->Arg(1)->Arg(2)->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LearnerGradientStep, lipsnet_l, std::string("lipsnet_l"))->ArgName("learner_threads")->Arg(1)->Arg(2)->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);

// Single-core SGEMM through LibTorch (C = A·B, float32, A M×K, B K×N), one thread as in train_ppo.
void BM_SgemmPeak(benchmark::State& state) {
  at::set_num_threads(1);
  if (auto* set = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(1);
  const int64_t M = state.range(0), K = state.range(1), N = state.range(2);
  at::manual_seed(1);
  const at::Tensor a = at::rand({M, K}), b = at::rand({K, N});
  at::Tensor c = at::empty({M, N});
  for (int i = 0; i < 3; ++i) at::mm_out(c, a, b);
  for (auto _ : state) {
    at::mm_out(c, a, b);
    benchmark::DoNotOptimize(c.data_ptr<float>());
  }
  state.counters["GFLOP_per_s"] =
      benchmark::Counter(2.0 * double(M) * double(K) * double(N) * double(state.iterations()) / 1e9,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SgemmPeak)->ArgNames({"M", "K", "N"})->Args({128, 640, 320})->Args({128, 320, 320})
    ->Args({128, 640, 213})->Args({128, 175, 320})->Args({1024, 1024, 1024})->Unit(benchmark::kMicrosecond);

// The simulator alone: one step of 50 thesis envs (float32, 50 m/s, frame stack 7) with random
// actions in [-1, 1]; time per env step (= VectorEnv step / 50). No policy (see BM_ActorInference).
void BM_Rollout50Envs(benchmark::State& state) {
  auto system = std::make_shared<const AoSystem>(thesis_config());
  auto envs = thesis_envs(system, int(state.range(0)));
  std::vector<double> obs, actions(size_t(kEnvs) * kAct);
  std::vector<Info> infos;
  envs->reset(1, obs, infos);
  Rng rng(2);
  VectorStep vs;
  for (int i = 0; i < 5; ++i) envs->step(actions, vs);
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    for (double& a : actions) a = rng.uniform(-1, 1);
    envs->step(actions, vs);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  state.counters["us_per_env_step"] = wall / double(state.iterations()) / kEnvs * 1e6;
  state.counters["env_steps_per_s"] =
      benchmark::Counter(double(kEnvs) * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Rollout50Envs)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// A collect through train_ppo on the thesis env (threads 1 or 2): 10 collects of 400 steps with
// repeat_per_collect 0 (no gradient step), so per env step it holds everything of a run that is not
// a gradient step: the thesis env step, 1/50 of a batch-50 actor forward and of the sampling, the
// rollout bookkeeping, and 1/400 of the per-collect GAE pass (2 × 400 critic forwards) and of the
// old log-probabilities (400 actor forwards). The same run on the synthetic env gives the non-
// simulator part; the difference is the simulator inside train_ppo. train_ppo's seeded reset of the
// 50 envs (timed separately) is taken out.
void BM_CollectThroughTrainPpo(benchmark::State& state) {
  constexpr int kCollects = 10;
  auto system = std::make_shared<const AoSystem>(thesis_config());
  auto real = thesis_envs(system, int(state.range(0)));
  auto synth = synthetic_envs();
  std::vector<double> obs;
  std::vector<Info> infos;
  real->reset(1, obs, infos);
  double all = 0, sim = 0, rest = 0, all_cpu = 0, rest_cpu = 0;
  for (auto _ : state) {
    const auto r0 = std::chrono::steady_clock::now();
    const double rc0 = process_cpu_s();
    real->reset(3, obs, infos);
    const double reset = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    const double reset_cpu = process_cpu_s() - rc0;
    const PpoRun run = ao_run("none", 0, 128, kCollects);
    const Timed a = timed_train(run, *real);
    const Timed b = timed_train(run, *synth);
    const double steps = kCollects * 400.0;
    all = (a.wall - reset) / steps;
    sim = (a.wall - b.wall - reset) / steps;
    rest = b.wall / steps;
    all_cpu = (a.cpu - reset_cpu) / steps;
    rest_cpu = b.cpu / steps;
    state.SetIterationTime(all * kEnvs);  // per VectorEnv step of 50 envs
  }
  state.counters["us_per_env_step"] = all * 1e6;
  state.counters["us_per_env_step_sim"] = sim * 1e6;
  state.counters["us_per_env_step_policy_gae"] = rest * 1e6;
  state.counters["env_steps_per_s"] = 1.0 / all;
  state.counters["cpu_us_per_env_step"] = all_cpu * 1e6;
  state.counters["cpu_us_per_env_step_sim"] = (all_cpu - rest_cpu) * 1e6;
  state.counters["cpu_us_per_env_step_policy_gae"] = rest_cpu * 1e6;
}
BENCHMARK(BM_CollectThroughTrainPpo)->ArgName("threads")->Arg(1)->Arg(2)->UseManualTime()->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// One test evaluation as exp/ runs it: a new system, 50 new thesis envs with their seeded reset and
// one 20-step episode each with random actions (the policy's 20 batch-50 forwards are
// BM_ActorInference/batch:50).
void BM_TestEpisodes50(benchmark::State& state) {
  const AoConfig c = thesis_config();
  Rng rng(4);
  for (auto _ : state) {
    auto system = std::make_shared<const AoSystem>(c);
    auto envs = thesis_envs(system, int(state.range(0)));
    std::vector<double> obs, actions(size_t(kEnvs) * kAct);
    std::vector<Info> infos;
    envs->reset(7, obs, infos);
    VectorStep vs;
    for (int t = 0; t < 20; ++t) {
      for (double& a : actions) a = rng.uniform(-1, 1);
      envs->step(actions, vs);
    }
    benchmark::DoNotOptimize(vs.obs.data());
  }
}
BENCHMARK(BM_TestEpisodes50)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()
    ->Iterations(5);

// μ(s) of the H = 320, stack-7 AO actor through LibTorch (c10::InferenceMode), batch 1 or 50.
void BM_ActorInference(benchmark::State& state) {
  const int batch = int(state.range(0));
  const PpoRun run = ao_run("none", 20, 128, 1);
  double us = 0;
  for (auto _ : state) {
    us = time_actor_inference_us(run, kState, kAct, batch, 2000);
    state.SetIterationTime(us * 1e-6);
  }
  state.counters["us_per_call"] = us;
  state.counters["us_per_sample"] = us / batch;
}
BENCHMARK(BM_ActorInference)->ArgName("batch")->Arg(1)->Arg(50)->UseManualTime()->Iterations(1)
    ->Unit(benchmark::kMicrosecond);


}  // namespace
}  // namespace sapps

// LipsNet's ‖∂f/∂x‖_F on the AO actor's combiner (640 → 213 → 213 → 213, float32, orthogonal init as
// in training), a 128-row minibatch of random inputs: the value alone (arg 0) and value + weight
// gradients (arg 1), one thread.
namespace sapps {
namespace {

void BM_LipsNetJacobianNorm(benchmark::State& state) {
  at::set_num_threads(1);
  if (auto* set = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(1);
  torch::manual_seed(5);
  DenseStack f(std::vector<int>{640, 213, 213, 213}, "relu");
  for (auto& l : f->layers) {
    torch::NoGradGuard ng;
    torch::nn::init::orthogonal_(l->weight, std::sqrt(2.0));
    l->bias.zero_();
  }
  const torch::Tensor x = torch::relu(torch::randn({128, 640}));  // the heads' ReLU outputs
  const bool backward = state.range(0) == 1;
  for (auto _ : state) {
    if (backward) {
      relu_mlp_jacobian_frobenius(f, x).sum().backward();
    } else {
      torch::NoGradGuard ng;
      benchmark::DoNotOptimize(relu_mlp_jacobian_frobenius(f, x).data_ptr<float>());
    }
  }
}
BENCHMARK(BM_LipsNetJacobianNorm)->ArgName("backward")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sapps
