#include "optics/infinite_screen.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <string>
#include <type_traits>

#include "core/error.hpp"
#include "optics/infinite_screen_kernels.hpp"

namespace sapps {

using namespace screen_kernels;


// =============================================================================================
// State
// =============================================================================================

// Distance (columns) over which a change of the prefilter's input, or an approximate boundary of
// a window, has decayed below the rounding of Real: |z1|^K, z1 = -0.4306, is 9e-9 for K = 22 and
// 8e-17 for K = 44.
template <class Real>
constexpr int kSplineReach = sizeof(Real) == 4 ? 22 : 44;

template <class Real>
InfiniteScreen<Real>::InfiniteScreen(const InfiniteScreenModel& model, const StaticScreenGenerator& generator, double r0,
                                     ShiftInterpolation interpolation)
    : model_(&model), generator_(&generator), r0_(r0), interpolation_(interpolation), n_(model.n()) {
  if (!(r0 > 0) || !std::isfinite(r0))
    throw InputError("InfiniteScreen: r0 must be positive and finite, got " + std::to_string(r0));
  const Grid& a = model.grid();
  const Grid& b = generator.grid();
  if (a.n != b.n || a.delta != b.delta)
    throw InputError("InfiniteScreen: the model's grid (n = " + std::to_string(a.n) + ", delta = " +
                     std::to_string(a.delta) + ") differs from the generator's (n = " + std::to_string(b.n) +
                     ", delta = " + std::to_string(b.delta) + ")");
  if (model.L0() != generator.L0())
    throw InputError("InfiniteScreen: the model's L0 (" + std::to_string(model.L0()) + ") differs from the generator's (" +
                     std::to_string(generator.L0()) + ")");
  noise_scale_ = std::pow(r0, -5.0 / 6.0);
  const int n = n_;
  constexpr int R = InfiniteScreenModel::panel_rows<Real>();
  panels_ = (n + R - 1) / R;
  // One buffer for the state, each array at a 64-byte boundary.
  size_t total = 0;
  auto place = [&](size_t count) {
    const size_t at = total;
    total += (count * sizeof(Real) + 63) / 64 * 64;
    return at / sizeof(Real);
  };
  const size_t nn = size_t(n) * n;
  screen_at_ = place(nn);
  out_at_ = place(nn);
  gather_at_ = place(3 * size_t(n));
  noise_at_ = place(3 * size_t(n));
  acc_at_ = place(3 * size_t(panels_) * R);
  state_ = LargeBuffer(total);
  std::memset(buf(screen_at_), 0, sizeof(Real) * nn);  // a flat screen
  std::memset(buf(out_at_), 0, sizeof(Real) * nn);
  pointers_.assign(n + 2 * kSplinePad + 64, nullptr);
  stage_pointers_.assign(4 * size_t(n + 2 * kSplinePad), nullptr);
  dirty_ = false;  // flat screen, flat output
}

template <class Real>
InfiniteScreen<Real>::InfiniteScreen(const InfiniteScreenModel& model, const StaticScreenGenerator& generator, double r0,
                                     const double* initial_screen, ShiftInterpolation interpolation)
    : InfiniteScreen(model, generator, r0, interpolation) {
  set_screen(initial_screen);
}

template <class Real>
void InfiniteScreen<Real>::load_rows(const Real* rows) {
  // Row-major n×n into the column ring (logical column L in slot L).
  const int n = n_;
  for (int i = 0; i < n; ++i) pointers_[i] = rows + size_t(i) * n;
  const Real one = 1;
  columns_to_rows<Real, 1>(pointers_.data(), &one, n, buf(screen_at_));  // rows are the columns of the transpose
  head_ = 0;
  t_ = shift_px_ = 0;
  extruded_ = 0;
  dirty_ = false;
  coef_valid_ = false;
}

template <class Real>
void InfiniteScreen<Real>::reset(Rng& rng) {
  // Generate straight into the output buffer: it is also the unshifted phase.
  generator_->generate(rng, r0_, buf(out_at_));
  load_rows(buf(out_at_));
}

template <class Real>
void InfiniteScreen<Real>::set_screen(const double* phase) {
  if (!phase) throw InputError("InfiniteScreen::set_screen: null screen");
  Real* out = buf(out_at_);
  for (size_t i = 0; i < size_t(n_) * n_; ++i) out[i] = Real(phase[i]);
  load_rows(out);
}

template <class Real>
void InfiniteScreen<Real>::extrude(int k, Rng& rng) {
  // k (<= 3) new columns y_0 .. y_{k-1} at once. Column j's stencil is [u_j; v_j; e_j]: u_j (the
  // column n-1 after j extrusions) = c1, y_0, y_1; v_j (column n-2) = c2, c1, y_0; e_j (the extra
  // pixels) = column n-1-d_iy+j of the current screen for row iy (d >= 2 keeps them there for
  // j <= 2). Every column sums s·B r_j, then A3 e_j, A2 v_j, A1 u_j, each in column order (one
  // rounding whatever k); A2 and A1 reach the not yet known y_j in later passes, so A3 and B are
  // read once for all k columns, and A2, A1 once per column that needs them.
  const int n = n_;
  constexpr int R = InfiniteScreenModel::panel_rows<Real>();
  const size_t pn = size_t(panels_) * R;
  const int* extra = model_->extra_column().data();
  Real* e = buf(gather_at_);
  Real* r = buf(noise_at_);
  Real* acc = buf(acc_at_);
  for (int j = 0; j < k; ++j) {
    for (int iy = 0; iy < n; ++iy) e[size_t(j) * n + iy] = column(extra[iy] + j)[iy];
    fill_standard_normal(rng, r + size_t(j) * n, size_t(n));
    for (int iy = 0; iy < n; ++iy) r[size_t(j) * n + iy] *= Real(noise_scale_);
  }
  std::memset(acc, 0, sizeof(Real) * pn * k);
  const Real* c1 = column(n - 1);
  const Real* c2 = column(n - 2);
  Real* y[3] = {acc, acc + pn, acc + 2 * pn};
  const Real* rs[3] = {r, r + n, r + 2 * n};
  const Real* es[3] = {e, e + n, e + 2 * n};
  auto a_block = [&](int p, int block) {  // 0: A3 (extra pixels), 1: A2, 2: A1
    const int bcols = std::min(n, p * R + R);
    return model_->template panel<Real>(p) + size_t(bcols + block * n) * R;
  };
  if (k == 1) {
    // One vector per block: B panel by panel, then A3 and A2 three panels at a time (enough
    // independent chains to hide the FMA latency).
    for (int p = 0; p < panels_; ++p) {
      Real* const a[1] = {y[0] + size_t(p) * R};
      panel_fma_q<Real>(model_->template panel<Real>(p), std::min(n, p * R + R), 1, rs, a);
    }
    all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 0); }, es[0], y[0]);
    all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 1); }, c2, y[0]);
  } else {
    // 2-3 vectors per block: panel by panel, its B, A3 and A2 read as one stream.
    for (int p = 0; p < panels_; ++p) {
      const int bcols = std::min(n, p * R + R);
      Real* const a[3] = {y[0] + size_t(p) * R, y[1] + size_t(p) * R, y[2] + size_t(p) * R};
      panel_fma_q<Real>(model_->template panel<Real>(p), bcols, k, rs, a);
      panel_fma_q<Real>(a_block(p, 0), n, k, es, a);
      const Real* v[2] = {c2, c1};
      panel_fma_q<Real>(a_block(p, 1), n, 2, v, a);
    }
  }
  all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 2); }, c1, y[0]);
  // Later sweeps alternate direction: each starts on the panels the previous one read last.
  if (k >= 2) {
    all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 2); }, y[0], y[1], true);
    if (k == 3) all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 1); }, y[0], y[2]);
  }
  if (k == 3) all_panels_fma<Real>(panels_, n, [&](int p) { return a_block(p, 2); }, y[1], y[2], true);
  // The new columns replace logical columns 0 .. k-1, which then become n-k .. n-1.
  for (int j = 0; j < k; ++j) std::memcpy(slot((head_ + j) % n), y[j], sizeof(Real) * n);
  head_ = (head_ + k) % n;
}

