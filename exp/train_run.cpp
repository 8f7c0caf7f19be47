#include "exp/train_run.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "control/controller.hpp"
#include "control/oracle_controller.hpp"
#include "core/atomic_file.hpp"
#include "core/config_registry.hpp"
#include "core/error.hpp"
#include "core/zip_verify.hpp"
#include "envs/ao/ao_env.hpp"
#include "envs/ao/frame_stack.hpp"
#include "exp/config_diff.hpp"
#include "exp/imitation_teachers.hpp"
#include "exp/run_folder.hpp"
#include "exp/task_config.hpp"
#include "exp/train_config_io.hpp"
#include "exp/tensorboard_writer.hpp"
#include "exp/train_envs.hpp"
#include "rl/imitation.hpp"
#include "rl/offpolicy.hpp"
#include "rl/smoothness.hpp"

namespace sapps {

uint64_t test_seed(const TrainConfig& c, uint64_t seed) { return seed + c.eval.seed_offset; }

namespace {

// Metrics of one set of test episodes: actions[e] = T × A executed actions, couplings and returns.
EvalResult summarise(const std::vector<std::vector<double>>& actions, const std::vector<double>& coupling_sums,
                     const std::vector<int>& lengths, const std::vector<double>& returns, int A, bool has_coupling) {
  EvalResult r;
  r.episodes = int(returns.size());
  double coupling = 0, steps = 0;
  for (size_t e = 0; e < returns.size(); ++e) {
    coupling += coupling_sums[e];
    steps += lengths[e];
    r.return_mean += returns[e] / double(returns.size());
    if (has_coupling) r.episode_couplings.push_back(lengths[e] > 0 ? coupling_sums[e] / lengths[e] : 0.0);
  }
  r.coupling_mean = steps > 0 && has_coupling ? coupling / steps : std::numeric_limits<double>::quiet_NaN();
  r.action_fluctuation = action_fluctuation(actions, A);
  // Sm per action dimension over the episodes, then the mean over dimensions (the reference has no
  // AO Sm; its MuJoCo code used dimension 0 only).
  // Episodes too short for a frequency axis (fewer than 4 steps: eval --set episode.steps) have no Sm.
  std::vector<size_t> signal_lengths;
  for (const auto& e : actions) signal_lengths.push_back(e.size() / size_t(std::max(A, 1)));
  if (smoothness_cut_length(signal_lengths) / 2 - 1 <= 0) {
    r.smoothness_sm = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  double sm = 0;
  for (int j = 0; j < A; ++j) {
    std::vector<std::vector<double>> signal(actions.size());
    for (size_t e = 0; e < actions.size(); ++e)
      for (size_t t = 0; t * A < actions[e].size(); ++t) signal[e].push_back(actions[e][t * A + j]);
    sm += smoothness_sm(signal) / A;
  }
  r.smoothness_sm = sm;
  return r;
}

// Keeps the first `epochs_kept` + 1 records (epochs 0..k) of metrics.jsonl and rewrites metrics.csv
// from them: a resumed run continues the logs from its checkpoint.
void trim_logs(const std::string& dir, int epochs_kept, std::vector<nlohmann::json>& kept) {
  std::ifstream in(dir + "/metrics.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      nlohmann::json j = nlohmann::json::parse(line);
      if (j.value("epoch", -1) <= epochs_kept) kept.push_back(j);
    } catch (const std::exception&) {
      break;  // a half-written last line of a killed run
    }
  }
}

// The last value of `key` in a run folder's metrics.jsonl (null when no record has a finite one).
nlohmann::json last_logged(const std::string& dir, const std::string& key) {
  nlohmann::json v = nullptr;
  std::ifstream in(dir + "/metrics.jsonl");
  for (std::string line; std::getline(in, line);) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object() && j.contains(key) && j[key].is_number() && std::isfinite(j[key].get<double>())) v = j[key];
  }
  return v;
}

const std::vector<std::string>& csv_columns() {
  static const std::vector<std::string> cols = {
      "epoch",        "steps",          "train_return", "test_coupling_mean", "test_return", "test_action_fluctuation",
      "test_sm",      "loss_clip",      "loss_vf",      "entropy",            "loss_reg",    "lipsnet_k",
      "update_action_fluctuation",      "steps_per_s",  "wall_s"};
  return cols;
}

