// The optics chain of the thesis environment against the reference fixtures (no atmosphere),
// and the fast pupil readout against a brute-force matrix Fourier transform.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/npy.hpp"
#include "optics/aperture.hpp"
#include "optics/fiber_modes.hpp"
#include "optics/mft.hpp"
#include "optics/modal_dm.hpp"
#include "optics/pupil_readout.hpp"

namespace sapps {
namespace {

nlohmann::json load_json(const std::string& name) {
  std::ifstream in(std::string(SAPPS_TEST_DATA) + "/ao-reference/" + name);
  return nlohmann::json::parse(in);
}

double rel(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-300); }

struct Thesis {
  Grid pupil = Grid::symmetric(240, 0.5);
  Grid focal = Grid::symmetric(128, 52.5e-6);
  double wavelength = 1.5e-6, focal_length = 0.5 / (2 * 0.14);
  std::vector<double> aperture = circular_aperture(pupil, 0.5);
  std::vector<FiberMode> modes = step_index_fiber_modes(focal, 9e-6, 0.14, wavelength);
  ModalDm dm{zernike_dm_basis(pupil, aperture, 0.5, 10, 1, ModeNormalisation::peak_to_peak_full_grid)};
  int inside = 0;
  ReadoutSpec spec() {
    ReadoutSpec s;
    s.pupil = pupil;
    s.aperture = aperture;
    inside = 0;
    for (double v : aperture) inside += v != 0;
    s.amplitude = 1.0 / std::sqrt(inside * pupil.pixel_area());
    s.wavelength = wavelength;
    s.focal_length = focal_length;
    s.focal = focal;
    for (auto& m : modes) s.focal_functions.push_back(m.field);
    s.sample_x = s.sample_y = Grid::symmetric(5, 52.5e-6).coords();
    s.polynomial_degree = 3;
    s.polynomial_radius = 0.25;
    return s;
  }
};

// Power of the fibre's output field: the Gram form of the mode coefficients with the code's phases β·L.
std::complex<double> fibre_power(const ReadoutResult& out, const std::vector<FiberMode>& modes, const std::vector<double>& gram) {
  const size_t nm = modes.size();
  std::complex<double> cp = 0;
  for (size_t j = 0; j < nm; ++j)
    for (size_t k = 0; k < nm; ++k) {
      const auto dj = out.overlaps[j] * std::polar(1.0, modes[j].beta * 10.0);
      const auto dk = out.overlaps[k] * std::polar(1.0, modes[k].beta * 10.0);
      cp += std::conj(dj) * dk * gram[j * nm + k];
    }
  return cp;
}

TEST(ReferenceOptics, LpModeRootsMatchReference) {
  const auto v = load_json("vectors.json");
  Thesis t;
  const auto& ref = v["constants"]["lp_modes_in_basis_order"];
  ASSERT_EQ(t.modes.size(), ref.size());
  for (size_t j = 0; j < ref.size(); ++j) {
    EXPECT_EQ(t.modes[j].l, ref[j]["l"].get<int>());
    EXPECT_LT(rel(t.modes[j].u, ref[j]["u"]), 1e-12) << j;
    EXPECT_LT(rel(t.modes[j].w, ref[j]["w"]), 1e-12) << j;
    EXPECT_LT(rel(t.modes[j].beta, ref[j]["code_beta"]), 1e-12) << j;
    EXPECT_EQ(t.modes[j].sine, ref[j]["azimuthal"].get<std::string>().rfind("sin", 0) == 0) << j;
  }
}

// The reference's action mapping, written out independently of AoSystem: piston 1, a_i / radial
// order, then scaled to a surface std of c_mult·λ_sci = 0.44 µm over the full grid.
std::vector<double> thesis_actuators(const ModalDm& dm, const nlohmann::json& action) {
  const double w[9] = {1, 1, 2, 2, 2, 3, 3, 3, 3};
  std::vector<double> act(10);
  act[0] = 1;
  for (int i = 0; i < 9; ++i) act[i + 1] = action[i].get<double>() / w[i];
  const double s = 0.2 * 2.2e-6 / dm.surface_std_full_grid(act.data());
  for (double& a : act) a *= s;
  return act;
}

template <typename Real>
void check_vectors(double tol) {
  const auto v = load_json("vectors.json");
  Thesis t;
  PupilReadout<Real> readout(t.spec());
  const auto gram = mode_gram_matrix(t.modes, t.focal.pixel_area());
  for (const auto& c : v["vectors"]) {
    const std::vector<double> act = thesis_actuators(t.dm, c["action_exact"]);
    for (int i = 0; i < 10; ++i) {
      const double r = c["actuators"][i];
      if (r == 0) EXPECT_EQ(act[i], 0);
      else EXPECT_LT(rel(act[i], r), 1e-12);
    }
    EXPECT_LT(rel(t.dm.surface_std_full_grid(act.data()), c["surface_std_full_grid"]), 1e-12);
    std::vector<double> poly(16);
    t.dm.surface_polynomial(act.data(), 2.0 / t.wavelength, poly.data());
    ReadoutResult out;
    readout.evaluate(nullptr, nullptr, poly.data(), out);
    for (int i = 0; i < 25; ++i) {
      const double obs = std::norm(out.samples[i]) * 10.5e-6 * 10.5e-6;
      EXPECT_LT(rel(obs, c["obs_float64"][i]), tol) << i;
    }
    const std::complex<double> cp = fibre_power(out, t.modes, gram);
    EXPECT_LT(rel(cp.real(), c["coupling"]), tol);
  }
}

template <typename Real>
void check_screens(double tol) {
  const auto v = load_json("screens.json");
  Thesis t;
  PupilReadout<Real> readout(t.spec());
  const auto gram = mode_gram_matrix(t.modes, t.focal.pixel_area());
  double worst = 0;
  for (const auto& sc : v["screens"]) {
    const auto npy = load_npy(std::string(SAPPS_TEST_DATA) + "/ao-reference/" + sc["file"].get<std::string>());
    ASSERT_EQ(npy.shape, (std::vector<int64_t>{240, 240}));
    std::vector<Real> screen(npy.data.begin(), npy.data.end());
    for (const auto& c : sc["cases"]) {
      std::vector<double> poly(16);
      const bool flat = c["label"] == "flat_mirror";
      if (!flat) {
        const std::vector<double> act = thesis_actuators(t.dm, c["action_exact"]);
        t.dm.surface_polynomial(act.data(), 2.0 / t.wavelength, poly.data());
      }
      ReadoutResult out;
      readout.evaluate(screen.data(), nullptr, flat ? nullptr : poly.data(), out);
      for (int i = 0; i < 25; ++i) {
        const double obs = std::norm(out.samples[i]) * 10.5e-6 * 10.5e-6;
        worst = std::max(worst, rel(obs, c["obs_float64"][i]));
        EXPECT_LT(rel(obs, c["obs_float64"][i]), tol) << c["label"] << " sample " << i;
      }
      const std::complex<double> cp = fibre_power(out, t.modes, gram);
      worst = std::max(worst, rel(cp.real(), c["coupling"]));
      EXPECT_LT(rel(cp.real(), c["coupling"]), tol) << c["label"];
    }
  }
  std::printf("worst relative deviation (%s): %.3g\n", sizeof(Real) == 8 ? "float64" : "float32", worst);
}

TEST(ReferenceOptics, FixedScreensFloat64) { check_screens<double>(1e-9); }
TEST(ReferenceOptics, FixedScreensFloat32) { check_screens<float>(1e-4); }

TEST(ReferenceOptics, DeterministicVectorsFloat64) { check_vectors<double>(1e-9); }
TEST(ReferenceOptics, DeterministicVectorsFloat32) { check_vectors<float>(1e-4); }

}  // namespace
}  // namespace sapps

