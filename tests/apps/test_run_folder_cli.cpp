// The run folder through the binary, as a careful user meets it (issue 11): a finished run is never
// rewritten, two runs cannot share a folder, a corrupted checkpoint is refused by every command that
// reads one, a resume names what differs, and a refused run leaves nothing behind.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/error.hpp"
#include "core/zip_verify.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/tiny_ao_run.hpp"
#include "tests/support/run_dirs.hpp"

namespace {

using sapps::test::run_cli;
namespace fs = std::filesystem;

// A tiny AO run (4 envs, H = 16, 3 epochs of 80 steps): well under a second of training.
const std::string kTiny = sapps::test::kTinyAoRun + " --set train.total_steps=240 --seed 1";

// Per process: ctest runs each test in its own process, two at a time.
std::string fresh_dir(const std::string& name) {
  return sapps::test::fresh_dir("run_folder_" + std::to_string(::getpid()) + "_" + name);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// A finished tiny run, made once and copied for each test that spoils it.
const std::string& finished_run() {
  static const std::string dir = [] {
    const std::string d = fresh_dir("finished");
    const auto r = run_cli("train" + kTiny + " --out " + d);
    EXPECT_EQ(r.code, 0) << r.out;
    return d;
  }();
  return dir;
}

std::string copy_of_finished(const std::string& name) {
  const std::string d = fresh_dir(name);
  fs::copy(finished_run(), d, fs::copy_options::recursive);
  return d;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(RunFolderCli, ResumeOfAFinishedRunReportsTheStoredResultUnchanged) {
  const std::string d = copy_of_finished("resume_finished");
  const std::string before = slurp(d + "/result.json"), records = slurp(d + "/metrics.jsonl");
  const auto r = run_cli("train" + kTiny + " --out " + d + " --resume");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(slurp(d + "/result.json"), before) << "result.json rewritten";
  EXPECT_EQ(slurp(d + "/metrics.jsonl"), records);
  EXPECT_EQ(r.last, nlohmann::json::parse(before));
  EXPECT_GT(r.last["test_return"].get<double>(), 0.0);
}

TEST(RunFolderCli, RunKilledBeforeItsResultIsRebuiltFromItsLastRecord) {
  const std::string d = copy_of_finished("resume_no_result");
  const auto stored = nlohmann::json::parse(slurp(d + "/result.json"));
  fs::remove(d + "/result.json");
  const auto r = run_cli("train" + kTiny + " --out " + d + " --resume");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* k : {"test_coupling_mean", "test_return", "test_action_fluctuation", "test_sm", "steps", "epochs", "seed"})
    EXPECT_EQ(r.last[k], stored[k]) << k;
  EXPECT_EQ(nlohmann::json::parse(slurp(d + "/result.json")), r.last);
}

TEST(RunFolderCli, ResumeWithoutACheckpointIsAnErrorNotAFreshStart) {
  const std::string d = fresh_dir("resume_missing");
  const auto r = run_cli("train" + kTiny + " --out " + d + " --resume");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(contains(r.last.value("error", ""), "no checkpoint.pt")) << r.out;
  EXPECT_FALSE(fs::exists(d + "/metrics.jsonl"));
}

TEST(RunFolderCli, ResumeRefusalNamesTheFirstDifferingKeyAndBothValues) {
  const std::string d = copy_of_finished("resume_differs");
  fs::remove(d + "/result.json");
  const auto r = run_cli("train" + kTiny + " --set ppo.clip=0.2 --out " + d + " --resume");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(r.last.value("key", ""), "ppo.clip") << r.out;
  EXPECT_TRUE(contains(r.last.value("error", ""), "0.05")) << r.out;
  EXPECT_TRUE(contains(r.last.value("error", ""), "0.2")) << r.out;
}

TEST(RunFolderCli, ResumeRefusesAMetricsLogWithAGap) {
  const std::string d = copy_of_finished("resume_gap");
  fs::remove(d + "/result.json");
  // Epoch 1's line lost (a truncated or hand-edited log): the resumed log would skip it.
  std::istringstream in(slurp(d + "/metrics.jsonl"));
  std::string kept, line;
  for (int n = 0; std::getline(in, line); ++n)
    if (n != 1) kept += line + "\n";
  spit(d + "/metrics.jsonl", kept);
  const auto r = run_cli("train" + kTiny + " --out " + d + " --resume");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(contains(r.last.value("error", ""), "epoch 1 is missing")) << r.out;
  // A log cut after the checkpoint's epoch is fine (a killed run's last line): the resume rewrites it.
}

TEST(RunFolderCli, ASecondRunIntoAHeldFolderIsRefused) {
  const std::string d = fresh_dir("locked");
  fs::create_directories(d);
  const int fd = ::open((d + "/.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const auto r = run_cli("train" + kTiny + " --out " + d);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(contains(r.last.value("error", ""), "another sapps process")) << r.out;
  EXPECT_FALSE(fs::exists(d + "/config.toml")) << "the refused run wrote into the held folder";
  ::close(fd);  // released: a stale lock file alone does not block
  const auto again = run_cli("train" + kTiny + " --out " + d);
  EXPECT_EQ(again.code, 0) << again.out;
}

TEST(RunFolderCli, TwoRunsStartedTogetherLeaveOneConsistentRun) {
  const std::string d = fresh_dir("race");
  const std::string longer = kTiny + " --set train.total_steps=2400";
  const std::string cmd = std::string(SAPPS_BINARY) + " train" + longer + " --out " + d + " > " + d + ".a.log 2>&1";
  pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), (char*)nullptr);
    _exit(127);
  }
  // The second starts once the first holds the folder (its config is written after the lock).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(d + "/config.toml") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  const auto second = run_cli("train" + longer + " --set ppo.lr=2e-3 --out " + d);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << slurp(d + ".a.log");
  EXPECT_EQ(second.code, 2) << second.out;
  // Everything in the folder is the first run's: the second's configuration cannot resume it, the first's can.
  EXPECT_EQ(run_cli("train" + longer + " --set ppo.lr=2e-3 --out " + d + " --resume").last.value("key", ""), "ppo.lr");
  const auto r = run_cli("train" + longer + " --out " + d + " --resume");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.last["steps"].get<int64_t>(), 2400);
}