std::string csv_line(const nlohmann::json& j) {
  std::string s;
  for (size_t i = 0; i < csv_columns().size(); ++i) {
    if (i) s += ",";
    const auto it = j.find(csv_columns()[i]);
    if (it != j.end() && !it->is_null()) s += it->dump();
  }
  return s + "\n";
}

double unix_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// A record's numbers as TensorBoard scalars: train/return, test/coupling_mean, loss/vf, ...
std::vector<std::pair<std::string, double>> tensorboard_scalars(const nlohmann::json& j) {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& [k, v] : j.items()) {
    if (!v.is_number() || k == "epoch" || k == "steps" || k == "wall_s") continue;
    std::string tag = k;
    for (const char* prefix : {"train_", "test_", "loss_"})
      if (k.rfind(prefix, 0) == 0) tag = std::string(prefix, std::strlen(prefix) - 1) + "/" + k.substr(std::strlen(prefix));
    if (k == "entropy") tag = "loss/entropy";
    if (k == "lipsnet_k") tag = "lipsnet/k";
    if (k == "steps_per_s") tag = "speed/steps_per_s";
    out.push_back({tag, v.get<double>()});
  }
  return out;
}

// metrics.jsonl, metrics.csv and the TensorBoard event file, all three rewritten from the kept
// records on --resume.
class EpochLogs {
 public:
  EpochLogs(const std::string& dir, bool resume, int resume_epoch)
      : dir_(dir), events_(dir + "/events.out.tfevents.sapps", unix_seconds()) {
    std::vector<nlohmann::json> kept;
    if (resume && resume_epoch >= 0) trim_logs(dir, resume_epoch, kept);
    std::string jsonl, csv;
    for (const auto& c : csv_columns()) csv += (csv.empty() ? "" : ",") + c;
    csv += "\n";
    for (const auto& j : kept) jsonl += j.dump() + "\n", csv += csv_line(j);
    write_file_atomically(dir + "/metrics.jsonl", jsonl);
    write_file_atomically(dir + "/metrics.csv", csv);
    jsonl_.open(dir + "/metrics.jsonl", std::ios::app);
    csv_.open(dir + "/metrics.csv", std::ios::app);
    for (const auto& j : kept) events_.scalars(j.value("steps", int64_t(0)), unix_seconds(), tensorboard_scalars(j));
  }
  void write(const nlohmann::json& j) {
    jsonl_ << j.dump() << "\n" << std::flush;
    csv_ << csv_line(j) << std::flush;
    events_.scalars(j.value("steps", int64_t(0)), unix_seconds(), tensorboard_scalars(j));
  }

 private:
  std::string dir_;
  std::ofstream jsonl_, csv_;
  TensorBoardWriter events_;
};

}  // namespace

PpoRun make_ppo_run(const TrainConfig& c, uint64_t seed) {
  PpoRun r;
  r.network = c.network;
  r.ppo = c.ppo;
  r.regulariser = c.regulariser;
  r.sapps = c.sapps;
  r.caps = c.caps;
  r.lipsnet = c.lipsnet;
  r.total_steps = c.train.total_steps;
  r.steps_per_epoch = c.train.steps_per_epoch;
  r.checkpoint_every_epochs = c.train.checkpoint_every_epochs;
  r.eval_every_epochs = c.eval.every_epochs;
  r.seed = seed;
  r.learner_threads = c.train.learner_threads;
  r.stack = task_config(c.env.kind).stack(c);
  r.frame_obs_dim = task_config(c.env.kind).frame_obs_dim(c);
  r.config_toml = train_config_to_toml(c);
  r.reset_after_eval = !task_config(c.env.kind).replayable();
  return r;
}

