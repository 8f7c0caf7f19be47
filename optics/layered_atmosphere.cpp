#include "optics/layered_atmosphere.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace sapps {

template <class Real>
LayeredAtmosphere<Real>::LayeredAtmosphere(const InfiniteScreenModel& model, const StaticScreenGenerator& generator,
                                           std::vector<double> fractions, double r0, ShiftInterpolation interpolation)
    : fractions_(std::move(fractions)), r0_(r0), n_(model.grid().n), phase_(size_t(model.grid().size()), Real(0)) {
  double sum = 0;
  for (size_t i = 0; i < fractions_.size(); ++i) {
    if (!(fractions_[i] > 0)) throw InputError("layer " + std::to_string(i) + "'s share of Cn² must be > 0");
    sum += fractions_[i];
  }
  if (fractions_.empty() || std::fabs(sum - 1) > 1e-9) throw InputError("the layers' shares of Cn² must sum to 1");
  if (!(r0 > 0)) throw InputError("r0 must be > 0");
  for (size_t i = 0; i < fractions_.size(); ++i)
    screens_.push_back(std::make_unique<InfiniteScreen<Real>>(model, generator, 1.0, interpolation));
  rotations_.resize(fractions_.size());
}

template <class Real>
void LayeredAtmosphere<Real>::set_directions(const std::vector<double>& directions) {
  if (directions.size() != screens_.size())
    throw InputError(std::to_string(directions.size()) + " wind directions for " + std::to_string(screens_.size()) + " layers");
  for (size_t i = 0; i < directions.size(); ++i) {
    if (!std::isfinite(directions[i])) throw InputError("layer " + std::to_string(i) + "'s wind direction is not finite");
    if (directions[i] != rotations_[i].angle()) rotations_[i] = directions[i] == 0 ? GridRotation() : GridRotation(n_, directions[i]);
  }
}

template <class Real>
void LayeredAtmosphere<Real>::reset(Rng& rng) {
  for (auto& s : screens_) s->reset(rng);
}

template <class Real>
void LayeredAtmosphere<Real>::advance(const std::vector<double>& distances, Rng& rng) {
  if (distances.size() != screens_.size())
    throw InputError(std::to_string(distances.size()) + " layer distances for " + std::to_string(screens_.size()) + " layers");
  for (size_t i = 0; i < screens_.size(); ++i) screens_[i]->advance(distances[i], rng);
}

template <class Real>
void LayeredAtmosphere<Real>::set_r0(double r0) {
  if (!(r0 > 0)) throw InputError("r0 must be > 0");
  r0_ = r0;
}

template <class Real>
const Real* LayeredAtmosphere<Real>::phase() {
  const double scale = std::pow(r0_, -5.0 / 6);
  std::fill(phase_.begin(), phase_.end(), Real(0));
  for (size_t i = 0; i < screens_.size(); ++i) {
    const Real w = Real(std::sqrt(fractions_[i]) * scale);
    const Real* p = screens_[i]->phase();
    if (!rotations_[i].identity()) {
      rotations_[i].add(p, w, phase_.data());
      continue;
    }
    for (size_t k = 0; k < phase_.size(); ++k) phase_[k] += w * p[k];
  }
  return phase_.data();
}

template class LayeredAtmosphere<float>;
template class LayeredAtmosphere<double>;

}  // namespace sapps
