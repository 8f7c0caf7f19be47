#pragma once
// Frozen-flow phase screens of unlimited length by auto-regressive extrusion (Assémat et al. 2006;
// A§4.4-4.5), wind along +x only: the content moves towards -x and new columns enter at
// ix = n-1 (the reference's 'right' extrusion).
//
// MODEL (immutable, shared by every env): the stencil and the two operators, for r0 = 1 m:
//   new column x (n px, one δ beyond ix = n-1) given the stencil z (3n px: columns n-1 and n-2,
//   plus one pixel per row at column n-1-d_iy, d_iy = Geometric(p) + 1 >= 2, p = 0.5 as the
//   reference):
//     A = C_xz C_zz⁻¹ (n × 3n),   B Bᵀ = C_xx - A C_zx (B lower triangular, n × n),
//   so that a new column is A z + r0^(-5/6) B r with r ~ N(0, I). (The reference scales B by
//   sqrt(Cn²) in its rad·m units; here phases are radians at the wavelength of r0.)
//   Built in ~20 ms at 240²: covariances tabulated over the pixel offsets that occur
//   (VonKarman::covariances, bit-identical to covariance()), one partial Cholesky of the joint
//   covariance of [z; x] (L11, L21 and Σ = C_xx - L21 L21ᵀ), A = L21 L11⁻¹, and B from Σ by the
//   reference's eigen-decomposition + QR (which fixes B's column signs). cond(C_zz) ≈ 2e8, so A
//   is determined to ~3e-10 relative by any backward-stable method (the conditional mean A z of
//   realistic stencils to ~5e-12); tests/optics/test_model_construction.cpp holds the
//   construction to the direct one within those bounds.
// STATE (per env, ~0.5 MB float + 0.5 MB for spline5): the screen as a ring of n columns (each
// column's rows contiguous): an extrusion writes one column, the stencil's columns are
// contiguous, and every shift is a weighted sum of columns written transposed into the
// row-major output. Extrusions run in groups of up to 3 columns (A3 and B read once for the
// group, A2 and A1 once per column that needs them), each column summing its terms in one fixed
// order, so that the screen depends on the distance moved, not on how it was split into steps.
// spline5 keeps the prefiltered coefficients as a ring of columns and, after k extrusions,
// refilters only the columns near both ends that moved by more than the rounding (see
// update_spline_coefficients); a row filtered from scratch is scipy's algorithm term for term.
//
// Sub-pixel shift: after moving by `c` metres, round(c/δ) columns have been extruded (round half
// to even, as numpy) and the remainder s = c - round(c/δ)·δ ∈ [-δ/2, δ/2] is applied by
// interpolation: phase[iy][ix] = S(iy, ix + s/δ), edge values replicated beyond the
// screen ('nearest'). A zero remainder returns the stored screen exactly.
//
// Statistics (tests/optics/test_screen_statistics.cpp): with the reference's stencil (p = 0.5,
// extra pixels within ~10 columns of the edge) extruded screens keep the small scales and the
// statistics along y, but lose large-scale structure along x (L0 = 10 m, after 2 widths:
// D_x(120 px) about -18 %, tip/tilt-removed variance about +5 %, growing with distance; HCIPy
// notes the same flaw for large outer scales). p = 0.05 (mean 20 columns back) matches theory
// within the sampling error at the same cost.
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "core/rng.hpp"
#include "optics/grid.hpp"
#include "optics/static_screen.hpp"

namespace sapps {

enum class ShiftInterpolation {
  spline5,  // the reference: scipy.ndimage order-5 B-spline with prefilter, mode 'nearest'
            // (row padded by 12 edge pixels, mirror-initialised IIR prefilter, 6 taps)
  cubic,    // Keys cubic convolution (a = -0.5, Catmull-Rom), 4 taps, no prefilter
  linear,   // 2 taps
};

class InfiniteScreenModel {
 public:
  using MatrixD = Eigen::MatrixXd;
  using MatrixF = Eigen::MatrixXf;
  // Read-only views of the operators (column-major), held in one LargeBuffer.
  template <class Real>
  using View = Eigen::Map<const Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>, Eigen::Aligned32>;