OffPolicyRun make_offpolicy_run(const TrainConfig& c, uint64_t seed) {
  OffPolicyRun r;
  r.offpolicy = c.offpolicy;
  r.regulariser = c.regulariser;
  r.sapps = c.sapps;
  r.caps = c.caps;
  r.stack = task_config(c.env.kind).stack(c);
  r.frame_obs_dim = task_config(c.env.kind).frame_obs_dim(c);
  r.total_steps = c.train.total_steps;
  r.steps_per_epoch = c.train.steps_per_epoch;
  r.checkpoint_every_epochs = c.train.checkpoint_every_epochs;
  r.eval_every_epochs = c.eval.every_epochs;
  r.seed = seed;
  r.config_toml = train_config_to_toml(c);
  return r;
}

// One test episode after another on a single env (a plant).
EvalResult evaluate_in_turn(const TrainConfig& c, uint64_t seed, PolicyView& policy, int n, const TrainEnvs& made) {
  const uint64_t ts = test_seed(c, seed);
  const std::unique_ptr<Env> env = made.make(0, ts);
  const int A = env->action_space().size();
  const auto& low = env->action_space().low;
  const auto& high = env->action_space().high;
  std::vector<std::vector<double>> actions(n);
  std::vector<double> coupling(n, 0.0), returns(n, 0.0), obs, mu;
  std::vector<double> act(static_cast<size_t>(A));
  std::vector<int> lengths(n, 0);
  Info info;
  Transition t;
  for (int e = 0; e < n; ++e) {
    env->reset(ts + uint64_t(e), obs, info);
    do {
      policy.mean_actions(obs, 1, mu);
      for (int j = 0; j < A; ++j) act[size_t(j)] = std::clamp(double(float(mu[size_t(j)])), low[j], high[j]);
      env->step(act, t);
      actions[e].insert(actions[e].end(), act.begin(), act.end());
      returns[e] += t.reward;
      ++lengths[e];
      obs = t.obs;
    } while (!t.terminated && !t.truncated);
  }
  return summarise(actions, coupling, lengths, returns, A, false);
}

EvalResult evaluate_policy(const TrainConfig& c, uint64_t seed, PolicyView& policy, int episodes, const TrainEnvs* made) {
  const int n = episodes > 0 ? episodes : c.eval.episodes;
  std::unique_ptr<TrainEnvs> own;
  if (!made) own = std::make_unique<TrainEnvs>(c), made = own.get();
  if (made->is_single_env()) return evaluate_in_turn(c, seed, policy, n, *made);
  const uint64_t ts = test_seed(c, seed);
  VectorEnv envs(made->make_many(n, ts), c.train.threads);
  const int A = envs.action_space().size();
  const auto& low = envs.action_space().low;
  const auto& high = envs.action_space().high;
  std::vector<double> obs, mu, act(size_t(n) * A);
  std::vector<Info> infos;
  envs.reset(ts, obs, infos);
  std::vector<std::vector<double>> actions(n);
  std::vector<double> coupling(n, 0.0), returns(n, 0.0);
  std::vector<int> lengths(n, 0);
  std::vector<uint8_t> done(n, 0);
  bool has_coupling = false;  // the AO env reports it; MuJoCo tasks do not
  VectorStep vs;
  for (int remaining = n; remaining > 0;) {
    policy.mean_actions(obs, n, mu);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < A; ++j) act[size_t(i) * A + j] = std::clamp(double(float(mu[size_t(i) * A + j])), low[j], high[j]);
    envs.step(act, vs);
    for (int i = 0; i < n; ++i) {
      if (done[i]) continue;
      actions[i].insert(actions[i].end(), act.begin() + size_t(i) * A, act.begin() + size_t(i + 1) * A);
      returns[i] += vs.rewards[i];
      if (vs.infos[i].has("coupling")) coupling[i] += vs.infos[i].get("coupling"), has_coupling = true;
      ++lengths[i];
      if (vs.terminated[i] || vs.truncated[i]) done[i] = 1, --remaining;
    }
    obs = vs.obs;
  }
  return summarise(actions, coupling, lengths, returns, A, has_coupling);
}

