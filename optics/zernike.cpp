#include "optics/zernike.hpp"

#include <cmath>
#include <cstdlib>

#include "core/error.hpp"

namespace sapps {

std::pair<int, int> noll_to_nm(int j) {
  if (j < 1) throw InputError("noll_to_nm: Noll index must be >= 1, got " + std::to_string(j));
  int n = 0;
  while ((n + 1) * (n + 2) / 2 < j) ++n;
  const int k = j - n * (n + 1) / 2;  // 1..n+1 within the radial order
  // |m| takes values of n's parity; the k-th entry in increasing |m| (each nonzero |m| twice).
  int m = (n % 2 == 0) ? 2 * (k / 2) : 2 * ((k - 1) / 2) + 1;
  // Even j -> cosine (m > 0), odd j -> sine (m < 0).
  if (m != 0 && j % 2 == 1) m = -m;
  return {n, m};
}

double zernike_radial(int n, int m, double rho) {
  m = std::abs(m);
  if ((n - m) % 2 != 0) return 0.0;
  double sum = 0;
  for (int k = 0; k <= (n - m) / 2; ++k) {
    const double c = ((k % 2) ? -1.0 : 1.0) * std::tgamma(n - k + 1) /
                     (std::tgamma(k + 1) * std::tgamma((n + m) / 2 - k + 1) * std::tgamma((n - m) / 2 - k + 1));
    sum += c * std::pow(rho, n - 2 * k);
  }
  return sum;
}

double zernike_value(int j, double x, double y, double diameter) {
  const auto [n, m] = noll_to_nm(j);
  const double rho = 2.0 * std::hypot(x, y) / diameter;
  if (!(rho < 1.0)) return 0.0;
  const double theta = std::atan2(y, x);
  const double radial = std::sqrt(n + 1.0) * zernike_radial(n, m, rho);
  if (m == 0) return radial;
  if (m > 0) return radial * std::sqrt(2.0) * std::cos(m * theta);
  return radial * std::sqrt(2.0) * std::sin(-m * theta);
}

std::vector<std::vector<double>> zernike_basis(const Grid& grid, int count, double diameter, int first) {
  std::vector<std::vector<double>> modes(count, std::vector<double>(grid.size()));
  for (int iy = 0; iy < grid.n; ++iy)
    for (int ix = 0; ix < grid.n; ++ix)
      for (int k = 0; k < count; ++k)
        modes[k][iy * grid.n + ix] = zernike_value(first + k, grid.coord(ix), grid.coord(iy), diameter);
  return modes;
}

}  // namespace sapps
