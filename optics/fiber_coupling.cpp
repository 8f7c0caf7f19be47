#include "optics/fiber_coupling.hpp"

namespace sapps {

FiberCoupling::FiberCoupling(const std::vector<FiberMode>& modes, double pixel_area, double length)
    : n_(modes.size()), form_(modes.size() * modes.size()) {
  const std::vector<double> gram = mode_gram_matrix(modes, pixel_area);
  for (size_t j = 0; j < n_; ++j)
    for (size_t k = 0; k < n_; ++k)
      form_[j * n_ + k] = gram[j * n_ + k] * std::polar(1.0, (modes[k].beta - modes[j].beta) * length);
}

double FiberCoupling::power(const std::complex<double>* o) const {
  std::complex<double> c = 0;
  for (size_t j = 0; j < n_; ++j)
    for (size_t k = 0; k < n_; ++k) c += std::conj(o[j]) * o[k] * form_[j * n_ + k];
  return c.real();
}

}  // namespace sapps
