// Teacher–student training (rl/imitation.cpp) on the AO env: the data it keeps pairs every state
// with the teacher's action on that very state, in behaviour cloning and in the DAgger rounds in
// which the student drives the mirror.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "control/controller.hpp"
#include "control/oracle_controller.hpp"
#include "control/shack_hartmann_controller.hpp"
#include "core/error.hpp"
#include "envs/ao/ao_env.hpp"
#include "envs/ao/frame_stack.hpp"
#include "exp/imitation_teachers.hpp"
#include "exp/train_config_io.hpp"
#include "exp/train_envs.hpp"
#include "exp/train_run.hpp"
#include "rl/imitation.hpp"

using namespace sapps;

namespace {

// Asks the run's teacher, and notes beside its answer the env's own stacked state at that moment
// and what a second, independent oracle says of the same env.
class Witness : public Teacher {
 public:
  Witness(std::unique_ptr<Teacher> inner, const AoSystem& system) : inner_(std::move(inner)), oracle_(system, true) {}
  std::string name() const override { return inner_->name(); }
  void label(VectorEnv& envs, int env, std::vector<double>& action) override {
    inner_->label(envs, env, action);
    auto& stacked = dynamic_cast<FrameStack&>(envs.env(env));
    std::vector<double> s;
    stacked.current_state(s);
    states.insert(states.end(), s.begin(), s.end());
    labels.insert(labels.end(), action.begin(), action.end());
    const auto& independent = oracle_.action_for(dynamic_cast<const AoEnv&>(stacked.inner()));
    worst_disagreement = std::max(worst_disagreement, largest_difference(independent, action));
  }
  void episode_ended(int env) override { inner_->episode_ended(env); }
  bool can_relabel() const override { return inner_->can_relabel(); }
  void relabel(VectorEnv& envs, int env, std::vector<double>& action) override { inner_->relabel(envs, env, action); }
  static double largest_difference(const std::vector<double>& a, const std::vector<double>& b) {
    double d = a.size() == b.size() ? 0.0 : 1e300;
    for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::abs(a[i] - b[i]));
    return d;
  }
  std::vector<float> states, labels;
  double worst_disagreement = 0;

 private:
  std::unique_ptr<Teacher> inner_;
  OracleController oracle_;
};

// A tiny oracle-taught run (3 envs; cloning and two DAgger rounds of 24 env steps, one epoch each)
// with the Witness around its teacher; `keys` are added to the preset's.
struct WitnessedOracleRun {
  static constexpr int kEnvs = 3;
  explicit WitnessedOracleRun(std::vector<std::string> keys)
      : c(config(std::move(keys))), made(c), envs(made.make_many(kEnvs, 5), 1),
        witness(make_ao_teacher("oracle", *made.ao_system(), kEnvs, 5), *made.ao_system()) {
    PpoRun run = make_ppo_run(c, 5);
    train_imitation(run, c.imitation, envs, witness, TeacherDataset{}, nullptr, nullptr, nullptr, &kept);
  }
  static TrainConfig config(std::vector<std::string> keys) {
    keys.insert(keys.begin(), {"train.envs=3", "train.steps_per_epoch=24", "network.hidden=16", "imitation.clone_steps=24",
                               "imitation.rounds=2", "imitation.round_steps=24", "imitation.epochs=1"});
    return load_train_config("ao/imitation/oracle", keys, SAPPS_CONFIG_DIR);
  }
  TrainConfig c;
  TrainEnvs made;
  VectorEnv envs;
  Witness witness;
  TeacherDataset kept;
};

}  // namespace

TEST(Imitation, EveryStoredLabelIsTheTeachersActionOnTheStateBesideIt) {
  const int N = WitnessedOracleRun::kEnvs, steps_per_round = 8;  // 8 steps of 3 envs per collection; episodes are 20 steps
  WitnessedOracleRun r({"imitation.teacher_share=0.5"});
  VectorEnv& envs = r.envs;
  const Witness& witness = r.witness;
  const TeacherDataset& kept = r.kept;

  const int S = envs.observation_space().size(), A = envs.action_space().size();
  ASSERT_EQ(kept.rows(), int64_t(3 * steps_per_round * N));
  EXPECT_EQ(kept.state_dim, S);
  EXPECT_EQ(kept.stack, 7);
  EXPECT_EQ(kept.teacher, "oracle");
  // The same states (from the envs themselves, not from the loop's copy) with the same labels, in order.
  ASSERT_EQ(witness.states.size(), kept.states.size());
  EXPECT_EQ(witness.states, kept.states);
  EXPECT_EQ(witness.labels, kept.labels);
  EXPECT_EQ(witness.worst_disagreement, 0.0);  // an independent oracle on the same env says the same
  // In the DAgger rounds the student drove the mirror: the action the next state records as executed
  // is, for some rows, not the label (the teacher's action was recorded, not the one run).
  // The newest action frame is the state's last A values; an episode's last step is followed by a reset.
  int student_acted = 0;
  for (int t = steps_per_round; t + 1 < 3 * steps_per_round; ++t) {
    if ((t + 1) % 20 == 0) continue;
    for (int i = 0; i < N; ++i) {
      const float* label = kept.labels.data() + size_t(t * N + i) * A;
      const float* executed = kept.states.data() + size_t((t + 1) * N + i) * S + (S - A);
      bool differs = false;
      for (int j = 0; j < A; ++j) differs = differs || std::abs(std::clamp(label[j], -1.f, 1.f) - executed[j]) > 1e-6f;
      student_acted += differs;
    }
  }
  EXPECT_GT(student_acted, 10);
  // In behaviour cloning the teacher acted: the executed action is its label (within the box).
  for (int t = 0; t + 1 < steps_per_round; ++t)
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < A; ++j)
        EXPECT_FLOAT_EQ(kept.states[size_t((t + 1) * N + i) * S + (S - A) + j],
                        std::clamp(kept.labels[size_t(t * N + i) * A + j], -1.f, 1.f))
            << t << " " << i << " " << j;
}

