#include "optics/mft.hpp"

#include <cmath>

namespace sapps {

MatrixFourierTransform::MatrixFourierTransform(const Grid& in, const Grid& out, double wavelength, double focal_length)
    : in_(in), out_(out) {
  const double a = 2 * M_PI / (wavelength * focal_length);
  scale_ = in.pixel_area() / cdouble(0, wavelength * focal_length);
  kx_.resize(size_t(out.n) * in.n);
  for (int o = 0; o < out.n; ++o)
    for (int i = 0; i < in.n; ++i) kx_[o * in.n + i] = std::polar(1.0, -a * in.coord(i) * out.coord(o));
}

std::vector<cdouble> MatrixFourierTransform::forward(const std::vector<cdouble>& field) const {
  const int ni = in_.n, no = out_.n;
  // Transform along x for every input row, then along y.
  std::vector<cdouble> rows(size_t(ni) * no);
  for (int iy = 0; iy < ni; ++iy)
    for (int ox = 0; ox < no; ++ox) {
      cdouble s = 0;
      for (int ix = 0; ix < ni; ++ix) s += field[iy * ni + ix] * kx_[ox * ni + ix];
      rows[iy * no + ox] = s;
    }
  std::vector<cdouble> out(size_t(no) * no);
  for (int oy = 0; oy < no; ++oy)
    for (int ox = 0; ox < no; ++ox) {
      cdouble s = 0;
      for (int iy = 0; iy < ni; ++iy) s += rows[iy * no + ox] * kx_[oy * ni + iy];
      out[oy * no + ox] = s * scale_;
    }
  return out;
}

std::vector<double> power(const std::vector<cdouble>& field, double pixel_area) {
  std::vector<double> p(field.size());
  for (size_t i = 0; i < field.size(); ++i) p[i] = std::norm(field[i]) * pixel_area;
  return p;
}

}  // namespace sapps