// Corruptions of the finished run's checkpoint: a flipped byte in the actor's first weight tensor, a
// negated block of them, a flipped byte of the central directory, a truncation.
std::vector<std::pair<std::string, std::string>> corruptions(const std::string& good) {
  const auto entries = sapps::verify_zip(good, "checkpoint");
  const sapps::ZipEntry* weights = nullptr;
  for (const auto& e : entries)
    if (e.name.find("/data/") != std::string::npos && e.size >= 64 && (!weights || e.size > weights->size)) weights = &e;
  EXPECT_NE(weights, nullptr);
  std::vector<std::pair<std::string, std::string>> out;
  std::string flipped = good;
  flipped[weights->offset + weights->size / 2] ^= 0x40;
  out.push_back({"flipped weight byte", flipped});
  std::string negated = good;
  for (uint64_t k = 3; k < 64; k += 4) negated[weights->offset + k] ^= char(0x80);  // float sign bits
  out.push_back({"negated weights", negated});
  // The end records: the ZIP64 locator's pointer (bit 32 of it) and the entry count of the end record.
  std::string locator = good;
  locator[good.size() - 30] ^= 0x01;
  out.push_back({"ZIP64 locator byte", locator});
  std::string count = good;
  count[good.size() - 22 + 10] ^= 0x01;
  out.push_back({"end record entry count", count});
  std::string directory = good;
  directory[entries.back().offset + entries.back().size + 60] ^= 0x01;  // past the last entry: the central directory
  out.push_back({"central directory byte", directory});
  out.push_back({"truncated", good.substr(0, good.size() * 2 / 3)});
  return out;
}