template <class Real>
void InfiniteScreen<Real>::advance(double dx, Rng& rng) {
  if (!(dx >= 0) || !std::isfinite(dx))
    throw InputError("InfiniteScreen::advance: dx must be finite and >= 0 (wind along +x only), got " + std::to_string(dx));
  if (dx == 0) return;
  // Position = extruded_ + shift_px_ pixels. The reference extrudes round(position) columns in all
  // (numpy: half to even); tracking the bounded remainder instead of the position in metres keeps
  // whole-pixel moves exact and the precision independent of the distance travelled.
  const double r = shift_px_ + dx / model_->grid().delta;
  int64_t k = int64_t(std::floor(r));
  const double frac = r - double(k);
  if (frac > 0.5 || (frac == 0.5 && ((extruded_ + k) & 1) != 0)) ++k;  // tie: even absolute count
  // Groups of up to 3 (the extra pixels stay inside the stored screen; for n < 6 fewer, so that
  // the new columns never overwrite columns n-2, n-1 of the stencil).
  const int64_t group = std::max(1, std::min(3, n_ - 3));
  for (int64_t done = 0; done < k;) {
    const int g = int(std::min(group, k - done));
    extrude(g, rng);
    done += g;
    extruded_ += g;
  }
  shift_px_ = r - double(k);
  dirty_ = true;
}

