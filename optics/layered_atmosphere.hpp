#pragma once
// Several frozen-flow layers seen through one pupil (as HCIPy's MultiLayerAtmosphere): each layer an
// InfiniteScreen of its own, drawn at r0 = 1 m and moved along +x by its own distance; the phase is
//     φ = Σ_i sqrt(f_i) · r0^(−5/6) · φ_i        (f_i the layer's share of ∫ Cn² dh, Σ f_i = 1),
// which has the statistics of one screen of Fried parameter r0: independent layers' structure
// functions add, and each scales as r0_i^(−5/3) = f_i r0^(−5/3). r0 may change between steps (a
// LEO pass's zenith angle): the weights change, the layers' screens do not. Each layer's screen moves
// along its own +x (the extrusion axis of optics/infinite_screen.hpp) and is seen rotated by its wind
// direction (optics/grid_rotation.hpp), so that it flows along that direction across the pupil.
#include <memory>
#include <vector>

#include "core/rng.hpp"
#include "optics/grid_rotation.hpp"
#include "optics/infinite_screen.hpp"

namespace sapps {

template <class Real>
class LayeredAtmosphere {
 public:
  // model and generator must outlive the atmosphere. fractions: each > 0, summing to 1 (1e-9).
  LayeredAtmosphere(const InfiniteScreenModel& model, const StaticScreenGenerator& generator,
                    std::vector<double> fractions, double r0, ShiftInterpolation interpolation);

  // Each layer a fresh independent screen, drawn in layer order from rng.
  void reset(Rng& rng);
  // Moves layer i by distances[i] >= 0 metres (its speed × the time step), in layer order from rng.
  void advance(const std::vector<double>& distances, Rng& rng);
  void set_r0(double r0);
  // Layer i is seen turned by directions[i] radians (from +x towards +y, the grid's rows), so its flow
  // turns with it (unturned, the phase moves towards −x); all 0 at first.
  void set_directions(const std::vector<double>& directions);
  double r0() const { return r0_; }
  // The phase on the pupil grid (radians at the wavelength of r0), n×n row-major; valid until the next call.
  const Real* phase();
  int layers() const { return int(screens_.size()); }

 private:
  std::vector<std::unique_ptr<InfiniteScreen<Real>>> screens_;
  std::vector<double> fractions_;
  std::vector<GridRotation> rotations_;  // per layer; the identity when unturned
  double r0_;
  int n_;  // the pupil grid is n_ × n_
  std::vector<Real> phase_;
};

}  // namespace sapps