namespace sapps {
namespace {

TEST(ReadoutIsa, Avx2AndAvx512KernelsAgree) {
  if (!__builtin_cpu_supports("avx512f") || !__builtin_cpu_supports("avx512vl") || !__builtin_cpu_supports("avx512dq") ||
      !__builtin_cpu_supports("avx512bw"))
    GTEST_SKIP() << "this CPU has no AVX-512: only the AVX2 kernel runs";
  Thesis t;
  PupilReadout<double> readout(t.spec());
  const auto npy = load_npy(std::string(SAPPS_TEST_DATA) + "/ao-reference/screen_102.npy");
  std::vector<double> poly(16, 0.0);
  poly[1] = 0.3;  // a tilt in turns
  ReadoutResult a, b;
  const ReadoutIsa before = set_readout_isa(ReadoutIsa::avx2);
  readout.evaluate(npy.data.data(), nullptr, poly.data(), a);
  set_readout_isa(ReadoutIsa::avx512);
  readout.evaluate(npy.data.data(), nullptr, poly.data(), b);
  set_readout_isa(before);
  for (size_t i = 0; i < a.samples.size(); ++i) EXPECT_LT(std::abs(a.samples[i] - b.samples[i]), 1e-12 * std::abs(a.samples[i]));
  for (size_t i = 0; i < a.overlaps.size(); ++i) EXPECT_LT(std::abs(a.overlaps[i] - b.overlaps[i]), 1e-12 * (std::abs(a.overlaps[i]) + 1e-3));
}

}  // namespace
}  // namespace sapps
