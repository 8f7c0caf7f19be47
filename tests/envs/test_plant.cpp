// The plant protocol end to end against tools/plant_bridge.py's simulated plant, over stdin/stdout
// and over TCP, and the failures: a plant that dies, answers late, sends garbage, speaks another
// version, refuses a command, or never reads. Each failure must raise a clear PlantError, leave the
// caller's data as it was, and send the safe stop when the link is still up.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "envs/plant/plant_env.hpp"
#include "envs/quadcopter/quadcopter_env.hpp"

using namespace sapps;

namespace {

const std::string kPython = "/usr/bin/python3";
const std::string kBridge = std::string(SAPPS_CONFIG_DIR) + "/../tools/plant_bridge.py";

std::string temp_file(const std::string& name) {
  const std::string path = ::testing::TempDir() + "sapps_plant_" + name + "_" + std::to_string(::getpid());
  std::remove(path.c_str());
  return path;
}

std::vector<std::string> bridge(std::vector<std::string> args) {
  std::vector<std::string> argv = {kPython, kBridge};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

int count(const std::vector<std::string>& lines, const std::string& what) {
  return int(std::count(lines.begin(), lines.end(), what));
}

double action_at(int k) { return 0.25 * std::sin(0.17 * k) + 0.05; }  // sometimes beyond the bound

// 100 steps on the plant and on the C++ env with the same seed: the same trajectory.
void expect_same_episode(PlantEnv& plant, const QuadcopterConfig& config, uint64_t seed) {
  QuadcopterEnv sim(config);
  std::vector<double> po, so;
  Info pi, si;
  plant.reset(seed, po, pi);
  sim.reset(seed, so, si);
  ASSERT_EQ(po.size(), 2u);
  EXPECT_NEAR(po[0], so[0], 1e-12);
  Transition pt, st;
  for (int k = 1; k <= 100; ++k) {
    plant.step({action_at(k)}, pt);
    sim.step({action_at(k)}, st);
    ASSERT_EQ(pt.obs.size(), 2u);
    // The bridge's sim is the same arithmetic and the same RNG, and JSON carries doubles exactly.
    EXPECT_NEAR(pt.obs[0], st.obs[0], 1e-12) << "step " << k;
    EXPECT_NEAR(pt.obs[1], st.obs[1], 1e-12) << "step " << k;
    EXPECT_NEAR(pt.reward, st.reward, 1e-12) << "step " << k;
    EXPECT_NEAR(pt.info.get("height"), st.info.get("height"), 1e-12);
    EXPECT_EQ(pt.terminated, st.terminated);
    EXPECT_EQ(pt.truncated, k == 100) << "step " << k;
  }
}

void expect_announced_spaces(const PlantEnv& env) {
  EXPECT_EQ(env.plant_name(), "sim-hover");
  EXPECT_DOUBLE_EQ(env.rate_hz(), 10.0);
  EXPECT_EQ(env.max_steps(), 100);
  EXPECT_EQ(env.observation_space().shape, std::vector<int>{2});
  EXPECT_TRUE(std::isinf(env.observation_space().low[0]));  // null in JSON: unbounded
  EXPECT_DOUBLE_EQ(env.observation_space().high[1], 0.2);
  EXPECT_EQ(env.action_space().shape, std::vector<int>{1});
  EXPECT_DOUBLE_EQ(env.action_space().low[0], -0.2);
  EXPECT_DOUBLE_EQ(env.action_space().high[0], 0.2);
}

// A Transition the failed call must not touch.
Transition sentinel() {
  Transition t;
  t.obs = {42.0, 43.0};
  t.reward = -7;
  t.info.set("mine", 1);
  return t;
}

void expect_untouched(const Transition& t) {
  EXPECT_EQ(t.obs, (std::vector<double>{42.0, 43.0}));
  EXPECT_EQ(t.reward, -7);
  EXPECT_TRUE(t.info.has("mine"));
}

std::string step_error(PlantEnv& env, Transition& t, double action = 0.1) {
  try {
    env.step({action}, t);
  } catch (const PlantError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

}  // namespace

TEST(Plant, EpisodeOverStdioMatchesTheCppEnv) {
  const std::string log = temp_file("stdio");
  {
    PlantEnv env(PlantLink::spawn(bridge({"--log", log})));
    expect_announced_spaces(env);
    expect_same_episode(env, QuadcopterConfig{}, 7);
    expect_same_episode(env, QuadcopterConfig{}, 8);  // a second episode on the same link
    env.close();
  }
  const auto lines = read_lines(log);
  EXPECT_EQ(count(lines, "hello"), 1);
  EXPECT_EQ(count(lines, "reset"), 2);
  EXPECT_EQ(count(lines, "step"), 200);
  EXPECT_EQ(count(lines, "close"), 1);
  EXPECT_EQ(count(lines, "stop"), 0);
}

TEST(Plant, RealisticSimMatchesTheCppEnv) {
  QuadcopterConfig c;
  c.realistic.enabled = true;
  c.realistic.delay_steps = 1;
  PlantEnv env(PlantLink::spawn(bridge({"--realistic", "--delay-steps", "1"})));
  expect_same_episode(env, c, 3);
}

TEST(Plant, EpisodeOverTcp) {
  const std::string log = temp_file("tcp");
  const std::string cmd = kPython + " " + kBridge + " --tcp 0 --log " + log;
  FILE* server = popen(cmd.c_str(), "r");
  ASSERT_NE(server, nullptr);
  char line[256] = {0};
  ASSERT_NE(std::fgets(line, sizeof line, server), nullptr) << "the bridge did not start";
  int port = 0;
  ASSERT_EQ(std::sscanf(line, "{\"listening\": %d}", &port), 1) << line;
  {
    PlantEnv env(PlantLink::connect("127.0.0.1", port, 5.0));
    EXPECT_CONTAINS(env.link().name(), "tcp 127.0.0.1:");
    expect_announced_spaces(env);
    expect_same_episode(env, QuadcopterConfig{}, 11);
    env.close();
  }
  EXPECT_EQ(pclose(server), 0);
  const auto lines = read_lines(log);
  EXPECT_EQ(count(lines, "step"), 100);
  EXPECT_EQ(count(lines, "close"), 1);
}

TEST(Plant, TcpConnectionRefusedIsAClearError) {
  // Port 1 on localhost: nobody listens there.
  try {
    PlantLink::connect("127.0.0.1", 1, 2.0);
    FAIL() << "connected";
  } catch (const PlantError& e) {
    EXPECT_CONTAINS(e.what(), "tcp 127.0.0.1:1");
  }
}

TEST(Plant, PlantDyingMidEpisodeIsAClearErrorAndLosesNothing) {
  const std::string log = temp_file("die");
  PlantEnv env(PlantLink::spawn(bridge({"--die-after", "5", "--log", log})));
  std::vector<double> obs;
  Info info;
  env.reset(1, obs, info);
  Transition t;
  for (int k = 0; k < 5; ++k) env.step({0.1}, t);
  Transition kept = sentinel();
  const std::string e = step_error(env, kept);
  EXPECT_CONTAINS(e, "step: end of file");
  EXPECT_CONTAINS(e, "link down, no safe stop sent");
  EXPECT_CONTAINS(e, "exited with code 3");
  expect_untouched(kept);
  EXPECT_TRUE(env.failed());
  // Every later call says why the env is unusable.
  EXPECT_CONTAINS(step_error(env, kept), "failed earlier");
  EXPECT_THROW(env.reset(1, obs, info), PlantError);
}

TEST(Plant, LateReplyTimesOutWithinTheStatedBoundAndStops) {
  const std::string log = temp_file("late");
  PlantTimeouts timeouts;
  timeouts.step = 0.3;
  timeouts.stop = 3.0;
  {
    PlantEnv env(PlantLink::spawn(bridge({"--delay-ms", "1200", "--log", log})), timeouts);
    std::vector<double> obs;
    Info info;
    env.reset(1, obs, info);
    Transition kept = sentinel();
    const auto t0 = std::chrono::steady_clock::now();
    const std::string e = step_error(env, kept);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_CONTAINS(e, "step: no reply within 0.3 s");
    // The stop is queued behind the late step (1.2 s), then acknowledged at once; the late step's
    // reply is recognised by its id and skipped.
    EXPECT_CONTAINS(e, "safe stop sent and acknowledged");
    EXPECT_GE(elapsed, 0.3);
    EXPECT_LT(elapsed, timeouts.step + timeouts.stop);  // the bound: step + stop timeouts
    expect_untouched(kept);
  }
  const auto lines = read_lines(log);
  EXPECT_EQ(count(lines, "stop"), 1);
}

TEST(Plant, StopThatIsNeverAcknowledgedStillEndsInTime) {
  PlantTimeouts timeouts;
  timeouts.step = 0.2;
  timeouts.stop = 0.3;
  PlantEnv env(PlantLink::spawn(bridge({"--delay-ms", "1500"})), timeouts);
  std::vector<double> obs;
  Info info;
  env.reset(1, obs, info);
  Transition t;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string e = step_error(env, t);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_CONTAINS(e, "safe stop sent, not acknowledged");
  EXPECT_LT(elapsed, timeouts.step + timeouts.stop + 0.2);
}

TEST(Plant, GarbageReplyIsAClearErrorAndStops) {
  const std::string log = temp_file("garbage");
  {
    PlantEnv env(PlantLink::spawn(bridge({"--garbage-after", "3", "--log", log})));
    std::vector<double> obs;
    Info info;
    env.reset(1, obs, info);
    Transition t;
    for (int k = 0; k < 3; ++k) env.step({0.1}, t);
    Transition kept = sentinel();
    const std::string e = step_error(env, kept);
    EXPECT_CONTAINS(e, "step: malformed JSON in the reply: '{\"id\": 6, \"ok\": tru'");
    EXPECT_CONTAINS(e, "safe stop sent and acknowledged");
    expect_untouched(kept);
  }
  const auto lines = read_lines(log);
  EXPECT_EQ(count(lines, "step"), 4);
  EXPECT_EQ(count(lines, "stop"), 1);
}

TEST(Plant, VersionMismatchIsAClearErrorAndStops) {
  const std::string log = temp_file("version");
  try {
    PlantEnv env(PlantLink::spawn(bridge({"--protocol", "2", "--log", log})));
    FAIL() << "no error";
  } catch (const PlantError& e) {
    EXPECT_CONTAINS(e.what(), "hello: protocol version mismatch: the plant speaks 2, sapps speaks 1");
    EXPECT_CONTAINS(e.what(), "safe stop sent and acknowledged");
  }
  EXPECT_EQ(count(read_lines(log), "stop"), 1);
}

TEST(Plant, RefusedCommandIsAClearErrorAndStops) {
  // After the 100th step the plant has landed: one more step is refused.
  const std::string log = temp_file("refused");
  {
    PlantEnv env(PlantLink::spawn(bridge({"--log", log})));
    std::vector<double> obs;
    Info info;
    env.reset(1, obs, info);
    Transition t;
    for (int k = 0; k < 100; ++k) env.step({0.1}, t);
    EXPECT_TRUE(t.truncated);
    const std::string e = step_error(env, t);
    EXPECT_CONTAINS(e, "step: the plant refused it: \"not flying: reset first\"");
    EXPECT_CONTAINS(e, "safe stop sent and acknowledged");
  }
  EXPECT_EQ(count(read_lines(log), "stop"), 1);
}

TEST(Plant, BadActionIsAnInputErrorAndSendsNothing) {
  const std::string log = temp_file("bad_action");
  {
    PlantEnv env(PlantLink::spawn(bridge({"--log", log})));
    std::vector<double> obs;
    Info info;
    env.reset(1, obs, info);
    Transition t;
    try {
      env.step({std::nan("")}, t);
      FAIL() << "no error";
    } catch (const InputError& e) {
      EXPECT_CONTAINS(e.what(), "action[0]");
    }
    EXPECT_THROW(env.step({0.1, 0.2}, t), InputError);
    env.step({0.1}, t);  // still usable
    EXPECT_FALSE(env.failed());
  }
  const auto lines = read_lines(log);
  EXPECT_EQ(count(lines, "step"), 1);
  EXPECT_EQ(count(lines, "stop"), 0);
}

TEST(Plant, ExplicitStopThenResetFliesAgain) {
  const std::string log = temp_file("stop");
  {
    PlantEnv env(PlantLink::spawn(bridge({"--log", log})));
    std::vector<double> obs;
    Info info;
    Transition t;
    env.reset(1, obs, info);
    env.step({0.1}, t);
    env.stop("operator");
    env.reset(std::nullopt, obs, info);
    env.step({0.1}, t);
    EXPECT_FALSE(env.failed());
  }
  const auto lines = read_lines(log);
  EXPECT_EQ(count(lines, "stop"), 1);
  EXPECT_EQ(count(lines, "close"), 1);  // the destructor closes the session
}

TEST(Plant, PlantThatNeverReadsCannotKillSappsBySigpipe) {
  // /bin/true has exited before the hello is written into its pipe: EPIPE, which would be a
  // SIGPIPE killing this process if the link let it through.
  PlantLink link = PlantLink::spawn({"/bin/true"});
  ASSERT_EQ(link.exit_status(10.0), "exited with code 0");
  try {
    PlantEnv env(std::move(link));
    FAIL() << "no error";
  } catch (const PlantError& e) {
    EXPECT_CONTAINS(e.what(), "hello: write failed: Broken pipe");
    EXPECT_CONTAINS(e.what(), "no safe stop sent");
  }
}

TEST(Plant, MissingProgramIsAClearError) {
  EXPECT_THROW(PlantLink::spawn({"/nonexistent/plant"}), PlantError);
}

namespace {

// A plant whose hello announces an action box with low > high is refused at the handshake, and
// safely stopped, instead of being trained on (issue 11).
TEST(Plant, HelloWithAnInvertedActionBoxIsRefused) {
  const std::string log = temp_file("bad_box");
  try {
    PlantEnv env(PlantLink::spawn(bridge({"--announce-action-box", "0.5", "-0.5", "--log", log})));
    FAIL() << "accepted";
  } catch (const PlantError& e) {
    EXPECT_NE(std::string(e.what()).find("action_space[0]: low 0.5"), std::string::npos) << e.what();
  }
  EXPECT_EQ(count(read_lines(log), "step"), 0);
  // Through the binary: the run stops before any training, nothing is left behind.
  const std::string out = ::testing::TempDir() + "sapps_plant_bad_box_run_" + std::to_string(::getpid());
  std::filesystem::remove_all(out);
  const std::string cmd = std::string(SAPPS_BINARY) +
                          " train --config quadcopter/ppo --set env.kind=plant --set train.envs=1 --set 'plant.command=" +
                          kPython + " " + kBridge + " --announce-action-box 0.5 -0.5' --out " + out + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string text;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) text += buf;
  const int status = pclose(p);
  EXPECT_NE(WEXITSTATUS(status), 0) << text;
  EXPECT_NE(text.find("low 0.5 is above high -0.5"), std::string::npos) << text;
  EXPECT_FALSE(std::filesystem::exists(out + "/checkpoint.pt")) << text;
}

// A plant that announces an episode length no int holds (found by the plant_reply fuzz target: the
// conversion was undefined behaviour) or a fraction of a step is refused at hello, before any step.
TEST(Plant, HelloWithAMaxStepsBeyondAnIntIsRefused) {
  for (const char* steps : {"1e10", "2.5", "-1"}) {
    SCOPED_TRACE(steps);
    const std::string log = temp_file(std::string("bad_max_steps") + steps);
    try {
      PlantEnv env(PlantLink::spawn(bridge({"--announce-max-steps", steps, "--log", log})));
      FAIL() << "accepted";
    } catch (const PlantError& e) {
      EXPECT_NE(std::string(e.what()).find("max_steps must be a whole number"), std::string::npos) << e.what();
    }
    EXPECT_EQ(count(read_lines(log), "step"), 0);
  }
}

}  // namespace