template <class Real>
void InfiniteScreen<Real>::set_time(double t, double velocity, Rng& rng) {
  if (!std::isfinite(t) || t < t_)
    throw InputError("InfiniteScreen::set_time: time must not go backwards (now " + std::to_string(t_) + ", asked " +
                     std::to_string(t) + ")");
  if (!(velocity >= 0) || !std::isfinite(velocity))
    throw InputError("InfiniteScreen::set_time: velocity must be finite and >= 0 (wind along +x), got " +
                     std::to_string(velocity));
  advance(velocity * (t - t_), rng);
  t_ = t;
}

template <class Real>
void InfiniteScreen<Real>::set_interpolation(ShiftInterpolation interpolation) {
  if (interpolation != interpolation_) dirty_ = true;
  interpolation_ = interpolation;
}

template <class Real>
const Real* InfiniteScreen<Real>::phase() {
  if (dirty_) {
    compute_phase(buf(out_at_));
    dirty_ = false;
  }
  return buf(out_at_);
}

template <class Real>
void InfiniteScreen<Real>::stored_screen(Real* out) const {
  std::vector<const Real*> cols(n_);
  for (int i = 0; i < n_; ++i) cols[i] = column(i);
  const Real one = 1;
  columns_to_rows<Real, 1>(cols.data(), &one, n_, out);
}

template <class Real>
void InfiniteScreen<Real>::copy_stored_screen(Real* out) {
  for (int i = 0; i < n_; ++i) pointers_[i] = column(i);  // as stored_screen, without allocating
  const Real one = 1;
  columns_to_rows<Real, 1>(pointers_.data(), &one, n_, out);
}

namespace {
// Per-thread scratch for a window's causal passes (u1, then u2 over the same columns).
template <class Real>
Real* filter_scratch(size_t count) {
  thread_local LargeBuffer buffer;
  if (buffer.bytes() < count * sizeof(Real)) buffer = LargeBuffer(count * sizeof(Real));
  return buffer.as<Real>();
}
}  // namespace

template <class Real>
void InfiniteScreen<Real>::filter_window(int a, int w) {
  // Logical coefficient columns [a, a + w). Input of column L: screen column clamp(L - pad)
  // (scipy's 'edge' padding). The coefficients c and the first pole's anti-causal pass v1 go to
  // their rings; the causal passes u1, u2 to scratch, except at the column the next right window
  // continues from (saved_column_), which is kept.
  const int n = n_, m = n + 2 * kSplinePad;
  const bool starts = a == 0, ends = a + w == m;
  const int inputs = starts ? std::max(w, std::min(m, 56)) : w;  // the mirror initialisation reads ahead
  const Real** in = pointers_.data();
  for (int i = 0; i < inputs; ++i) in[i] = column(std::clamp(a + i - kSplinePad, 0, n - 1));
  Real* scratch = filter_scratch<Real>(size_t(w) * n);
  Real** c = stage_pointers_.data();
  Real** u1 = c + m;
  Real** v1 = u1 + m;
  Real** u2 = v1 + m;
  const int keep = saved_column();
  for (int i = 0; i < w; ++i) {
    const int sl = (coef_head_ + a + i) % m;
    c[i] = ring(0, sl), v1[i] = ring(1, sl);
    u1[i] = a + i == keep ? saved(0) : scratch + size_t(i) * n;
    u2[i] = a + i == keep ? saved(1) : scratch + size_t(i) * n;
  }
  FilterWindow<Real> f{w, m, n, starts && ends, in, u1, v1, u2, c};
  if (!starts) {  // the previous update kept u1, u2 at this window's column a - 1
    f.left_u1 = saved(0);
    f.left_u2 = saved(1);
  }
  if (!ends) {
    const int sl = (coef_head_ + a + w) % m;
    f.right_v1 = ring(1, sl);
    f.right_c = ring(0, sl);
  }
  spline5_filter(f);
}