  // Builds the stencil (from stencil_seed) and A, B. Needs grid.n >= 4.
  // extra_pixel_p: parameter of the geometric law of the extra pixels' distance (0.5: the
  // reference; smaller values reach further back, see "Statistics" above).
  InfiniteScreenModel(const Grid& grid, double L0, uint64_t stencil_seed = 0, double extra_pixel_p = 0.5);
  InfiniteScreenModel(const InfiniteScreenModel& o);
  InfiniteScreenModel& operator=(const InfiniteScreenModel& o);
  InfiniteScreenModel(InfiniteScreenModel&& o) noexcept;
  InfiniteScreenModel& operator=(InfiniteScreenModel&& o) noexcept;

  const Grid& grid() const { return grid_; }
  int n() const { return grid_.n; }
  double L0() const { return L0_; }
  // Column of row iy's extra stencil pixel (n-1-d_iy, d_iy in [2, n-1]).
  const std::vector<int>& extra_column() const { return extra_column_; }
  // Operators for r0 = 1 m. A: n × 3n acting on [column n-1; column n-2; extra pixels];
  // B: n × n, lower triangular (upper part stored as zeros).
  const View<double>& A() const { return A_d_; }
  const View<double>& B() const { return B_d_; }
  template <class Real>
  const View<Real>& A_as() const;
  template <class Real>
  const View<Real>& B_as() const;
  // Smallest eigenvalue of C_xx - A C_zx before clamping at 0 (diagnostic of conditioning).
  double min_innovation_eigenvalue() const { return min_eig_; }

  // The extrusion kernel's copy of B and A (the same values): row panels of panel_rows<Real>()
  // rows (zero beyond n), each holding, column after column with its rows contiguous, B's
  // columns 0 .. min(n, first row + rows) - 1, then A's extra-pixel, column-(n-2) and
  // column-(n-1) blocks (n columns each).
  template <class Real>
  static constexpr int panel_rows() {
    return sizeof(Real) == 4 ? 24 : 12;
  }
  template <class Real>
  const Real* panel(int p) const;

 private:
  Grid grid_;
  double L0_;
  std::vector<int> extra_column_;
  // Lays out A, B (double, then float) in storage_ (allocated first if `allocate` and it has not
  // the size) and points the views at them.
  void bind_views(bool allocate);
  void pack_panels();
  LargeBuffer storage_;
  std::vector<size_t> panel_offset_d_, panel_offset_f_;  // bytes from the start of storage_
  View<double> A_d_{nullptr, 0, 0}, B_d_{nullptr, 0, 0};
  View<float> A_f_{nullptr, 0, 0}, B_f_{nullptr, 0, 0};
  double min_eig_ = 0;
};

template <class Real>
class InfiniteScreen {
 public:
  // model and generator must outlive the screen and describe the same grid and L0.
  // r0: Fried parameter (m) at the wavelength of the phase. The screen starts flat (zero) until
  // reset() or set_screen().
  InfiniteScreen(const InfiniteScreenModel& model, const StaticScreenGenerator& generator, double r0,
                 ShiftInterpolation interpolation = ShiftInterpolation::spline5);
  // Replay: starts from this fixed n×n screen (row-major, radians at the wavelength of r0), as
  // set_screen(); r0 then only scales the columns extruded beyond it.
  InfiniteScreen(const InfiniteScreenModel& model, const StaticScreenGenerator& generator, double r0,
                 const double* initial_screen, ShiftInterpolation interpolation = ShiftInterpolation::spline5);

  // A fresh independent screen from the generator; distance and time back to 0.
  void reset(Rng& rng);
  // Replay: this fixed n×n screen (row-major, radians) becomes the stored screen; distance and
  // time back to 0. Moving on extrudes statistically consistent columns beyond it.
  void set_screen(const double* phase);
  // Moves the screen by dx >= 0 metres along +x: extrudes the whole pixels that the rounded
  // position gained and keeps the remainder as the sub-pixel shift.
  void advance(double dx, Rng& rng);
  // The reference's layer.t = t: advance(velocity · (t - time())). t must not go backwards and
  // velocity must be >= 0.
  void set_time(double t, double velocity, Rng& rng);