// imitation.label = scored: a row's label is the oracle on the atmosphere its action was scored on,
// i.e. what the oracle says of the same env one step later (before that step), except where the
// episode ended and the env was reset; the last rows are what the oracle says of the envs at the end.
TEST(Imitation, ScoredLabelsAreTheOracleOnTheAtmosphereOfTheStep) {
  const int N = WitnessedOracleRun::kEnvs, T = 3 * 24 / N;  // steps per env: three collections of 24 env steps
  WitnessedOracleRun r({"imitation.label=scored", "atmosphere.velocity=500"});
  VectorEnv& envs = r.envs;
  const Witness& witness = r.witness;
  const TeacherDataset& kept = r.kept;
  const TrainEnvs& made = r.made;
  const int A = envs.action_space().size();
  ASSERT_EQ(kept.rows(), int64_t(T * N));
  EXPECT_EQ(witness.states, kept.states);  // the states are still the visited ones
  int moved = 0;
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < A; ++j) {
        const float scored = kept.labels[size_t(t * N + i) * A + j];
        const float before = witness.labels[size_t(t * N + i) * A + j];
        if (t + 1 == T) continue;
        const bool ended = (t + 1) % 20 == 0;
        EXPECT_EQ(scored, ended ? before : witness.labels[size_t((t + 1) * N + i) * A + j]) << t << " " << i << " " << j;
        moved += scored != before;
      }
  EXPECT_GT(moved, T * N * A / 2);  // at 500 m/s the screen moves 5 cm a step: the labels differ
  OracleController oracle(*made.ao_system(), true);
  for (int i = 0; i < N; ++i) {
    const auto& now = oracle.action_for(dynamic_cast<const AoEnv&>(dynamic_cast<FrameStack&>(envs.env(i)).inner()));
    for (int j = 0; j < A; ++j) EXPECT_EQ(kept.labels[size_t((T - 1) * N + i) * A + j], float(now[size_t(j)])) << i << " " << j;
  }
}

TEST(Imitation, ScoredLabelsNeedTheOracle) {
  try {
    load_train_config("ao/imitation/oracle", {"imitation.label=scored", "imitation.teacher=shack_hartmann"}, SAPPS_CONFIG_DIR);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "imitation.label");
  }
}

// The Shack–Hartmann teacher is the closed loop's own integrator: on a student's run its labels are
// the commands the loop would have set, step by step, whatever the student did to the mirror.
TEST(Imitation, TheShackHartmannTeacherLabelsWithTheClosedLoopsCommands) {
  const int N = 2;
  const TrainConfig c = load_train_config("ao/imitation/oracle", {"train.envs=2", "imitation.teacher=shack_hartmann"},
                                          SAPPS_CONFIG_DIR);
  const TrainEnvs made(c);
  const AoSystem& system = *made.ao_system();
  VectorEnv envs(made.make_many(N, 9), 1), twins(made.make_many(N, 9), 1);
  auto teacher = make_ao_teacher("shack_hartmann", system, N, 9);
  EXPECT_EQ(teacher->name(), "shack-hartmann");
  std::vector<double> obs, label, zero(size_t(N) * envs.action_space().size(), 0.0);
  std::vector<Info> infos;
  VectorStep vs;
  envs.reset(9, obs, infos);
  // The closed loop on a twin of env 0: ShackHartmannController::step drives its mirror with its commands.
  twins.reset(9, obs, infos);
  auto loop = make_controller("shack-hartmann", system, 9);
  AoEnv& twin_ao = dynamic_cast<AoEnv&>(dynamic_cast<FrameStack&>(twins.env(0)).inner());
  loop->reset(twin_ao);
  std::vector<double> want(envs.action_space().size());
  Transition t;
  for (int step = 0; step < 5; ++step) {
    teacher->label(envs, 0, label);
    loop->step(twin_ao, t);  // the same atmosphere: the student's mirror (here flat) does not enter
    const auto& commands = dynamic_cast<ShackHartmannController&>(*loop).commands();
    system.action_from_actuators(commands.data(), want.data());
    ASSERT_EQ(label.size(), want.size());
    for (size_t j = 0; j < want.size(); ++j) EXPECT_DOUBLE_EQ(label[j], want[j]) << step << " " << j;
    teacher->label(envs, 1, label);
    envs.step(zero, vs);
  }
  EXPECT_GT(Witness::largest_difference(label, std::vector<double>(label.size(), 0.0)), 0.0);
  EXPECT_THROW(make_ao_teacher("bench", system, N, 9), ConfigError);
}