EvalResult evaluate_controller(const TrainConfig& c, uint64_t seed, const std::string& name, int episodes) {
  if (!task_config(c.env.kind).is_ao()) throw InputError("the " + name + " controller drives the AO env only (env.kind = " + c.env.kind + ")");
  const int n = episodes > 0 ? episodes : c.eval.episodes;
  auto system = std::make_shared<const AoSystem>(c.ao);
  const uint64_t ts = test_seed(c, seed);
  std::vector<std::vector<double>> actions(n);
  std::vector<double> coupling(n, 0.0), returns(n, 0.0);
  std::vector<int> lengths(n, 0);
  for (int i = 0; i < n; ++i) {
    auto env = AoEnv::create(system, i, ts);
    std::vector<double> obs;
    Info info;
    env->reset(ts, obs, info);  // the same screens as the policy's test episodes
    auto controller = make_controller(name, *system, ts + uint64_t(i));
    controller->reset(*env);
    Transition t;
    do {
      controller->step(*env, t);
      returns[i] += t.reward;
      if (t.info.has("coupling")) coupling[i] += t.info.get("coupling");
      ++lengths[i];
      actions[i].insert(actions[i].end(), env->action_space().size(), 0.0);  // no RL action
    } while (!t.terminated && !t.truncated);
  }
  return summarise(actions, coupling, lengths, returns, system->action_dim(), true);
}

nlohmann::json eval_json(const EvalResult& r) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"coupling_mean", num(r.coupling_mean)},
          {"return_mean", num(r.return_mean)},
          {"action_fluctuation", num(r.action_fluctuation)},
          {"sm", num(r.smoothness_sm)},
          {"episodes", r.episodes}};
}

namespace {

// The largest seed a config key can hold (the quadcopter's sim.seed, the test seeds).
constexpr uint64_t kMaxSeed = 9'000'000'000'000'000'000ull;

// Every epoch 0..epoch of metrics.jsonl must be there, once, before a resumed run appends to it:
// a log with a gap cannot be repaired (the records are gone), so the resume is refused.
void check_metrics_log(const std::string& dir, int epoch) {
  const std::string file = dir + "/metrics.jsonl";
  std::ifstream in(file);
  if (!in) throw FileError(file + ": missing; the checkpoint is at epoch " + std::to_string(epoch) +
                           " and its records cannot be rebuilt (start a new run in another --out)");
  std::vector<int> seen(size_t(epoch) + 1, 0);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    const int e = j.is_object() && j.contains("epoch") && j["epoch"].is_number_integer() ? j["epoch"].get<int>() : -1;
    if (e < 0) {
      if (in.peek() == EOF) break;  // the half-written last line of a killed run
      throw FileError(file + ": line " + std::to_string(n) + " is not an epoch record; the log cannot be trusted for --resume");
    }
    if (e <= epoch && seen[size_t(e)]++) throw FileError(file + ": line " + std::to_string(n) + " repeats epoch " + std::to_string(e));
  }
  for (int e = 0; e <= epoch; ++e)
    if (!seen[size_t(e)])
      throw FileError(file + ": epoch " + std::to_string(e) + " is missing (the checkpoint is at epoch " +
                      std::to_string(epoch) + "); the log cannot be repaired, start a new run in another --out");
}

// The summary of a run whose checkpoint is its last: the stored result.json when it is there and
// of this checkpoint (returned unchanged, not rewritten), else rebuilt from the last epoch's record
// (a run killed after its last checkpoint and before result.json) and written.
nlohmann::json finished_run_result(const std::string& dir, const LoadedPolicy::Progress& p, uint64_t seed) {
  std::ifstream stored(dir + "/result.json");
  if (stored) {
    const nlohmann::json j = nlohmann::json::parse(stored, nullptr, false);
    if (j.is_object() && j.contains("steps") && j["steps"].is_number_integer() && j["steps"].get<int64_t>() == p.steps)
      return j;
  }
  nlohmann::json last;
  std::ifstream in(dir + "/metrics.jsonl");
  for (std::string line; std::getline(in, line);) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object() && j.value("epoch", -1) == p.epoch) last = j;
  }
  if (!last.is_object() || !last.contains("test_return"))
    throw FileError(dir + "/metrics.jsonl: the run is finished but result.json is missing and epoch " + std::to_string(p.epoch) +
                    "'s record has no test metrics to rebuild it from (sapps eval --checkpoint measures them again)");
  auto field = [&](const char* k) { return last.contains(k) ? last[k] : nlohmann::json(nullptr); };
  auto finite = [&](const char* k) {
    const nlohmann::json v = field(k);
    return v.is_number() && std::isfinite(v.get<double>()) ? v : nlohmann::json(nullptr);
  };
  nlohmann::json out = {{"test_coupling_mean", finite("test_coupling_mean")},
                        {"test_action_fluctuation", finite("test_action_fluctuation")},
                        {"test_return", finite("test_return")},
                        {"test_sm", finite("test_sm")},
                        {"steps", p.steps},
                        {"epochs", p.epoch},
                        {"wall_s", field("wall_s")},
                        {"steps_per_s", field("steps_per_s")},
                        {"seed", seed},
                        {"resumed_from_epoch", p.epoch},
                        {"update_action_fluctuation", finite("update_action_fluctuation")},
                        {"rebuilt_from", "metrics.jsonl"}};
  write_file_atomically(dir + "/result.json", out.dump() + "\n");
  return out;
}

}  // namespace