  // The current n×n phase (row-major, iy*n + ix, radians), with the sub-pixel shift applied.
  // Computed lazily on the first call after a change; valid until the next change.
  const Real* phase();
  // The same into a caller's buffer (always recomputed).
  void compute_phase(Real* out);
  // The stored (unshifted) screen, row-major.
  void stored_screen(Real* out) const;

  double r0() const { return r0_; }
  double distance() const { return (double(extruded_) + shift_px_) * model_->grid().delta; }  // metres since reset
  double subpixel_shift() const { return shift_px_; }  // remainder in pixels, [-0.5, 0.5]
  double time() const { return t_; }
  int64_t extruded_columns() const { return extruded_; }
  ShiftInterpolation interpolation() const { return interpolation_; }
  void set_interpolation(ShiftInterpolation interpolation);
  const InfiniteScreenModel& model() const { return *model_; }

 private:
  Real* buf(size_t at) { return state_.as<Real>() + at; }
  const Real* buf(size_t at) const { return state_.as<Real>() + at; }
  // Logical column L (0..n-1) of the stored screen, rows contiguous; its ring slot.
  const Real* column(int L) const { return buf(screen_at_) + size_t((head_ + L) % n_) * n_; }
  Real* slot(int s) { return buf(screen_at_) + size_t(s) * n_; }
  // Ring r (0: coefficients, 1: the first pole's anti-causal pass v1), slot s; a ring holds the
  // padded row's n + 2·kPad columns. saved(0/1): the causal passes u1, u2 at saved_column().
  static constexpr int kPad = 12;  // scipy pads 12 px by edge replication for mode 'nearest'
  Real* ring(int r, int s) { return spline_.as<Real>() + (size_t(r) * (n_ + 2 * kPad) + size_t(s)) * n_; }
  Real* coefficient_slot(int s) { return ring(0, s); }
  Real* saved(int which) { return spline_.as<Real>() + (2 * size_t(n_ + 2 * kPad) + size_t(which)) * n_; }
  int saved_column() const;
  void load_rows(const Real* rows);
  void copy_stored_screen(Real* out);
  void extrude(int k, Rng& rng);
  void update_spline_coefficients();
  void filter_window(int a, int w);

  const InfiniteScreenModel* model_;
  const StaticScreenGenerator* generator_;
  double r0_;
  double noise_scale_;  // r0^(-5/6)
  ShiftInterpolation interpolation_;
  int n_;
  int panels_ = 0;          // row panels of the model's packed operators
  int head_ = 0;            // ring slot of logical column 0
  double t_ = 0;
  int64_t extruded_ = 0;    // columns extruded since reset: round(position)
  double shift_px_ = 0;     // position - extruded_, in pixels, within [-0.5, 0.5]
  bool dirty_ = true;       // the output is stale
  // Spline coefficients: a ring of n + 24 columns (logical column L in slot (coef_head_ + L) mod
  // (n + 24)), valid for the screen after coef_extruded_ extrusions.
  bool coef_valid_ = false;
  int coef_head_ = 0;
  int64_t coef_extruded_ = 0;
  // One buffer (LargeBuffer: cheap to fault in) for all arrays, at these offsets (in Reals): the
  // screen (column ring, n×n), the output (row-major n×n), the extrusion's gathered extra
  // pixels, noise and accumulators. spline5's two rings and two kept columns are a second buffer,
  // allocated on first use.
  LargeBuffer state_, spline_;
  size_t screen_at_ = 0, out_at_ = 0, gather_at_ = 0, noise_at_ = 0, acc_at_ = 0;
  std::vector<const Real*> pointers_;  // column pointer tables of the shift kernels and the prefilter
  std::vector<Real*> stage_pointers_;
};

extern template class InfiniteScreen<float>;
extern template class InfiniteScreen<double>;

}  // namespace sapps
