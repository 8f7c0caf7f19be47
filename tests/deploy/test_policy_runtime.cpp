// The policy file format and the runtime, without LibTorch: round trips, every kind of bad file,
// the forward pass against a plain double-precision one, the frame stack against envs/ao/frame_stack,
// and no allocation after construction.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>

#include "core/crc32c.hpp"
#include "core/rng.hpp"
#include "deploy/policy.hpp"
#include "envs/ao/frame_stack.hpp"
#include "envs/quadcopter/quadcopter_env.hpp"

// Every operator new of this test binary is counted (the runtime must not allocate in act()).
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, std::align_val_t a) {
  ++g_allocations;
  const std::size_t al = std::size_t(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace sapps {
namespace {

DenseLayer random_layer(LayerGroup g, int in, int out, Activation a, Rng& rng) {
  DenseLayer l;
  l.group = g, l.in = in, l.out = out, l.activation = a;
  for (int k = 0; k < in * out; ++k) l.weight.push_back(float(rng.normal() / std::sqrt(double(in))));
  for (int k = 0; k < out; ++k) l.bias.push_back(float(0.1 * rng.normal()));
  return l;
}

// An AO-shaped policy (heads, combiner, mean) with sizes that are not multiples of 8 or 64.
PolicyModel ao_model(int obs_dim, int action_dim, int stack, int H, uint64_t seed) {
  Rng rng(seed, 0);
  PolicyModel m;
  m.kind = PolicyKind::ao;
  m.obs_dim = obs_dim, m.action_dim = action_dim, m.stack = stack;
  m.max_action = 0.2f;
  for (int k = 0; k < obs_dim; ++k) m.obs_offset.push_back(float(0.1 * k)), m.obs_scale.push_back(float(1.0 + 0.5 * k));
  m.action_low.assign(size_t(action_dim), -0.15f);
  m.action_high.assign(size_t(action_dim), 0.15f);
  const int F = 2 * H / 3;
  m.layers.push_back(random_layer(LayerGroup::obs_head, stack * obs_dim, H, Activation::relu, rng));
  m.layers.push_back(random_layer(LayerGroup::obs_head, H, H, Activation::relu, rng));
  m.layers.push_back(random_layer(LayerGroup::act_head, stack * action_dim, H, Activation::relu, rng));
  m.layers.push_back(random_layer(LayerGroup::act_head, H, H, Activation::relu, rng));
  m.layers.push_back(random_layer(LayerGroup::combiner, 2 * H, F, Activation::relu, rng));
  m.layers.push_back(random_layer(LayerGroup::combiner, F, F, Activation::relu, rng));
  m.layers.push_back(random_layer(LayerGroup::mean, F, action_dim, Activation::none, rng));
  m.source = "test";
  return m;
}

PolicyModel mlp_model(int obs_dim, int action_dim, int H, uint64_t seed) {
  Rng rng(seed, 0);
  PolicyModel m;
  m.kind = PolicyKind::mlp;
  m.obs_dim = obs_dim, m.action_dim = action_dim;
  m.obs_offset.assign(size_t(obs_dim), 0.0f);
  m.obs_scale.assign(size_t(obs_dim), 1.0f);
  m.action_low.assign(size_t(action_dim), -1.0f);
  m.action_high.assign(size_t(action_dim), 1.0f);
  m.layers.push_back(random_layer(LayerGroup::trunk, obs_dim, H, Activation::tanh, rng));
  m.layers.push_back(random_layer(LayerGroup::trunk, H, H, Activation::tanh, rng));
  m.layers.push_back(random_layer(LayerGroup::mean, H, action_dim, Activation::none, rng));
  return m;
}

// The forward pass in double, straight from the definition.
std::vector<double> dense(const std::vector<DenseLayer>& layers, LayerGroup g, std::vector<double> x) {
  for (const DenseLayer& l : layers) {
    if (l.group != g) continue;
    std::vector<double> y(size_t(l.out));
    for (int o = 0; o < l.out; ++o) {
      double s = l.bias[o];
      for (int i = 0; i < l.in; ++i) s += double(l.weight[size_t(o) * l.in + i]) * x[i];
      y[o] = l.activation == Activation::relu ? std::max(s, 0.0) : l.activation == Activation::tanh ? std::tanh(s) : s;
    }
    x = y;
  }
  return x;
}

std::vector<double> reference_mean(const PolicyModel& m, const std::vector<double>& state) {
  std::vector<double> f;
  if (m.kind == PolicyKind::mlp) {
    f = dense(m.layers, LayerGroup::trunk, state);
  } else {
    const size_t ob = size_t(m.stack * m.obs_dim);
    f = dense(m.layers, LayerGroup::obs_head, std::vector<double>(state.begin(), state.begin() + long(ob)));
    const auto a = dense(m.layers, LayerGroup::act_head, std::vector<double>(state.begin() + long(ob), state.end()));
    f.insert(f.end(), a.begin(), a.end());
    f = dense(m.layers, LayerGroup::combiner, f);
  }
  auto mu = dense(m.layers, LayerGroup::mean, f);
  if (m.max_action > 0)
    for (double& v : mu) v = m.max_action * std::tanh(v);
  if (m.mean_offset == MeanOffset::last_action)  // the newest action frame (frames oldest first)
    for (int j = 0; j < m.action_dim; ++j) mu[size_t(j)] += state[size_t(m.stack * m.obs_dim + (m.stack - 1) * m.action_dim + j)];
  return mu;
}

PolicyModel with_mean_offset(PolicyModel m) {
  m.mean_offset = MeanOffset::last_action;
  return m;
}

TEST(Crc32c, KnownValue) {
  EXPECT_EQ(crc32c("123456789", 9), 0xE3069283u);
  EXPECT_EQ(crc32c("", 0), 0u);
  // Continuing a CRC over two pieces gives the CRC of the whole.
  EXPECT_EQ(crc32c("6789", 4, crc32c("12345", 5)), 0xE3069283u);
}

TEST(PolicyFile, RoundTripsExactly) {
  for (const PolicyModel& m : {ao_model(5, 3, 4, 37, 1), mlp_model(7, 2, 20, 2)}) {
    const std::string bytes = serialise_policy(m);
    const PolicyModel back = parse_policy(bytes.data(), bytes.size(), "mem");
    EXPECT_EQ(serialise_policy(back), bytes);
    EXPECT_EQ(back.layers.size(), m.layers.size());
    EXPECT_EQ(back.layers[1].weight, m.layers[1].weight);
    EXPECT_EQ(back.source, m.source);
  }
}

void expect_refused(const std::string& bytes, const std::string& fragment) {
  try {
    parse_policy(bytes.data(), bytes.size(), "bad.sapps");
    ADD_FAILURE() << "accepted; expected an error with '" << fragment << "'";
  } catch (const PolicyFileError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.sapps: ", 0), 0u) << e.what();
  }
}

// Rewrites the checksum, so that a test reaches the check after it.
std::string resealed(std::string b) {
  const uint32_t c = crc32c(b.data(), b.size() - 4);
  std::memcpy(&b[b.size() - 4], &c, 4);
  return b;
}

TEST(PolicyFile, BadFilesAreRefusedWithTheReason) {
  const std::string good = serialise_policy(ao_model(5, 3, 4, 37, 1));
  expect_refused(good.substr(0, 10), "truncated");
  expect_refused(good.substr(0, good.size() - 1), "truncated");
  expect_refused(good + "x", "1 bytes after the end");
  std::string b = good;
  b[0] = 'X';
  expect_refused(b, "not a sapps policy file");
  b = good;
  b[8] = 5;  // version 5
  expect_refused(b, "format version 5; this sapps reads versions 1 to 4");
  b[8] = 2;  // version 2 is LipsNet's
  expect_refused(resealed(b), "version 2 without a LipsNet block");
  b = good;
  b[good.size() / 2] ^= 0x10;  // one flipped bit in the weights
  expect_refused(b, "checksum mismatch");
  b = good;
  const float nan = std::nanf("");
  std::memcpy(&b[good.size() - 8], &nan, 4);  // the last bias
  expect_refused(resealed(b), "NaN or infinite");
  b = good;
  const uint32_t huge = 1u << 30;
  std::memcpy(&b[28], &huge, 4);  // obs_dim
  expect_refused(resealed(b), "obs_dim = 1073741824 is outside");
  b = good;
  const uint32_t mlp = 1;
  std::memcpy(&b[24], &mlp, 4);  // kind mlp with a stack and heads
  expect_refused(resealed(b), "must be 0 for an mlp policy");
  // Every prefix of a good file is refused cleanly (no crash, no acceptance).
  for (size_t n = 0; n < good.size(); n += 97) EXPECT_THROW(parse_policy(good.data(), n, "p"), PolicyFileError) << n;
  EXPECT_THROW(read_policy_file("/nonexistent/policy.sapps"), PolicyFileError);
}

TEST(PolicyFile, InconsistentModelsAreRefusedBeforeWriting) {
  PolicyModel m = ao_model(5, 3, 4, 37, 1);
  m.layers[4].in += 1;  // the combiner no longer reads both heads
  EXPECT_THROW(serialise_policy(m), PolicyFileError);
  m = ao_model(5, 3, 4, 37, 1);
  std::swap(m.layers[0], m.layers[2]);  // act head before obs head
  EXPECT_THROW(serialise_policy(m), PolicyFileError);
  m = mlp_model(7, 2, 20, 2);
  m.layers.back().out = 3;
  m.layers.back().weight.resize(60), m.layers.back().bias.resize(3);
  EXPECT_THROW(serialise_policy(m), PolicyFileError);
}

// A mean offset is version 4 (with float16 layers too) and round-trips; a version-4 file without one,
// an unknown offset, a version-4 file read as version 3 and an mlp with an offset are refused.
TEST(PolicyFileMeanOffset, IsVersion4AndRefusedWhereItCannotBe) {
  PolicyModel half = with_mean_offset(ao_model(5, 3, 4, 37, 1));
  store_weights_as_f16(half);
  for (const PolicyModel& m : {with_mean_offset(ao_model(5, 3, 4, 37, 1)), half}) {
    const std::string bytes = serialise_policy(m);
    EXPECT_EQ(bytes[8], 4);
    const PolicyModel back = parse_policy(bytes.data(), bytes.size(), "mem");
    EXPECT_EQ(back.mean_offset, MeanOffset::last_action);
    EXPECT_EQ(back.layers[0].weight_format, m.layers[0].weight_format);
    EXPECT_EQ(serialise_policy(back), bytes);
  }
  EXPECT_EQ(serialise_policy(ao_model(5, 3, 4, 37, 1))[8], 1) << "no offset: still version 1";
  const std::string good = serialise_policy(with_mean_offset(ao_model(5, 3, 4, 37, 1)));
  std::string b = good;
  const uint32_t none = 0, unknown = 7;
  std::memcpy(&b[64], &none, 4);  // the word after the header
  expect_refused(resealed(b), "version 4 without a mean offset");
  b = good;
  std::memcpy(&b[64], &unknown, 4);
  expect_refused(resealed(b), "unknown mean offset 7");
  b = good;
  b[8] = 3;  // the offset word misread as obs_offset[0], everything after it shifted
  EXPECT_THROW(parse_policy(resealed(b).data(), b.size(), "p"), PolicyFileError);
  for (size_t n = 0; n < good.size(); n += 61) EXPECT_THROW(parse_policy(good.data(), n, "p"), PolicyFileError) << n;
  PolicyModel mlp = mlp_model(7, 2, 20, 2);
  mlp.mean_offset = MeanOffset::last_action;
  try {
    serialise_policy(mlp);
    ADD_FAILURE() << "accepted";
  } catch (const PolicyFileError& e) {
    EXPECT_NE(std::string(e.what()).find("a last-action mean offset needs an ao policy"), std::string::npos) << e.what();
  }
}

TEST(PolicyRuntime, MatchesThePlainForwardPass) {
  for (const PolicyModel& m : {ao_model(5, 3, 4, 37, 3), ao_model(25, 9, 7, 80, 4), mlp_model(7, 2, 70, 5),
                               with_mean_offset(ao_model(25, 9, 7, 80, 4))}) {
    Policy p(m);
    Rng rng(9, 0);
    std::vector<double> obs(size_t(m.obs_dim)), action(size_t(m.action_dim));
    p.reset();
    std::vector<double> applied;  // the previous step's action
    for (int t = 0; t < 5; ++t) {
      for (double& x : obs) x = rng.normal();
      p.act(obs.data(), action.data());
      const std::vector<double> state(p.state().begin(), p.state().end());
      if (m.mean_offset == MeanOffset::last_action && t > 0) {  // the offset is the action applied last
        const int newest = m.stack * m.obs_dim + (m.stack - 1) * m.action_dim;
        for (int j = 0; j < m.action_dim; ++j) ASSERT_EQ(state[size_t(newest + j)], applied[size_t(j)]);
      }
      applied = action;
      const std::vector<double> mu = reference_mean(m, state);
      for (int j = 0; j < m.action_dim; ++j) {
        EXPECT_NEAR(p.mean()[j], mu[j], 1e-5 * (1 + std::fabs(mu[j]))) << "step " << t << " action " << j;
        EXPECT_EQ(action[j], std::clamp(double(p.mean()[j]), double(m.action_low[j]), double(m.action_high[j])));
      }
    }
  }
}

// prepare() moves work out of act(), not the result: with it after every action (twice at times, and
// before a reset) the actions equal those of act() alone bit for bit, LipsNet and plain MLPs included.
TEST(PolicyRuntime, PrepareChangesNoActionBitForBit) {
  PolicyModel lips = ao_model(5, 3, 4, 24, 13);
  lips.lipsnet = LipsNetKind::global, lips.lipsnet_eps = 1e-4f, lips.lipsnet_k = 0.7f;
  for (const PolicyModel& m : {ao_model(5, 3, 4, 37, 3), ao_model(25, 9, 7, 80, 4), mlp_model(7, 2, 70, 5), lips}) {
    Policy plain(m), prepared(m);
    Rng rng(21, 0);
    std::vector<double> obs(size_t(m.obs_dim)), a(size_t(m.action_dim)), b(size_t(m.action_dim));
    plain.reset(), prepared.reset();
    for (int t = 0; t < 40; ++t) {
      for (double& x : obs) x = rng.normal();
      if (t % 7 == 0) prepared.prepare();  // before the first act of an episode too
      plain.act(obs.data(), a.data());
      prepared.act(obs.data(), b.data());
      for (int j = 0; j < m.action_dim; ++j) {
        ASSERT_EQ(a[j], b[j]) << "step " << t << " action " << j;
        ASSERT_EQ(plain.mean()[j], prepared.mean()[j]);
      }
      prepared.prepare();
      if (t % 5 == 0) prepared.prepare();
      if (t % 11 == 10) plain.reset(), prepared.reset();  // a prepared step thrown away
    }
  }
}

// The runtime's stacked state equals FrameStack's observation, step by step, across an episode end.
TEST(PolicyRuntime, KeepsTheFrameStackAsEnvsFrameStack) {
  QuadcopterConfig qc;
  qc.sim.max_steps = 6;
  PolicyModel m = ao_model(2, 1, 3, 16, 6);
  m.obs_offset.assign(2, 0.0f), m.obs_scale.assign(2, 1.0f);
  m.action_low = {-0.2f}, m.action_high = {0.2f};
  Policy p(m);
  FrameStack stacked(std::make_unique<QuadcopterEnv>(qc, 0), 3);
  QuadcopterEnv raw(qc, 0);
  std::vector<double> s, o, action(1);
  Info info;
  stacked.reset(4, s, info);
  raw.reset(4, o, info);
  p.reset();
  Transition ts, tr;
  for (int t = 0; t < 14; ++t) {
    p.act(o.data(), action.data());
    ASSERT_EQ(p.state().size(), s.size());
    for (size_t k = 0; k < s.size(); ++k) EXPECT_EQ(p.state()[k], float(s[k])) << "t " << t << " k " << k;
    stacked.step(action, ts);
    raw.step(action, tr);
    s = ts.obs, o = tr.obs;
    if (tr.truncated) {
      stacked.reset(std::nullopt, s, info);
      raw.reset(std::nullopt, o, info);
      p.reset();
    }
  }
}

TEST(PolicyRuntime, NoAllocationAfterConstruction) {
  const PolicyModel m = ao_model(25, 9, 7, 80, 7);
  const long start = g_allocations.load();
  Policy p(m);
  EXPECT_GT(g_allocations.load(), start) << "the counter does not see the constructor's buffers";
  std::vector<double> obs(25, 0.5), action(9);
  p.reset();
  const long before = g_allocations.load();
  for (int t = 0; t < 200; ++t) {
    if (t % 50 == 0) p.reset();
    obs[t % 25] += 0.01;
    p.act(obs.data(), action.data());
    if (t % 2 == 0) p.prepare();
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

// LipsNet-G and -L: y = tanh(K·f/(‖∂f/∂x‖_F + ε)) with the Jacobian of the combiner f taken here by
// central differences in double, the runtime's closed form against it.
TEST(PolicyRuntime, LipsNetMatchesFiniteDifferences) {
  for (LipsNetKind kind : {LipsNetKind::global, LipsNetKind::local}) {
    PolicyModel m = ao_model(5, 3, 2, 24, 11);
    Rng rng(12, 0);
    m.lipsnet = kind;
    m.lipsnet_eps = 1e-4f;
    m.lipsnet_k = 0.7f;
    const int F = m.layers[5].out, X = m.layers[4].in;
    if (kind == LipsNetKind::local) {
      auto mean = m.layers.back();
      m.layers.pop_back();
      m.layers.push_back(random_layer(LayerGroup::k_net, X, 10, Activation::tanh, rng));
      m.layers.push_back(random_layer(LayerGroup::k_out, 10, 1, Activation::none, rng));
      m.layers.push_back(mean);
    }
    ASSERT_NO_THROW(validate_policy(m, "lipsnet"));
    Policy p(m);
    std::vector<double> obs(5), action(3);
    for (double& x : obs) x = rng.normal();
    p.reset();
    p.act(obs.data(), action.data());
    const std::vector<double> state(p.state().begin(), p.state().end());
    // x = [obs head out, act head out]; f = combiner(x).
    const size_t ob = size_t(m.stack * m.obs_dim);
    std::vector<double> x = dense(m.layers, LayerGroup::obs_head, std::vector<double>(state.begin(), state.begin() + long(ob)));
    const auto a = dense(m.layers, LayerGroup::act_head, std::vector<double>(state.begin() + long(ob), state.end()));
    x.insert(x.end(), a.begin(), a.end());
    const auto f = dense(m.layers, LayerGroup::combiner, x);
    double jac2 = 0;
    for (int k = 0; k < X; ++k) {
      auto xp = x, xm = x;
      xp[k] += 1e-6, xm[k] -= 1e-6;
      const auto fp = dense(m.layers, LayerGroup::combiner, xp), fm = dense(m.layers, LayerGroup::combiner, xm);
      for (int i = 0; i < F; ++i) jac2 += std::pow((fp[i] - fm[i]) / 2e-6, 2);
    }
    double K = m.lipsnet_k;
    if (kind == LipsNetKind::local) K = std::log1p(std::exp(dense(m.layers, LayerGroup::k_out, dense(m.layers, LayerGroup::k_net, x))[0]));
    std::vector<double> y(f.size());
    for (size_t i = 0; i < f.size(); ++i) y[i] = std::tanh(K * f[i] / (std::sqrt(jac2) + 1e-4));
    auto mu = dense(m.layers, LayerGroup::mean, y);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(p.mean()[j], m.max_action * std::tanh(mu[j]), 1e-5) << int(kind) << " " << j;
    // Still no allocation per action.
    const long before = g_allocations.load();
    for (int t = 0; t < 20; ++t) p.act(obs.data(), action.data());
    EXPECT_EQ(g_allocations.load() - before, 0);
    // And it round-trips through a version-2 file.
    const std::string bytes = serialise_policy(m);
    EXPECT_EQ(bytes[8], 2);
    EXPECT_EQ(serialise_policy(parse_policy(bytes.data(), bytes.size(), "v2")), bytes);
  }
}

TEST(PolicyRuntime, LoadsAFileWrittenAtomically) {
  const std::string path = testing::TempDir() + "/sapps_policy_test.sapps";
  const PolicyModel m = mlp_model(3, 1, 9, 8);
  write_policy_file(path, m);
  Policy a = Policy::load(path), b(m);
  const double obs[3] = {0.1, -0.2, 0.3};
  double x = 0, y = 0;
  a.act(obs, &x);
  b.act(obs, &y);
  EXPECT_EQ(x, y);
}


// --- float16 weights (format version 3, `sapps export --weights f16`) ---

PolicyModel as_f16(PolicyModel m) {
  store_weights_as_f16(m);
  return m;
}

TEST(PolicyFileF16, RoundTripsAtHalfTheWeightBytes) {
  for (const PolicyModel& f32 : {ao_model(5, 3, 4, 37, 1), mlp_model(7, 2, 20, 2)}) {
    const PolicyModel m = as_f16(f32);
    const std::string bytes = serialise_policy(m), plain = serialise_policy(f32);
    uint32_t version;
    std::memcpy(&version, &bytes[8], 4);
    EXPECT_EQ(version, 3u);
    size_t weights = 0, rows = 0;
    for (const DenseLayer& l : m.layers) weights += l.weight.size(), rows += 1;
    // 2 bytes fewer per weight, 4 more per layer-table row, at most 2 of padding per layer.
    EXPECT_LE(bytes.size() + 2 * weights, plain.size() + 4 * rows + 2 * rows);
    EXPECT_GE(bytes.size() + 2 * weights, plain.size() + 4 * rows);
    const PolicyModel back = parse_policy(bytes.data(), bytes.size(), "mem");
    EXPECT_EQ(serialise_policy(back), bytes);
    for (size_t i = 0; i < m.layers.size(); ++i) {
      EXPECT_EQ(back.layers[i].weight_format, WeightFormat::f16);
      EXPECT_EQ(back.layers[i].weight, m.layers[i].weight);
      EXPECT_EQ(back.layers[i].bias, f32.layers[i].bias) << "biases stay float32";
      for (size_t k = 0; k < m.layers[i].weight.size(); ++k)  // the nearest binary16, relative 2^-11
        ASSERT_LE(std::fabs(m.layers[i].weight[k] - f32.layers[i].weight[k]), std::fabs(f32.layers[i].weight[k]) * 0x1p-11 + 0x1p-25);
    }
  }
}

TEST(PolicyFileF16, BadF16FilesAndModelsAreRefused) {
  PolicyModel m = as_f16(ao_model(5, 3, 4, 37, 1));
  m.layers[2].weight[3] = 0.1f;  // not a binary16 value
  try {
    serialise_policy(m);
    ADD_FAILURE() << "accepted";
  } catch (const PolicyFileError& e) {
    EXPECT_NE(std::string(e.what()).find("layer 2 (act_head): weight 3 of a float16 layer is not a float16 value"), std::string::npos)
        << e.what();
  }
  m = ao_model(5, 3, 4, 37, 1);
  m.layers[1].weight[0] = 7e4f;  // beyond 65504
  EXPECT_THROW(store_weights_as_f16(m), PolicyFileError);

  const std::string good = serialise_policy(as_f16(ao_model(5, 3, 4, 37, 1)));
  std::string b = good;
  b[8] = 2;  // read as version 2: the layer table's fifth words are misread
  EXPECT_THROW(parse_policy(resealed(b).data(), b.size(), "p"), PolicyFileError);
  // The layer table starts after the header and the four vectors (obs 5, obs 5, action 3, action 3).
  const size_t table = 64 + 4 * (5 + 5 + 3 + 3);
  b = good;
  const uint32_t unknown = 7;
  std::memcpy(&b[table + 16], &unknown, 4);  // layer 0's weight format
  expect_refused(resealed(b), "unknown weight format 7");
  b = good;
  const uint16_t inf = 0x7C00;
  // Layer 0's first weight (after the layer table and the 4-byte source text "test").
  std::memcpy(&b[table + 20 * 7 + 4], &inf, 2);
  expect_refused(resealed(b), "NaN or infinite");
  for (size_t n = 0; n < good.size(); n += 61) EXPECT_THROW(parse_policy(good.data(), n, "p"), PolicyFileError) << n;
}

// The F16C kernel reads the binary16 weights and sums the same float32 values in the same order as
// the float32 kernel on the rounded weights: the actions agree bit for bit (LipsNet included).
TEST(PolicyRuntimeF16, ActsBitForBitAsFloat32OnTheRoundedWeights) {
  std::vector<PolicyModel> models = {ao_model(5, 3, 4, 37, 3), ao_model(25, 9, 7, 80, 4), mlp_model(7, 2, 70, 5)};
  PolicyModel lips = ao_model(25, 9, 3, 40, 6);
  lips.lipsnet = LipsNetKind::global, lips.lipsnet_eps = 1e-4f, lips.lipsnet_k = 0.8f;
  models.push_back(lips);
  for (const PolicyModel& f32 : models) {
    const PolicyModel half = as_f16(f32);
    PolicyModel rounded = half;
    for (DenseLayer& l : rounded.layers) l.weight_format = WeightFormat::f32;
    Policy a(half), b(rounded), exact(f32);
    EXPECT_EQ(2 * a.weight_bytes(), b.weight_bytes()) << "the float16 panels are half the bytes";
    Rng rng(9, 0);
    std::vector<double> obs(size_t(f32.obs_dim)), x(size_t(f32.action_dim)), y(x.size()), z(x.size());
    double worst = 0;
    for (int k = 0; k < 120; ++k) {
      if (k % 40 == 0) a.reset(), b.reset(), exact.reset();
      for (double& o : obs) o = rng.normal();
      a.act(obs.data(), x.data());
      b.act(obs.data(), y.data());
      exact.act(obs.data(), z.data());
      ASSERT_EQ(x, y) << "step " << k;
      for (size_t j = 0; j < x.size(); ++j) worst = std::max(worst, std::fabs(double(a.mean()[j]) - double(exact.mean()[j])));
    }
    // Against the float32 weights: a few 2^-11 relative errors summed over the layers.
    EXPECT_LT(worst, 2e-2);
    EXPECT_GT(worst, 0.0) << "the weights were rounded";
  }
}

}  // namespace
}  // namespace sapps