nlohmann::json run_training(const TrainConfig& c, uint64_t seed, const std::string& out_dir, bool resume,
                            std::ostream& progress, bool tty, const std::string& init_from) {
  // ---- everything that can be refused without touching the disk ----
  const uint64_t test_span = c.eval.seed_offset + uint64_t(c.eval.episodes);
  if (seed > kMaxSeed - test_span)
    throw ConfigError("--seed", "must be at most " + std::to_string(kMaxSeed - test_span) +
                                    " (the test episodes use seeds up to --seed + eval.seed_offset + eval.episodes)");
  if (resume && !task_config(c.env.kind).replayable())
    throw InputError("--resume: a run on a plant cannot be resumed (its episodes cannot be replayed); start a new run, "
                     "e.g. from the checkpoint with --init-from");
  if (resume && c.train.algorithm != "ppo")
    throw InputError("--resume: " + c.train.algorithm + " runs cannot be resumed exactly (their replay buffer is not "
                     "checkpointed); start a new run in another --out");
  if (!init_from.empty() && c.train.algorithm != "ppo")
    throw InputError("--init-from: PPO runs only (train.algorithm = " + c.train.algorithm + ")");
  if (!init_from.empty() && !resume) {
    try {
      verify_zip_file(init_from);
    } catch (const FileError& e) {
      throw FileError(std::string("--init-from: ") + e.what());
    }
  }

  // A recorded teacher dataset is read and checked (rl/teacher_dataset.hpp) before anything is made,
  // and the place a dataset is to be written must exist: a finished run must not fail at its end.
  const TeacherDataset offline = c.train.algorithm == "imitation" && !c.imitation.dataset.empty()
                                     ? read_teacher_dataset(c.imitation.dataset)
                                     : TeacherDataset{};
  if (c.train.algorithm == "imitation" && !c.imitation.record.empty()) {
    const std::filesystem::path target(c.imitation.record);
    const std::filesystem::path parent = target.has_parent_path() ? target.parent_path() : ".";
    std::error_code ec;
    if (!std::filesystem::is_directory(parent, ec))
      throw ConfigError("imitation.record", "its folder " + parent.string() + " does not exist");
    if (std::filesystem::is_directory(target, ec)) throw ConfigError("imitation.record", c.imitation.record + " is a folder");
  }

  // ---- the folder: made, held by this process alone, and removed again if the run is refused ----
  const bool created = create_output_folder(out_dir, "--out");
  const RunFolderLock lock(out_dir);  // before the guard: a refused second run must not touch the first's files
  FreshFolderGuard guard(out_dir, created);
  PpoRun run = make_ppo_run(c, seed);
  run.out_dir = out_dir;
  const std::string ckpt = out_dir + "/checkpoint.pt";
  const bool have_checkpoint = std::filesystem::exists(ckpt);
  if (!resume && have_checkpoint) {
    guard.disarm();
    throw InputError(out_dir + " already holds a run (checkpoint.pt); use --resume to continue it or another --out");
  }
  if (resume) {
    guard.disarm();  // a resumed folder is the user's: never removed
    if (!have_checkpoint)
      throw FileError(out_dir + ": --resume, but there is no checkpoint.pt to continue from (a fresh run needs no "
                      "--resume; a run killed before its first checkpoint starts again without it)");
    // The stored configuration must be the one asked for: a resumed run is the same run.
    const std::string stored = LoadedPolicy::stored_config(ckpt);
    if (const auto d = first_config_difference(stored, run.config_toml))
      throw ConfigError(d->key, "--resume: the checkpoint was trained with " + d->key + " = " + d->a + ", this run asks for " +
                                    d->b + " (" + out_dir + "/config.toml holds the run's configuration)");
    const LoadedPolicy::Progress p = LoadedPolicy::stored_progress(ckpt);
    check_metrics_log(out_dir, p.epoch);
    if (p.steps >= c.train.total_steps) return finished_run_result(out_dir, p, seed);
  }
  run.resume = resume;
  run.init_from = run.resume ? "" : init_from;
  write_file_atomically(out_dir + "/config.toml", run.config_toml);

  const TrainEnvs made(c);
  VectorEnv envs(made.make_many(c.train.envs, seed), c.train.threads);

  std::unique_ptr<EpochLogs> logs;
  bool logs_open = false;
  EpochSink sink = [&](const nlohmann::json& rec) {
    guard.disarm();  // from its first record on, the run is kept, even if it fails later
    if (!logs_open) {
      // The first record after a resume is the epoch after the checkpoint's.
      logs = std::make_unique<EpochLogs>(out_dir, run.resume, rec.value("epoch", 0) - 1);
      logs_open = true;
    }
    logs->write(rec);
    if (!tty) {
      progress << "epoch " << rec.value("epoch", 0) << " steps " << rec.value("steps", int64_t(0));
      if (rec.contains("test_coupling_mean") && rec["test_coupling_mean"].is_number() &&
          std::isfinite(rec["test_coupling_mean"].get<double>()))
        progress << " test_coupling " << rec["test_coupling_mean"].get<double>();
      else if (rec.contains("test_return") && rec["test_return"].is_number())
        progress << " test_return " << rec["test_return"].get<double>();
      progress << " steps/s " << rec.value("steps_per_s", 0.0) << std::endl;
    }
  };
  auto show = [&](int64_t steps, int64_t total, double rate) {
    if (!tty) return;
    const double frac = total > 0 ? double(steps) / double(total) : 1.0;
    const int width = 30, filled = int(frac * width);
    const double eta = rate > 0 ? double(total - steps) / rate : 0.0;
    char buf[160];
    std::snprintf(buf, sizeof buf, "\r[%-*s] %5.1f%%  %lld/%lld steps  %.0f steps/s  ETA %dm%02ds ", width,
                  std::string(size_t(filled), '#').c_str(), 100 * frac, (long long)steps, (long long)total, rate,
                  int(eta) / 60, int(eta) % 60);
    progress << buf << std::flush;
  };
  Evaluator evaluate = [&](PolicyView& p) { return evaluate_policy(c, seed, p, 0, &made); };
  TrainSummary s;
  if (c.train.algorithm == "ppo") {
    s = train_ppo(run, envs, evaluate, sink, show);
  } else if (c.train.algorithm == "imitation") {
    // The teacher sees what the student cannot: the true phase, a wavefront sensor.
    const std::unique_ptr<Teacher> teacher = make_ao_teacher(c.imitation.teacher, *made.ao_system(), envs.size(), seed);
    TeacherDataset recorded;
    s = train_imitation(run, c.imitation, envs, *teacher, offline, evaluate, sink, show,
                        c.imitation.record.empty() ? nullptr : &recorded);
    if (!c.imitation.record.empty()) write_teacher_dataset(c.imitation.record, recorded);
  } else {
    OffPolicyRun off = make_offpolicy_run(c, seed);
    off.out_dir = out_dir;
    if (c.train.algorithm == "sac") s = train_sac(off, envs, evaluate, sink, show);
    if (c.train.algorithm == "td3") s = train_td3(off, envs, evaluate, sink, show);
    if (c.train.algorithm == "ddpg") s = train_ddpg(off, envs, evaluate, sink, show);
  }
  if (tty) progress << "\n";
  nlohmann::json out = {{"test_coupling_mean", eval_json(s.last_eval)["coupling_mean"]},
                        {"test_action_fluctuation", eval_json(s.last_eval)["action_fluctuation"]},
                        {"test_return", eval_json(s.last_eval)["return_mean"]},
                        {"test_sm", eval_json(s.last_eval)["sm"]},
                        {"steps", s.steps},
                        {"epochs", s.epochs},
                        {"wall_s", s.wall_s},
                        {"steps_per_s", s.steps_per_s},
                        {"seed", seed},
                        {"resumed_from_epoch", s.resumed_from_epoch},
                        {"update_action_fluctuation", last_logged(out_dir, "update_action_fluctuation")}};
  write_file_atomically(out_dir + "/result.json", out.dump() + "\n");
  return out;
}

