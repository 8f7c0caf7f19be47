#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "optics/aperture.hpp"
#include "optics/disk_harmonics.hpp"
#include "optics/grid.hpp"

namespace sapps {
namespace {

TEST(DiskHarmonics, BesselZerosMatchTables) {
  // Abramowitz & Stegun tables 9.5 (j_{m,n}, j'_{m,n}).
  EXPECT_NEAR(bessel_j_zero(0, 1), 2.404825557695773, 1e-12);
  EXPECT_NEAR(bessel_j_zero(0, 2), 5.520078110286311, 1e-12);
  EXPECT_NEAR(bessel_j_zero(1, 1), 3.831705970207512, 1e-12);
  EXPECT_NEAR(bessel_j_zero(2, 1), 5.135622301840683, 1e-12);
  EXPECT_NEAR(bessel_j_zero(1, 3), 10.17346813506272, 1e-11);
  EXPECT_NEAR(bessel_jp_zero(0, 1), 3.831705970207512, 1e-12);  // trivial x = 0 skipped
  EXPECT_NEAR(bessel_jp_zero(0, 2), 7.015586669815619, 1e-12);
  EXPECT_NEAR(bessel_jp_zero(1, 1), 1.841183781340659, 1e-12);
  EXPECT_NEAR(bessel_jp_zero(2, 1), 3.054236928227140, 1e-12);
  EXPECT_NEAR(bessel_jp_zero(3, 1), 4.201188941210528, 1e-12);
  EXPECT_NEAR(bessel_jp_zero(1, 2), 5.331442773525033, 1e-12);
  EXPECT_THROW(bessel_j_zero(0, 0), InputError);
}

std::vector<std::pair<int, int>> nm(const std::vector<DiskHarmonicOrder>& o) {
  std::vector<std::pair<int, int>> r;
  for (const auto& x : o) r.emplace_back(x.n, x.m);
  return r;
}

TEST(DiskHarmonics, HcipyOrdering) {
  // Traced by hand through HCIPy's frontier search (see the header), with the zeros above.
  // Neumann: (1,0) first although (1,±1) has the smaller λ = 1.84.
  const std::vector<std::pair<int, int>> neumann{{1, 0},  {1, -1}, {1, 1}, {1, -2}, {1, 2},
                                                 {1, -3}, {1, 3},  {1, -4}, {1, 4}, {2, -1}};
  EXPECT_EQ(nm(disk_harmonic_orders(10, DiskBoundary::neumann)), neumann);
  const std::vector<std::pair<int, int>> dirichlet{{1, 0}, {1, -1}, {1, 1}, {1, -2}, {1, 2},
                                                   {2, 0}, {1, -3}, {1, 3}, {2, -1}, {2, 1}};
  EXPECT_EQ(nm(disk_harmonic_orders(10, DiskBoundary::dirichlet)), dirichlet);
  // Dirichlet order is by increasing λ.
  const auto d = disk_harmonic_orders(40, DiskBoundary::dirichlet);
  for (size_t i = 1; i < d.size(); ++i) EXPECT_LE(d[i - 1].lambda, d[i].lambda);
}

TEST(DiskHarmonics, FirstNeumannModeIsJ0At3p8317) {
  const double D = 0.5;
  const auto o = disk_harmonic_orders(1, DiskBoundary::neumann)[0];
  EXPECT_EQ(o.m, 0);
  EXPECT_NEAR(2.0 * o.lambda / D, 3.831705970207512 / (D / 2), 1e-10);  // k in 1/m
  const Grid g = Grid::symmetric(128, D);
  const auto modes = disk_harmonic_basis(g, 1, D, DiskBoundary::neumann);
  // Ratio of two samples equals the ratio of J0(k r) at their radii (normalisation cancels).
  const double k = 3.831705970207512 / (D / 2);
  const int i1 = 64 * 128 + 64, i2 = 64 * 128 + 100;
  const double r1 = std::hypot(g.coord(64), g.coord(64)), r2 = std::hypot(g.coord(100), g.coord(64));
  EXPECT_NEAR(modes[0][i1] / modes[0][i2], std::cyl_bessel_j(0.0, k * r1) / std::cyl_bessel_j(0.0, k * r2),
              1e-12);
  // No piston: J0(j'_{0,1} ρ) integrates to ~0 over the disk (∫ J0(a ρ) ρ dρ = J1(a)/a, and
  // J1(j'_{0,1}) = -J0'(j'_{0,1}) = 0).
  double mean = 0;
  const auto ap = circular_aperture(g, D);
  int count = 0;
  for (int i = 0; i < g.size(); ++i)
    if (ap[i] > 0.5) { mean += modes[0][i]; ++count; }
  EXPECT_NEAR(mean / count, 0.0, 1e-2);
}

void check_orthonormal(DiskBoundary bc) {
  const double D = 1.0;
  const Grid g = Grid::symmetric(128, D);
  const int nmodes = 20;
  const auto modes = disk_harmonic_basis(g, nmodes, D, bc);
  const auto ap = circular_aperture(g, D);
  std::vector<int> pix;
  for (int i = 0; i < g.size(); ++i)
    if (ap[i] > 0.5) pix.push_back(i);
  double worst = 0;
  for (int a = 0; a < nmodes; ++a)
    for (int b = 0; b <= a; ++b) {
      double s = 0;
      for (int i : pix) s += modes[a][i] * modes[b][i];
      s /= double(pix.size());
      const double target = (a == b) ? 1.0 : 0.0;
      if (a == b) {
        EXPECT_NEAR(s, 1.0, 1e-12) << a;  // unit RMS exactly, by construction
      }
      worst = std::max(worst, std::abs(s - target));
    }
  EXPECT_LT(worst, 1e-2);
  for (const auto& m : modes)
    for (int i = 0; i < g.size(); ++i)
      if (ap[i] <= 0.5) {
        ASSERT_EQ(m[i], 0.0);
      }
}

TEST(DiskHarmonics, OrthonormalOverDisk128Neumann) { check_orthonormal(DiskBoundary::neumann); }
TEST(DiskHarmonics, OrthonormalOverDisk128Dirichlet) { check_orthonormal(DiskBoundary::dirichlet); }

TEST(DiskHarmonics, BoundaryConditionsHoldAtTheRim) {
  // Dirichlet modes vanish at r = D/2; Neumann modes have zero radial derivative there.
  const double D = 2.0;
  for (const auto& o : disk_harmonic_orders(15, DiskBoundary::dirichlet))
    EXPECT_NEAR(disk_harmonic_value(o, 0.6, std::sqrt(1.0 - 0.36), D), 0.0, 1e-12);
  for (const auto& o : disk_harmonic_orders(15, DiskBoundary::neumann)) {
    const double h = 1e-5, c = 0.8, s = 0.6;  // direction (c, s), |(c, s)| = 1
    const double rin = 1.0 - h, rin2 = 1.0 - 2 * h;
    // One-sided second-order derivative from inside the disk.
    const double f0 = disk_harmonic_value(o, c * (1.0 - 1e-15), s * (1.0 - 1e-15), D);
    const double f1 = disk_harmonic_value(o, c * rin, s * rin, D);
    const double f2 = disk_harmonic_value(o, c * rin2, s * rin2, D);
    EXPECT_NEAR((3 * f0 - 4 * f1 + f2) / (2 * h), 0.0, 1e-6);
  }
}

TEST(DiskHarmonics, NormalisationVariants) {
  const double D = 0.5;
  const Grid g = Grid::symmetric(64, D);
  const auto rms = disk_harmonic_basis(g, 3, D, DiskBoundary::neumann, DiskHarmonicNorm::unit_rms);
  const auto energy = disk_harmonic_basis(g, 3, D, DiskBoundary::neumann, DiskHarmonicNorm::unit_energy);
  const auto ss = disk_harmonic_basis(g, 3, D, DiskBoundary::neumann, DiskHarmonicNorm::unit_sum_squares);
  for (int k = 0; k < 3; ++k) {
    double se = 0, sss = 0;
    for (int i = 0; i < g.size(); ++i) {
      se += energy[k][i] * energy[k][i] * g.pixel_area();
      sss += ss[k][i] * ss[k][i];
    }
    EXPECT_NEAR(se, 1.0, 1e-12);
    EXPECT_NEAR(sss, 1.0, 1e-12);
    // Same shape: proportional to the unit-RMS mode.
    EXPECT_NEAR(energy[k][40 * 64 + 30] / rms[k][40 * 64 + 30], energy[k][20 * 64 + 37] / rms[k][20 * 64 + 37], 1e-12);
  }
}

}  // namespace
}  // namespace sapps
