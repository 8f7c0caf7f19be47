#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "rl/smoothness.hpp"

namespace sapps {
namespace {

// a·sin(2π·k·n/N + phase) for n < length: a pure tone on DFT bin k of an N-point window. The phase
// k·n is reduced mod N first, so the test signal itself is accurate to an ulp.
std::vector<double> tone(int length, int N, int k, double a, double phase = 0) {
  std::vector<double> x(length);
  for (int n = 0; n < length; ++n)
    x[n] = a * std::sin(2 * std::numbers::pi * double((int64_t(k) * n) % N) / N + phase);
  return x;
}

std::vector<double> plus(std::vector<double> x, const std::vector<double>& y) {
  for (size_t i = 0; i < x.size(); ++i) x[i] += y[i];
  return x;
}

void expect_relative(double got, double want, double tolerance) {
  EXPECT_NEAR(got, want, tolerance * std::abs(want)) << "want " << want;
}

// x = (1, 2, 3, 4): Y0 = 10, Y1 = 1 − 2i − 3 + 4i = −2 + 2i, so A = (2/4)·(10, 2√2) = (5, √2).
TEST(Smoothness, OneSidedAmplitudesByHand) {
  const std::vector<double> x = {1, 2, 3, 4};
  const auto a = one_sided_amplitudes(x.data(), 4);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_NEAR(a[0], 5.0, 1e-15);
  EXPECT_NEAR(a[1], std::sqrt(2.0), 1e-15);
}

// N = 4: x = (0, 1, 0, −1) + 3 has Y1 = −i − i = −2i, so A1 = (2/4)·2 = 1 and nu1 = 1/(2 − 1) = 1;
// the DC bin (A0 = 6) has weight 0. Sm = mean(6·0, 1·1) = 0.5.
TEST(Smoothness, SmallestWindowByHand) {
  EXPECT_NEAR(smoothness_sm({{3, 4, 3, 2}}), 0.5, 1e-15);
}

// A pure tone of amplitude a on bin k0 has A_k0 = a and nothing elsewhere, so
// Sm = a·nu_k0 / floor(N/2) = a·(k0/(floor(N/2) − 1)) / floor(N/2).
TEST(Smoothness, PureSineGivesItsAmplitudeTimesItsFrequency) {
  expect_relative(smoothness_sm({tone(1000, 1000, 50, 0.7)}), 0.7 * (50.0 / 499.0) / 500.0, 1e-12);
  expect_relative(smoothness_sm({tone(1000, 1000, 50, 0.7, 1.1)}), 0.7 * (50.0 / 499.0) / 500.0, 1e-12);
  expect_relative(smoothness_sm({tone(1000, 1000, 333, 2.5)}), 2.5 * (333.0 / 499.0) / 500.0, 1e-12);
  // Odd N: floor(1001/2) = 500 bins, the Nyquist bin does not exist.
  expect_relative(smoothness_sm({tone(1001, 1001, 77, 1.3)}), 1.3 * (77.0 / 499.0) / 500.0, 1e-12);
  // A long window: the exact twiddle reduction keeps the phases accurate.
  expect_relative(smoothness_sm({tone(4096, 4096, 1500, 1.0)}), (1500.0 / 2047.0) / 2048.0, 1e-12);
}

TEST(Smoothness, ConstantSignalHasZeroSm) {
  EXPECT_NEAR(smoothness_sm({std::vector<double>(1000, 4.2)}), 0.0, 1e-15);
}

// Tones on different bins occupy disjoint bins, so their Sm add.
TEST(Smoothness, TwoSinesAddLinearly) {
  const auto low = tone(1000, 1000, 20, 0.4), high = tone(1000, 1000, 400, 0.1, 0.3);
  const double want = (0.4 * 20.0 / 499.0 + 0.1 * 400.0 / 499.0) / 500.0;
  expect_relative(smoothness_sm({plus(low, high)}), want, 1e-12);
  expect_relative(smoothness_sm({plus(low, high)}), smoothness_sm({low}) + smoothness_sm({high}), 1e-12);
}

// Lengths (1000, 1200, 300): the median 1000 drops the 300-step episode (a loud high tone) and cuts
// the 1200-step one to its first 1000 steps. Abar_50 = (0.6 + 0.2)/2 = 0.4.
TEST(Smoothness, MedianCutDropsShortEpisodesAndTruncatesLongOnes) {
  const std::vector<std::vector<double>> episodes = {
      tone(1000, 1000, 50, 0.6), tone(1200, 1000, 50, 0.2), tone(300, 300, 140, 9.0)};
  expect_relative(smoothness_sm(episodes), 0.4 * (50.0 / 499.0) / 500.0, 1e-12);
}

// An even count follows int(np.median(lengths)): the floor of the mean of the two middle lengths.
TEST(Smoothness, EvenCountCutsAtTheFlooredMeanOfTheMiddleLengths) {
  EXPECT_EQ(smoothness_cut_length({10, 13}), 11);
  EXPECT_EQ(smoothness_cut_length({100, 14, 10, 12}), 13);
  EXPECT_EQ(smoothness_cut_length({1000, 1000}), 1000);
  EXPECT_EQ(smoothness_cut_length({7, 5, 9}), 7);
  // Lengths (999, 1001) cut at 1000: the 999-step episode is dropped, the other cut to 1000.
  const std::vector<std::vector<double>> episodes = {tone(999, 999, 400, 5.0), tone(1001, 1000, 50, 0.3)};
  expect_relative(smoothness_sm(episodes), 0.3 * (50.0 / 499.0) / 500.0, 1e-12);
}

void expect_input_error(const std::vector<std::vector<double>>& episodes, const std::string& needle) {
  try {
    smoothness_sm(episodes);
    FAIL() << "accepted: " << needle;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Smoothness, BadInputGivesClearErrors) {
  expect_input_error({}, "no episodes");
  expect_input_error({{1, 2, 3}, {1, 2, 3, 4, 5}, {1}}, "cut length 3 < 4");
  expect_input_error({{}}, "cut length 0");
  EXPECT_NO_THROW(smoothness_sm({{1, 2, 3, 4}}));
}

// Rows (0, 0), (3, 4), (3, 4): the steps have norms 5 and 0, mean 2.5.
TEST(ActionFluctuation, OneEpisodeByHand) {
  const std::vector<double> a = {0, 0, 3, 4, 3, 4};
  EXPECT_EQ(action_fluctuation(a.data(), 3, 2), 2.5);
  EXPECT_EQ(action_fluctuation(a.data(), 2, 2), 5.0);
  EXPECT_EQ(action_fluctuation(a.data(), 1, 2), 0.0);
  EXPECT_EQ(action_fluctuation(a.data(), 0, 2), 0.0);
  // Read as 6 one-dimensional actions: |0|, |3|, |1|, |−1|, |1| → 6/5.
  EXPECT_DOUBLE_EQ(action_fluctuation(a.data(), 6, 1), 1.2);
}

// Episode 1 has steps 5 and 0, episode 2 (rows (1, 1), (1, 2)) one step of 1, episode 3 a single row:
// every step pair counts once, (5 + 0 + 1)/3 = 2, not the mean of the episode means (2.5 + 1)/2.
TEST(ActionFluctuation, SeveralEpisodesWeightEveryStepPairEqually) {
  const std::vector<std::vector<double>> episodes = {{0, 0, 3, 4, 3, 4}, {1, 1, 1, 2}, {7, 7}, {}};
  EXPECT_EQ(action_fluctuation(episodes, 2), 2.0);
  EXPECT_EQ(action_fluctuation(std::vector<std::vector<double>>{{7, 7}, {}}, 2), 0.0);
  EXPECT_EQ(action_fluctuation(std::vector<std::vector<double>>{}, 2), 0.0);
}

TEST(ActionFluctuation, BadShapesGiveClearErrors) {
  try {
    action_fluctuation({{0, 0, 1, 1}, {1, 2, 3}}, 2);
    FAIL() << "accepted a ragged episode";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("episode 1 has 3 values, not a multiple of d = 2"), std::string::npos)
        << e.what();
  }
  const double a[2] = {0, 1};
  EXPECT_THROW(action_fluctuation(a, 2, 0), InputError);
  EXPECT_THROW(action_fluctuation(a, -1, 1), InputError);
  EXPECT_THROW(action_fluctuation({{0, 1}}, 0), InputError);
}

}  // namespace
}  // namespace sapps