TrainConfig checkpoint_config(const std::string& checkpoint, const std::string& config_dir,
                              const std::vector<std::string>& overrides) {
  const std::string toml = LoadedPolicy::stored_config(checkpoint);
  const std::string tmp = std::filesystem::temp_directory_path() / ("sapps-ckpt-" + std::to_string(::getpid()) + ".toml");
  write_file_atomically(tmp, toml);
  TrainConfig c;
  try {
    c = load_train_config(tmp, overrides, config_dir);
  } catch (...) {
    std::filesystem::remove(tmp);
    throw;
  }
  std::filesystem::remove(tmp);
  return c;
}

nlohmann::json evaluate_checkpoint(const std::string& checkpoint, int episodes, uint64_t seed,
                                   const std::string& config_dir, const std::vector<std::string>& overrides,
                                   bool per_episode) {
  // The checkpoint fixes the networks and the env's spaces; the test conditions may change.
  for (const std::string& o : overrides) {
    const std::string key = config_detail::split_assignment(o, " (in --set '" + o + "')").first;
    if (!key.starts_with("eval.") && !key.starts_with("atmosphere.") && !key.starts_with("pass.") && !key.starts_with("episode."))
      throw ConfigError(key, "sapps eval changes only eval.*, atmosphere.*, pass.* and episode.* keys (the checkpoint "
                             "fixes the networks and the env's spaces)");
  }
  const TrainConfig c = checkpoint_config(checkpoint, config_dir, overrides);
  PpoRun run = make_ppo_run(c, seed);
  // The env's spaces decide the dimensions.
  const TrainEnvs made(c);
  const std::unique_ptr<Env> probe = made.make(0, seed);
  const int S = probe->observation_space().size(), A = probe->action_space().size();
  std::unique_ptr<PolicyView> policy;
  if (c.train.algorithm == "ppo" || c.train.algorithm == "imitation") {  // both write PPO checkpoints
    policy = LoadedPolicy::load(checkpoint, S, A, run);
  } else {
    policy = load_offpolicy_policy(checkpoint, S, A, make_offpolicy_run(c, seed));
  }
  const EvalResult r = evaluate_policy(c, seed, *policy, episodes, &made);
  nlohmann::json j = eval_json(r);
  if (task_config(c.env.kind).is_ao()) {
    const EvalResult flat = evaluate_controller(c, seed, "flat", episodes);
    j["flat_coupling_mean"] = eval_json(flat)["coupling_mean"];
    if (per_episode) {
      // Every episode's coupling, the policy's beside the classical controllers' on the same screens.
      j["coupling_per_episode"] = r.episode_couplings;
      j["baselines"]["flat"] = flat.episode_couplings;
      for (const char* name : {"shack-hartmann", "oracle"})
        j["baselines"][name] = evaluate_controller(c, seed, name, episodes).episode_couplings;
      const auto& system = made.ao_system();  // the test envs' own (no second AoSystem)
      if (system->leo_pass()) {  // test env i's first episode flies window i mod pass.windows
        for (int w = 0; w < c.ao.pass.windows; ++w) {
          const AoSystem::PassWindow pw = system->pass_window(w);
          j["pass_windows"].push_back({{"window", w}, {"time", pw.time}, {"elevation", pw.elevation * 180 / M_PI}});
        }
      }
    }
  }
  j["seed"] = seed;
  j["overrides"] = overrides;
  return j;
}

}  // namespace sapps