TEST(RunFolderCli, CorruptedCheckpointIsRefusedByEveryReader) {
  const std::string good = slurp(finished_run() + "/checkpoint.pt");
  int n = 0;
  for (const auto& [what, bytes] : corruptions(good)) {
    SCOPED_TRACE(what);
    const std::string d = copy_of_finished("corrupt" + std::to_string(n++));
    fs::remove(d + "/result.json");
    spit(d + "/checkpoint.pt", bytes);
    const std::string ckpt = d + "/checkpoint.pt";
    const auto ev = run_cli("eval --checkpoint " + ckpt + " --seed 1");
    EXPECT_EQ(ev.code, 2) << ev.out;
    EXPECT_TRUE(contains(ev.last.value("error", ""), ckpt)) << ev.out;
    const auto ex = run_cli("export --checkpoint " + ckpt + " --out " + d + "/policy.sapps");
    EXPECT_EQ(ex.code, 2) << ex.out;
    EXPECT_FALSE(fs::exists(d + "/policy.sapps"));
    const auto re = run_cli("train" + kTiny + " --out " + d + " --resume");
    EXPECT_EQ(re.code, 2) << re.out;
    const std::string fine = fresh_dir("corrupt_init" + std::to_string(n));
    const auto in = run_cli("train" + kTiny + " --init-from " + ckpt + " --out " + fine);
    EXPECT_EQ(in.code, 2) << in.out;
    EXPECT_FALSE(fs::exists(fine)) << "a refused --init-from left its folder";
  }
  EXPECT_NO_THROW(sapps::verify_zip(good, "good"));
}

TEST(RunFolderCli, CrcMismatchIsNamedWithTheEntryAndOffset) {
  const std::string good = slurp(finished_run() + "/checkpoint.pt");
  const auto flipped = corruptions(good).front().second;
  try {
    sapps::verify_zip(flipped, "ckpt");
    FAIL() << "accepted";
  } catch (const sapps::FileError& e) {
    EXPECT_TRUE(contains(e.what(), "CRC-32 mismatch")) << e.what();
    EXPECT_TRUE(contains(e.what(), "entry '")) << e.what();
    EXPECT_TRUE(contains(e.what(), "(byte ")) << e.what();
  }
}

TEST(RunFolderCli, BadOutputPathsExitTwoNamingThePath) {
  const std::string file = fresh_dir("a_file");
  spit(file, "x");
  for (const std::string& out : {std::string("/proc/sapps_x"), file, file + "/under", std::string("''")}) {
    SCOPED_TRACE(out);
    const auto r = run_cli("train" + kTiny + " --out " + out);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(r.last.contains("error")) << r.out;
  }
  EXPECT_EQ(slurp(file), "x");
}

TEST(RunFolderCli, OutOfRangeSeedIsNamedAsTheSeedAndLeavesNoFolder) {
  const std::string d = fresh_dir("big_seed");
  const auto r = run_cli("train --config quadcopter/ppo --set train.total_steps=20000 --seed 8999999999999999999 --out " + d);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(r.last.value("key", ""), "--seed") << r.out;
  EXPECT_FALSE(fs::exists(d));
}

TEST(RunFolderCli, RunRefusedAtStartLeavesNoHalfMadeFolder) {
  const std::string d = fresh_dir("refused");
  // A plant is started when the envs are built, after the run folder is made and locked.
  const std::string bad = " --config quadcopter/ppo --set env.kind=plant --set plant.command=/nonexistent/plant"
                          " --set train.envs=1 --out ";
  const auto r = run_cli("train" + bad + d);
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_TRUE(r.last.value("plant", false)) << r.out;
  EXPECT_FALSE(fs::exists(d)) << "left: " << (fs::exists(d) ? d : "");
  // In a folder that was there before, only what the run wrote is removed.
  fs::create_directories(d);
  spit(d + "/notes.txt", "mine");
  EXPECT_NE(run_cli("train" + bad + d).code, 0);
  EXPECT_EQ(slurp(d + "/notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(d + "/config.toml"));
}

}  // namespace