template <class Real>
int InfiniteScreen<Real>::saved_column() const {
  return n_ + kSplinePad - 1 - kSplineReach<Real>;  // m - pad - 1 - K
}

template <class Real>
void InfiniteScreen<Real>::update_spline_coefficients() {
  // The coefficients of logical column L (padded row position L) live in ring slot
  // (coef_head_ + L) mod m, with the first pole's anti-causal pass v1. After k more extrusions the
  // old columns moved by k: only the first pad + K and the last pad + k + K columns differ by
  // more than the rounding (K = kSplineReach: a change of the input decays as 0.43^distance
  // through every pass), and those two windows are refiltered, each continuing the filter's
  // passes from its inner end: the right one from the causal passes u1, u2 kept at logical column
  // m - pad - 1 - K (which is its column a - 1 now), the left one from the rings' v1 and c.
  // Otherwise (a new screen, or many columns) the whole row is filtered: exactly scipy's
  // algorithm.
  const int n = n_, m = n + 2 * kSplinePad;
  constexpr int K = kSplineReach<Real>;
  const int64_t k = extruded_ - coef_extruded_;
  if (coef_valid_ && k == 0) return;
  if (spline_.bytes() == 0) {  // allocated on first use: the other interpolations never need it
    spline_ = LargeBuffer(sizeof(Real) * (2 * size_t(m) * n + 2 * size_t(n)));
    coef_valid_ = false;
  }
  const int64_t keep_right = kSplinePad + k + K, keep_left = kSplinePad + K;
  if (!coef_valid_ || keep_left + keep_right >= m) {
    coef_head_ = 0;
    filter_window(0, m);
  } else {
    coef_head_ = int((coef_head_ + k) % m);
    filter_window(int(m - keep_right), int(keep_right));
    filter_window(0, int(keep_left));
  }
  coef_valid_ = true;
  coef_extruded_ = extruded_;
}

template <class Real>
void InfiniteScreen<Real>::compute_phase(Real* out) {
  const int n = n_;
  const double f = shift_px_;
  if (f == 0.0) {  // exact copy of the stored screen
    copy_stored_screen(out);
    return;
  }
  const int fl = int(std::floor(f));  // -1 or 0
  const double x = f - fl;            // in [0, 1)
  double wd[6];
  // Column pointers for output column j's first tap at screen column j + off, clamped ('nearest').
  auto clamped = [&](int off, int taps) {
    for (int i = 0; i < n + taps - 1; ++i) pointers_[i] = column(std::clamp(i + off, 0, n - 1));
  };
  switch (interpolation_) {
    case ShiftInterpolation::linear: {
      const Real w[2] = {Real(1.0 - x), Real(x)};
      clamped(fl, 2);
      columns_to_rows<Real, 2>(pointers_.data(), w, n, out);
      return;
    }
    case ShiftInterpolation::cubic: {
      cubic_weights(x, wd);
      const Real w[4] = {Real(wd[0]), Real(wd[1]), Real(wd[2]), Real(wd[3])};
      clamped(fl - 1, 4);
      columns_to_rows<Real, 4>(pointers_.data(), w, n, out);
      return;
    }
    case ShiftInterpolation::spline5: {
      update_spline_coefficients();
      spline5_weights(x, wd);
      // The prefilter's gain is folded into the weights (the filter is linear).
      double gain = 1.0;
      for (const double z : kSplinePoles) gain *= (1.0 - z) * (1.0 - 1.0 / z);
      Real w[6];
      for (int t = 0; t < 6; ++t) w[t] = Real(wd[t] * gain);
      // Output column j samples the padded coordinate j + pad + f: six knots from j + pad + fl - 2.
      const int m = n + 2 * kSplinePad;
      for (int i = 0; i < n + 5; ++i) pointers_[i] = coefficient_slot((coef_head_ + i + kSplinePad + fl - 2) % m);
      columns_to_rows<Real, 6>(pointers_.data(), w, n, out);
      return;
    }
  }
}

template class InfiniteScreen<float>;
template class InfiniteScreen<double>;

}  // namespace sapps
