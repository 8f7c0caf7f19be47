#include "optics/shack_hartmann.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>
#include <tuple>

#include "core/aligned.hpp"
#include "core/error.hpp"
#include "core/sincos.hpp"
#include "optics/lenslet_fresnel.hpp"

namespace sapps {

namespace {

constexpr int L = ShackHartmannSensor::kLanes;
constexpr double kTwoPi = 6.283185307179586;
constexpr double kImageFloor = 1e-10;  // added to every pixel before the centroid, as the reference

// One axis of a cell: its pixels' offsets from the lenslet centre, in pixels. The camera pixels
// of the cell are the same pixels, so the same offsets serve the pupil and the focal plane.
struct Pattern {
  std::vector<double> offset;
  bool symmetric = false;  // offset[k] == −offset[w−1−k] for all k
};

// A run of pixels [k0, k1) along one axis that belongs to the centre m·pitch.
struct AxisGroup {
  int m = 0, k0 = 0, k1 = 0, pattern = 0;
};

// The 1-D focal-plane transform of one axis pattern: G[j] = Σ_k exp(−2πi·s·a_j·b_k)·E[k], with
// s = δ_cam²/(λf) and a, b the camera and pupil offsets (pixels). For a symmetric pattern the
// kernel is folded: with P = E[k] + E[k'], Q = E[k] − E[k'] (k' = w−1−k, so b_k' = −b_k),
// G[j] = Σ C[j][k]·P[k] − i·Σ S[j][k]·Q[k] and G[j'] = the same with +i, where C = cos, S = sin:
// two real h×h products instead of one complex w×w product (4× fewer operations).
template <class Real>
struct AxisKernel {
  int w = 0, h = 0;
  bool symmetric = false;
  std::vector<Real> c, s;    // symmetric: h×h, index j·h + k
  std::vector<Real> kr, ki;  // general: w×w, index j·w + k
  std::vector<Real> offset;  // the w offsets (pixels), for the centroid moments
  Real offset_sum = 0;
};

// Lenslets that share both axis patterns, processed together: lane l holds lenslet lenslet[l].
struct Batch {
  int px = 0, py = 0;      // axis patterns along x and y
  int wx = 0, wy = 0;      // cell width and height (pixels)
  std::size_t offset = 0;  // start of its block in the packed arrays: wy·wx·L values, index (y·wx + x)·L + lane
  int lenslet[L];          // index into lenslets, or −1 for an empty lane
  int slot[L];             // output index (valid-lenslet or lenslet index), or −1
};

struct Plan {
  std::vector<Batch> batches;
  std::vector<int> pixel;  // packed index → grid index
  std::vector<double> amp_d;
  std::vector<float> amp_f;
};
}  // namespace

struct ShackHartmannSensor::Model {
  ShackHartmannParams params;
  Grid grid;
  double pitch = 0, focal = 0, pixel = 0, flux = 0;
  double intensity_scale = 0;  // |Σ amp·e^{iφ}·K_x·K_y|² × this = fraction of input power on a camera pixel
  std::vector<Pattern> patterns;
  std::vector<AxisKernel<double>> kernels_d;
  std::vector<AxisKernel<float>> kernels_f;
  std::vector<AxisGroup> groups;
  std::vector<ShackHartmannLenslet> lenslets;
  std::vector<int> valid;
  std::vector<double> ref_d, ref_f;  // reference centroids (x then y), pixels, per precision
  std::vector<double> ref_m;         // ref_d in metres (public)
  Plan all;                          // every lenslet with pixels (construction, camera_image)
  Plan run;                          // the valid lenslets (measure); optics = fresnel_fft: only .pixel, the whole grid
  // optics = fresnel_fft: the reference's whole-plane propagation, the aperture, each pixel's offset
  // from its lenslet's centre along an axis (pixels).
  std::shared_ptr<const LensletFresnelPropagator> fresnel;
  std::vector<double> amp_full, axis_offset;

  template <class Real>
  const std::vector<AxisKernel<Real>>& kernels() const {
    if constexpr (sizeof(Real) == sizeof(double)) return kernels_d;
    else return kernels_f;
  }
};

namespace {

using Model = ShackHartmannSensor::Model;

template <class Real>
const std::vector<Real>& plan_amp(const Plan& p) {
  if constexpr (sizeof(Real) == sizeof(double)) return p.amp_d;
  else return p.amp_f;
}

// Per-thread scratch: the sensor is shared and const.
template <class Real>
struct Scratch {
  AlignedVector<Real> er, ei, gr, gi, pq;
  void reserve(std::size_t block, std::size_t half) {
    if (er.size() < block) {
      er.resize(block), ei.resize(block), gr.resize(block), gi.resize(block);
    }
    if (pq.size() < 8 * half * L) pq.resize(8 * half * L);
  }
};
template <class Real>
Scratch<Real>& scratch() {
  thread_local Scratch<Real> s;
  return s;
}

// NV lanes as one value, one AVX register: 8 floats or 4 doubles (GCC/Clang vector extensions,
// so the accumulators stay in registers). A batch of L lanes is NV·(L/NV): double runs twice.
template <class Real>
struct LaneVec {
  typedef Real type __attribute__((vector_size(32)));
};
template <class Real>
using V = typename LaneVec<Real>::type;
template <class Real>
constexpr int NV = int(32 / sizeof(Real));
static_assert(L % NV<double> == 0 && L % NV<float> == 0);

template <class Real>
inline V<Real> load(const Real* p) {
  V<Real> v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class Real>
inline void store(Real* p, V<Real> v) {
  std::memcpy(p, &v, sizeof v);
}

// y[j] = Σ_k M[j·h + k]·x[k] for j < h: a real h×h matrix times complex lane-blocks (real and
// imaginary parts apart, block k at k·L). Four rows per pass: each x load feeds 8 multiply-adds
// and the 8 accumulators, 2 inputs and 4 broadcasts fit the 16 AVX registers.
template <class Real>
inline void real_matvec(const Real* M, int h, const Real* xr, const Real* xi, Real* yr, Real* yi) {
  using Vec = V<Real>;
  int j = 0;
  for (; j + 3 < h; j += 4) {
    Vec r0{}, i0{}, r1{}, i1{}, r2{}, i2{}, r3{}, i3{};
    const Real* m0 = M + j * h;
    for (int k = 0; k < h; ++k) {
      const Vec x_r = load(xr + k * L), x_i = load(xi + k * L);
      const Real c0 = m0[k], c1 = m0[h + k], c2 = m0[2 * h + k], c3 = m0[3 * h + k];
      r0 += c0 * x_r, i0 += c0 * x_i, r1 += c1 * x_r, i1 += c1 * x_i;
      r2 += c2 * x_r, i2 += c2 * x_i, r3 += c3 * x_r, i3 += c3 * x_i;
    }
    store(yr + j * L, r0), store(yi + j * L, i0), store(yr + (j + 1) * L, r1), store(yi + (j + 1) * L, i1);
    store(yr + (j + 2) * L, r2), store(yi + (j + 2) * L, i2), store(yr + (j + 3) * L, r3), store(yi + (j + 3) * L, i3);
  }
  for (; j < h; ++j) {
    Vec r{}, i{};
    const Real* mj = M + j * h;
    for (int k = 0; k < h; ++k) r += mj[k] * load(xr + k * L), i += mj[k] * load(xi + k * L);
    store(yr + j * L, r), store(yi + j * L, i);
  }
}

// Applies an axis kernel to `lines` vectors of lane-blocks. Element k of line n (L lanes, real
// and imaginary parts in separate arrays) sits at n·line_stride + k·elem_stride. Works on the NV
// lanes at the given pointers; the caller offsets them for the other lanes.
template <class Real>
void transform_lines(const AxisKernel<Real>& K, const Real* in_re, const Real* in_im, Real* out_re, Real* out_im,
                     int lines, std::ptrdiff_t line_stride, std::ptrdiff_t elem_stride, Real* pq) {
  using Vec = V<Real>;
  const int w = K.w;
  for (int line = 0; line < lines; ++line) {
    const Real* er = in_re + line * line_stride;
    const Real* ei = in_im + line * line_stride;
    Real* gr = out_re + line * line_stride;
    Real* gi = out_im + line * line_stride;
    if (K.symmetric) {
      const int h = K.h;
      Real* pr = pq;
      Real* pi = pq + h * L;
      Real* qr = pq + 2 * h * L;
      Real* qi = pq + 3 * h * L;
      for (int k = 0; k < h; ++k) {
        const int k2 = w - 1 - k;
        const Vec ar = load(er + k * elem_stride), ai = load(ei + k * elem_stride);
        if (k == k2) {  // the middle pixel of an odd cell (offset 0): cos = 1, sin = 0
          store(pr + k * L, ar), store(pi + k * L, ai);
          store(qr + k * L, Vec{}), store(qi + k * L, Vec{});
        } else {
          const Vec br = load(er + k2 * elem_stride), bi = load(ei + k2 * elem_stride);
          store(pr + k * L, ar + br), store(pi + k * L, ai + bi);
          store(qr + k * L, ar - br), store(qi + k * L, ai - bi);
        }
      }
      // A = C·P and B = S·Q, then G[j] = A − iB, G[j'] = A + iB.
      Real* ar = pq + 4 * h * L;
      Real* ai = pq + 5 * h * L;
      Real* br = pq + 6 * h * L;
      Real* bi = pq + 7 * h * L;
      real_matvec(K.c.data(), h, pr, pi, ar, ai);
      real_matvec(K.s.data(), h, qr, qi, br, bi);
      for (int j = 0; j < h; ++j) {
        const Vec a_r = load(ar + j * L), a_i = load(ai + j * L), b_r = load(br + j * L), b_i = load(bi + j * L);
        store(gr + j * elem_stride, a_r + b_i), store(gi + j * elem_stride, a_i - b_r);
        store(gr + (w - 1 - j) * elem_stride, a_r - b_i), store(gi + (w - 1 - j) * elem_stride, a_i + b_r);
      }
    } else {
      for (int j = 0; j < w; ++j) {
        Vec sr{}, si{};
        const Real* krj = K.kr.data() + j * w;
        const Real* kij = K.ki.data() + j * w;
        for (int k = 0; k < w; ++k) {
          const Real a = krj[k], b = kij[k];
          const Vec xr = load(er + k * elem_stride), xi = load(ei + k * elem_stride);
          sr += a * xr - b * xi;
          si += a * xi + b * xr;
        }
        store(gr + j * elem_stride, sr), store(gi + j * elem_stride, si);
      }
    }
  }
}

// Photon noise on a lenslet's expected counts n = Σλ, x = Σλ·a, y = Σλ·b (second moments cxx, cxy,
// cyy): (n, x, y) ~ N(mean, Σλ·v·vᵀ) with v = (1, a, b), the sum of independent Poissons, drawn by the
// Cholesky factor of the 3×3 covariance (3 normals).
inline void draw_moments(double cxx, double cxy, double cyy, Rng& noise, double& n, double& x, double& y) {
  const double l11 = std::sqrt(n);
  const double l21 = x / l11, l31 = y / l11;
  const double d22 = cxx - l21 * l21;
  const double l22 = d22 > 0 ? std::sqrt(d22) : 0.0;
  const double l32 = l22 > 0 ? (cxy - l21 * l31) / l22 : 0.0;
  const double d33 = cyy - l31 * l31 - l32 * l32;
  const double l33 = d33 > 0 ? std::sqrt(d33) : 0.0;
  const double z1 = noise.normal(), z2 = noise.normal(), z3 = noise.normal();
  n += l11 * z1;
  x += l21 * z1 + l22 * z2;
  y += l31 * z1 + l32 * z2 + l33 * z3;
}

// Propagates every batch of a plan and writes, per output slot, the centroid (pixels from the
// lenslet centre, after noise and the 1e-10 floor) and optionally the expected flux (fraction of
// the frame's photons) and the noiseless image. `phase` is packed, or the full grid if `full_grid`.
// noipa: one compiled body for every caller (no inlined or constant-propagated copies, whose
// multiply-add contraction could differ), so the reference frame reproduces its centroids bit
// for bit and a flat wavefront measures exactly zero.
template <class Real>
[[gnu::noipa]] void propagate(const Model& m, const Plan& plan, const Real* phase, bool full_grid, double photons, Rng* noise,
               double* cen_x, double* cen_y, double* flux_out, double* image_out) {
  const auto& kernels = m.kernels<Real>();
  const std::vector<Real>& amp = plan_amp<Real>(plan);
  const double count_scale = photons * m.intensity_scale;  // |F|² → expected photons
  const Real inv2pi = Real(1.0 / kTwoPi);
  Scratch<Real>& sc = scratch<Real>();

  for (const Batch& b : plan.batches) {
    const AxisKernel<Real>& kx = kernels[b.px];
    const AxisKernel<Real>& ky = kernels[b.py];
    const int wx = b.wx, wy = b.wy;
    const std::size_t block = std::size_t(wx) * wy * L;
    sc.reserve(block, std::size_t(std::max(kx.w, ky.w)));
    Real* er = sc.er.data();
    Real* ei = sc.ei.data();
    Real* gr = sc.gr.data();
    Real* gi = sc.gi.data();

    // Field amp·e^{iφ} of the batch's cells. A full-grid phase is gathered first, so that the
    // sincos loop runs on contiguous data and vectorises.
    const Real* ab = amp.data() + b.offset;
    const Real* ph = phase + b.offset;
    if (full_grid) {
      const int* pix = plan.pixel.data() + b.offset;
      for (std::size_t i = 0; i < block; ++i) gr[i] = phase[pix[i]];
      ph = gr;
    }
    for (std::size_t i = 0; i < block; ++i) {
      Real s, c;
      sincos_turns<Real>(ph[i] * inv2pi, s, c);
      er[i] = ab[i] * c, ei[i] = ab[i] * s;
    }

    // Separable transform: along x for each row, then along y for each column. F ends in er/ei.
    for (int o = 0; o < L; o += NV<Real>) {
      transform_lines(kx, er + o, ei + o, gr + o, gi + o, wy, std::ptrdiff_t(wx) * L, L, sc.pq.data() + o);
      transform_lines(ky, gr + o, gi + o, er + o, ei + o, wx, L, std::ptrdiff_t(wx) * L, sc.pq.data() + o);
    }

    // Moments of |F|² in pixel offsets: n = Σ I, x = Σ I·a, y = Σ I·b, and the second moments.
    Real s0[L], sx[L], sy[L], sxx[L], sxy[L], syy[L];
    for (int o = 0; o < L; o += NV<Real>) {
      using Vec = V<Real>;
      Vec v0{}, vx{}, vy{}, vxx{}, vxy{}, vyy{};
      for (int v = 0; v < wy; ++v) {
        Vec r0{}, r1{}, r2{};
        for (int u = 0; u < wx; ++u) {
          const Real a = kx.offset[u];
          const std::size_t i = (std::size_t(v) * wx + u) * L + o;
          const Vec fr = load(er + i), fi = load(ei + i);
          const Vec I = fr * fr + fi * fi;
          r0 += I, r1 += a * I, r2 += (a * a) * I;
        }
        const Real y = ky.offset[v];
        v0 += r0, vx += r1, vxx += r2;
        vy += y * r0, vxy += y * r1, vyy += (y * y) * r0;
      }
      store(s0 + o, v0), store(sx + o, vx), store(sy + o, vy);
      store(sxx + o, vxx), store(sxy + o, vxy), store(syy + o, vyy);
    }

    for (int l = 0; l < L; ++l) {
      if (b.slot[l] < 0) continue;
      double n = count_scale * s0[l], x = count_scale * sx[l], y = count_scale * sy[l];
      if (flux_out) flux_out[b.slot[l]] = m.intensity_scale * s0[l];
      if (image_out) {
        const ShackHartmannLenslet& len = m.lenslets[b.lenslet[l]];
        for (int v = 0; v < wy; ++v)
          for (int u = 0; u < wx; ++u) {
            const std::size_t i = (std::size_t(v) * wx + u) * L + l;
            image_out[std::size_t(len.y0 + v) * m.grid.n + len.x0 + u] = count_scale * (double(er[i]) * er[i] + double(ei[i]) * ei[i]);
          }
      }
      if (noise) {
        if (n > 0 && n >= m.params.gaussian_threshold) {
          draw_moments(count_scale * sxx[l], count_scale * sxy[l], count_scale * syy[l], *noise, n, x, y);
        } else {  // few photons: draw every pixel
          n = x = y = 0;
          for (int v = 0; v < wy; ++v)
            for (int u = 0; u < wx; ++u) {
              const std::size_t i = (std::size_t(v) * wx + u) * L + l;
              const double k = noise->poisson(count_scale * (double(er[i]) * er[i] + double(ei[i]) * ei[i]));
              n += k, x += k * kx.offset[u], y += k * ky.offset[v];
            }
        }
      }
      n += kImageFloor * wx * wy;
      x += kImageFloor * double(kx.offset_sum) * wy;
      y += kImageFloor * double(ky.offset_sum) * wx;
      cen_x[b.slot[l]] = x / n;
      cen_y[b.slot[l]] = y / n;
    }
  }
}

// optics = fresnel_fft: the whole pupil through the lenslet array and one Fresnel propagation
// (optics/lenslet_fresnel.hpp), then, for lenslets ids[slot], the moments of the camera image over
// each cell, photon noise and the 1e-10 floor as in propagate(). Writes centroids (pixels from the
// centre), optionally the expected flux (fraction of the frame's photons) and the noiseless image.
void fresnel_centroids(const Model& m, const std::vector<int>& ids, const double* phase, double photons, Rng* noise,
                       double* cen_x, double* cen_y, double* flux_out, double* image_out, bool floor = true) {
  const int n = m.grid.n;
  thread_local std::vector<double> intensity;
  intensity.resize(size_t(n) * n);
  m.fresnel->intensity(phase, m.amp_full.data(), intensity.data());
  const double count_scale = photons * m.intensity_scale;
  if (image_out)
    for (size_t p = 0; p < intensity.size(); ++p) image_out[p] = count_scale * intensity[p];
  const std::vector<double>& a = m.axis_offset;
  for (int slot = 0; slot < int(ids.size()); ++slot) {
    const ShackHartmannLenslet& len = m.lenslets[size_t(ids[size_t(slot)])];
    double s0 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, ox = 0, oy = 0;
    for (int v = len.y0; v < len.y1; ++v) {
      double r0 = 0, r1 = 0, r2 = 0;
      for (int u = len.x0; u < len.x1; ++u) {
        const double I = intensity[size_t(v) * n + u];
        r0 += I, r1 += a[size_t(u)] * I, r2 += a[size_t(u)] * a[size_t(u)] * I;
      }
      const double b = a[size_t(v)];
      s0 += r0, sx += r1, sxx += r2, sy += b * r0, sxy += b * r1, syy += b * b * r0;
    }
    for (int u = len.x0; u < len.x1; ++u) ox += a[size_t(u)];
    for (int v = len.y0; v < len.y1; ++v) oy += a[size_t(v)];
    const int wx = len.x1 - len.x0, wy = len.y1 - len.y0;
    double cn = count_scale * s0, cx = count_scale * sx, cy = count_scale * sy;
    if (flux_out) flux_out[slot] = m.intensity_scale * s0;
    if (noise) {
      if (cn > 0 && cn >= m.params.gaussian_threshold) {
        draw_moments(count_scale * sxx, count_scale * sxy, count_scale * syy, *noise, cn, cx, cy);
      } else {
        cn = cx = cy = 0;
        for (int v = len.y0; v < len.y1; ++v)
          for (int u = len.x0; u < len.x1; ++u) {
            const double k = noise->poisson(count_scale * intensity[size_t(v) * n + u]);
            cn += k, cx += k * a[size_t(u)], cy += k * a[size_t(v)];
          }
      }
    }
    if (floor) {
      cn += kImageFloor * wx * wy;
      cx += kImageFloor * ox * wy;
      cy += kImageFloor * oy * wx;
    }
    cen_x[slot] = cx / cn;
    cen_y[slot] = cy / cn;
  }
}

// Groups lenslets (in the given order) into batches of identical patterns; slot[i] is the output
// index of lenslet ids[i].
Plan make_plan(const Model& m, const std::vector<int>& ids, const std::vector<double>& aperture) {
  Plan plan;
  const int ng = int(m.groups.size());
  std::vector<std::vector<int>> by_class;  // slot lists, classes in order of first appearance
  auto pattern_pair = [&](int id) {
    const int gy = id / ng, gx = id % ng;
    return std::pair<int, int>(m.groups[gx].pattern, m.groups[gy].pattern);
  };
  const int np = int(m.patterns.size());
  std::vector<int> class_index(std::size_t(np) * np, -1);
  for (int slot = 0; slot < int(ids.size()); ++slot) {
    const auto [px, py] = pattern_pair(ids[slot]);
    int& c = class_index[std::size_t(py) * np + px];
    if (c < 0) c = int(by_class.size()), by_class.emplace_back();
    by_class[c].push_back(slot);
  }
  std::size_t total = 0;  // packed size, so the arrays are allocated once
  for (const auto& slots : by_class) {
    const ShackHartmannLenslet& l0 = m.lenslets[ids[slots[0]]];
    total += (slots.size() + L - 1) / L * std::size_t(l0.x1 - l0.x0) * (l0.y1 - l0.y0) * L;
  }
  plan.pixel.resize(total);
  plan.amp_d.resize(total);
  std::size_t offset = 0;
  for (const auto& slots : by_class) {
    for (std::size_t first = 0; first < slots.size(); first += L) {
      Batch b;
      const ShackHartmannLenslet& l0 = m.lenslets[ids[slots[first]]];
      std::tie(b.px, b.py) = pattern_pair(ids[slots[first]]);
      b.wx = l0.x1 - l0.x0, b.wy = l0.y1 - l0.y0;
      b.offset = offset;
      for (int l = 0; l < L; ++l) {
        const bool used = first + l < slots.size();
        b.slot[l] = used ? slots[first + l] : -1;
        b.lenslet[l] = used ? ids[slots[first + l]] : -1;
      }
      const std::size_t block = std::size_t(b.wx) * b.wy * L;
      for (int y = 0; y < b.wy; ++y)
        for (int x = 0; x < b.wx; ++x)
          for (int l = 0; l < L; ++l) {
            const bool used = b.lenslet[l] >= 0;
            const ShackHartmannLenslet& len = m.lenslets[used ? b.lenslet[l] : b.lenslet[0]];
            const int p = (len.y0 + y) * m.grid.n + len.x0 + x;
            const std::size_t i = offset + (std::size_t(y) * b.wx + x) * L + l;
            plan.pixel[i] = p;
            plan.amp_d[i] = used ? aperture[p] : 0.0;  // an empty lane carries no light
          }
      offset += block;
      plan.batches.push_back(b);
    }
  }
  plan.amp_f.assign(plan.amp_d.begin(), plan.amp_d.end());
  return plan;
}

template <class Real>
AxisKernel<Real> make_kernel(const Pattern& p, double s) {
  AxisKernel<Real> K;
  K.w = int(p.offset.size());
  K.symmetric = p.symmetric;
  K.offset.assign(p.offset.begin(), p.offset.end());
  double sum = 0;
  for (double o : p.offset) sum += o;
  K.offset_sum = Real(sum);
  auto theta = [&](int j, int k) { return kTwoPi * s * p.offset[j] * p.offset[k]; };
  if (K.symmetric) {
    K.h = (K.w + 1) / 2;
    K.c.resize(std::size_t(K.h) * K.h), K.s.resize(std::size_t(K.h) * K.h);
    for (int j = 0; j < K.h; ++j)
      for (int k = 0; k < K.h; ++k) {
        K.c[j * K.h + k] = Real(std::cos(theta(j, k)));
        K.s[j * K.h + k] = Real(std::sin(theta(j, k)));
      }
  } else {
    K.kr.resize(std::size_t(K.w) * K.w), K.ki.resize(std::size_t(K.w) * K.w);
    for (int j = 0; j < K.w; ++j)
      for (int k = 0; k < K.w; ++k) {
        K.kr[j * K.w + k] = Real(std::cos(theta(j, k)));
        K.ki[j * K.w + k] = Real(-std::sin(theta(j, k)));
      }
  }
  return K;
}

// Slopes in metres. `ref` holds reference centroids in pixels; the difference is taken before
// scaling (no multiply-add contraction), so the reference frame itself gives exactly zero.
template <class Real>
void slopes_from_plan(const Model& m, const Real* phase, bool full_grid, double photons, Rng* noise, double* out,
                      const std::vector<double>* ref_px) {
  const int nv = int(m.valid.size());
  if (m.fresnel) {
    // The reference optics runs in float64 whatever the caller's precision; packed is the full grid.
    (void)full_grid;
    if constexpr (sizeof(Real) == sizeof(double)) {
      fresnel_centroids(m, m.valid, phase, photons, noise, out, out + nv, nullptr, nullptr);
    } else {
      thread_local std::vector<double> wide;
      wide.assign(phase, phase + m.grid.size());
      fresnel_centroids(m, m.valid, wide.data(), photons, noise, out, out + nv, nullptr, nullptr);
    }
  } else {
    propagate<Real>(m, m.run, phase, full_grid, photons, noise, out, out + nv, nullptr, nullptr);
  }
  for (int i = 0; i < 2 * nv; ++i) out[i] = (out[i] - (ref_px ? (*ref_px)[i] : 0.0)) * m.pixel;
}

void check_photons(double photons) {
  if (!(photons >= 0) || !std::isfinite(photons))
    throw InputError("ShackHartmannSensor: photons per frame must be finite and >= 0, got " + std::to_string(photons));
}

}  // namespace

void ShackHartmannParams::validate() const {
  if (lenslets < 1) throw ConfigError("shack_hartmann.lenslets", "must be >= 1, got " + std::to_string(lenslets));
  if (!(f_number > 0) || !std::isfinite(f_number)) throw ConfigError("shack_hartmann.f_number", "must be > 0");
  if (!(magnification > 0) || !std::isfinite(magnification)) throw ConfigError("shack_hartmann.magnification", "must be > 0");
  if (!(wavelength > 0) || !std::isfinite(wavelength)) throw ConfigError("shack_hartmann.wavelength", "must be > 0");
  if (!std::isfinite(star_magnitude)) throw ConfigError("shack_hartmann.star_magnitude", "must be finite");
  if (!(frame_time > 0) || !std::isfinite(frame_time)) throw ConfigError("shack_hartmann.frame_time", "must be > 0");
  if (!(gaussian_threshold >= 0) || !std::isfinite(gaussian_threshold))
    throw ConfigError("shack_hartmann.gaussian_threshold", "must be finite and >= 0");
}

ShackHartmannSensor::ShackHartmannSensor(const Grid& pupil, const std::vector<double>& aperture, const ShackHartmannParams& params) {
  params.validate();
  if (pupil.n < 1 || !(pupil.delta > 0)) throw InputError("ShackHartmannSensor: empty pupil grid");
  if (int(aperture.size()) != pupil.size())
    throw InputError("ShackHartmannSensor: aperture has " + std::to_string(aperture.size()) + " values, the grid " +
                     std::to_string(pupil.size()));
  auto m = std::make_shared<Model>();
  m->params = params;
  m->grid = pupil;
  const int n = pupil.n, nl = params.lenslets;
  m->pixel = pupil.delta * params.magnification;
  m->pitch = n * m->pixel / nl;
  m->focal = params.f_number * m->pitch;
  m->flux = 3.9e10 * std::pow(10.0, -params.star_magnitude / 2.5);

  double power = 0;  // Σ amp² (the pixel area cancels)
  for (double a : aperture) {
    if (!std::isfinite(a)) throw InputError("ShackHartmannSensor: aperture has a non-finite value");
    power += a * a;
  }
  if (!(power > 0)) throw InputError("ShackHartmannSensor: the aperture lets no light through");
  // Pixel power = photons · (δ_cam²/(λf))² · |Σ amp·e^{iφ}·K|² / Σ amp² (Fraunhofer with 1/(iλf)).
  const double s = m->pixel * m->pixel / (params.wavelength * m->focal);  // cycles per pixel² (1/72 in the thesis)
  const bool fresnel = params.optics == ShackHartmannOptics::fresnel_fft;
  // The Fresnel propagation keeps |E|² in the pupil's units: a pixel's fraction is |E_f|²/Σ amp².
  m->intensity_scale = fresnel ? 1.0 / power : s * s / power;

  // Axis groups: pixel k (coordinate (k − origin)·δ_cam) belongs to the nearest centre m·pitch;
  // x/pitch = (k − origin)·lenslets/n. An exact tie goes to the upper centre (none occur when the
  // cell edges fall between pixel centres, as for 240/12, 128/12, 240/40, 128/40).
  for (int k = 0; k < n; ++k) {
    const double t = (k - pupil.origin) * nl / n;
    const int c = int(std::floor(t + 0.5));
    if (m->groups.empty() || m->groups.back().m != c) m->groups.push_back({c, k, k + 1, -1});
    else m->groups.back().k1 = k + 1;
  }
  for (AxisGroup& g : m->groups) {
    Pattern p;
    for (int k = g.k0; k < g.k1; ++k) p.offset.push_back((k - pupil.origin) - double(g.m) * n / nl);
    const int w = int(p.offset.size());
    p.symmetric = true;
    for (int k = 0; k < w; ++k) p.symmetric = p.symmetric && std::abs(p.offset[k] + p.offset[w - 1 - k]) < 1e-9;
    int found = -1;
    for (int i = 0; i < int(m->patterns.size()) && found < 0; ++i) {
      const auto& q = m->patterns[i].offset;
      if (q.size() != p.offset.size()) continue;
      bool same = true;
      for (int k = 0; k < w; ++k) same = same && std::abs(q[k] - p.offset[k]) < 1e-9;
      if (same) found = i;
    }
    if (found < 0) found = int(m->patterns.size()), m->patterns.push_back(p);
    g.pattern = found;
  }
  if (fresnel) {
    m->axis_offset.resize(size_t(n));
    for (const AxisGroup& g : m->groups)
      for (int k = g.k0; k < g.k1; ++k) m->axis_offset[size_t(k)] = (k - pupil.origin) - double(g.m) * n / nl;
    std::vector<double> distance(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) distance[size_t(k)] = m->axis_offset[size_t(k)] * m->pixel;
    m->fresnel = std::make_shared<const LensletFresnelPropagator>(n, m->pixel, params.wavelength, m->focal, distance);
    m->amp_full = aperture;
  } else {
    for (const Pattern& p : m->patterns) {
      m->kernels_d.push_back(make_kernel<double>(p, s));
      m->kernels_f.push_back(make_kernel<float>(p, s));
    }
  }

  // Lenslets: rows of cells (y) outer, x fastest.
  for (const AxisGroup& gy : m->groups)
    for (const AxisGroup& gx : m->groups) {
      ShackHartmannLenslet l;
      l.cx = gx.m * m->pitch, l.cy = gy.m * m->pitch;
      l.x0 = gx.k0, l.x1 = gx.k1, l.y0 = gy.k0, l.y1 = gy.k1;
      m->lenslets.push_back(l);
    }

  // Reference frame: unaberrated, noiseless, 1 photon. Its fluxes select the valid lenslets.
  std::vector<int> all_ids(m->lenslets.size());
  for (int i = 0; i < int(all_ids.size()); ++i) all_ids[i] = i;
  if (fresnel) {
    m->all.pixel.resize(size_t(pupil.size()));
    for (int p = 0; p < pupil.size(); ++p) m->all.pixel[size_t(p)] = p;
  } else {
    m->all = make_plan(*m, all_ids, aperture);
  }
  {
    const std::size_t nl_all = m->lenslets.size();
    std::vector<double> zero(m->all.pixel.size(), 0.0), cx(nl_all), cy(nl_all), fl(nl_all);
    if (fresnel) {
      fresnel_centroids(*m, all_ids, zero.data(), 1.0, nullptr, cx.data(), cy.data(), fl.data(), nullptr, false);
    } else {
      propagate<double>(*m, m->all, zero.data(), false, 1.0, nullptr, cx.data(), cy.data(), fl.data(), nullptr);
    }
    const double fmax = *std::max_element(fl.begin(), fl.end());
    for (std::size_t i = 0; i < nl_all; ++i) {
      m->lenslets[i].reference_flux = fl[i];
      m->lenslets[i].valid = fl[i] > 0.5 * fmax;
      if (m->lenslets[i].valid) m->valid.push_back(int(i));
    }
  }
  {
    const int nv = int(m->valid.size());
    m->ref_d.resize(2 * nv), m->ref_f.resize(2 * nv);
    if (fresnel) {
      m->run.pixel = m->all.pixel;  // packed = the full grid: every pixel's light reaches the camera
      const std::vector<double> zero(m->run.pixel.size(), 0.0);
      // The reference estimates its calibration frames without the 1e-10 floor it adds in the loop.
      fresnel_centroids(*m, m->valid, zero.data(), 1.0, nullptr, m->ref_d.data(), m->ref_d.data() + nv, nullptr, nullptr, false);
      m->ref_f = m->ref_d;  // float input runs in float64 too
    } else {
      m->run = make_plan(*m, m->valid, aperture);
      std::vector<double> zd(m->run.pixel.size(), 0.0);
      std::vector<float> zf(m->run.pixel.size(), 0.0f);
      propagate<double>(*m, m->run, zd.data(), false, 1.0, nullptr, m->ref_d.data(), m->ref_d.data() + nv, nullptr, nullptr);
      propagate<float>(*m, m->run, zf.data(), false, 1.0, nullptr, m->ref_f.data(), m->ref_f.data() + nv, nullptr, nullptr);
    }
    for (double r : m->ref_d) m->ref_m.push_back(r * m->pixel);
  }
  m_ = std::move(m);
}

const ShackHartmannParams& ShackHartmannSensor::params() const { return m_->params; }
const Grid& ShackHartmannSensor::pupil_grid() const { return m_->grid; }
double ShackHartmannSensor::pitch() const { return m_->pitch; }
double ShackHartmannSensor::focal_length() const { return m_->focal; }
double ShackHartmannSensor::camera_pixel() const { return m_->pixel; }
double ShackHartmannSensor::photon_flux() const { return m_->flux; }
const std::vector<ShackHartmannLenslet>& ShackHartmannSensor::lenslets() const { return m_->lenslets; }
const std::vector<int>& ShackHartmannSensor::valid_lenslets() const { return m_->valid; }
int ShackHartmannSensor::num_valid() const { return int(m_->valid.size()); }
const std::vector<double>& ShackHartmannSensor::reference_slopes() const { return m_->ref_m; }
int ShackHartmannSensor::packed_size() const { return int(m_->run.pixel.size()); }
const std::vector<int>& ShackHartmannSensor::packed_pixels() const { return m_->run.pixel; }

void ShackHartmannSensor::measure(const double* phase_rad, Rng* noise, double* slopes_out, double frame_time) const {
  measure_photons(phase_rad, noise, slopes_out, m_->flux * frame_time);
}
void ShackHartmannSensor::measure(const float* phase_rad, Rng* noise, double* slopes_out, double frame_time) const {
  measure_photons(phase_rad, noise, slopes_out, m_->flux * frame_time);
}
void ShackHartmannSensor::measure_photons(const double* phase_rad, Rng* noise, double* slopes_out, double photons) const {
  check_photons(photons);
  slopes_from_plan<double>(*m_, phase_rad, true, photons, m_->params.photon_noise ? noise : nullptr, slopes_out, &m_->ref_d);
}
void ShackHartmannSensor::measure_photons(const float* phase_rad, Rng* noise, double* slopes_out, double photons) const {
  check_photons(photons);
  slopes_from_plan<float>(*m_, phase_rad, true, photons, m_->params.photon_noise ? noise : nullptr, slopes_out, &m_->ref_f);
}
void ShackHartmannSensor::calibration_slopes(const double* phase_rad, double* slopes_out) const {
  if (!m_->fresnel) return measure_photons(phase_rad, nullptr, slopes_out, 1.0);
  const int nv = int(m_->valid.size());
  fresnel_centroids(*m_, m_->valid, phase_rad, 1.0, nullptr, slopes_out, slopes_out + nv, nullptr, nullptr, false);
  for (int i = 0; i < 2 * nv; ++i) slopes_out[i] = (slopes_out[i] - m_->ref_d[size_t(i)]) * m_->pixel;
}

void ShackHartmannSensor::measure_packed(const double* phase_packed, Rng* noise, double* slopes_out, double photons) const {
  check_photons(photons);
  slopes_from_plan<double>(*m_, phase_packed, false, photons, m_->params.photon_noise ? noise : nullptr, slopes_out, &m_->ref_d);
}
void ShackHartmannSensor::measure_packed(const float* phase_packed, Rng* noise, double* slopes_out, double photons) const {
  check_photons(photons);
  slopes_from_plan<float>(*m_, phase_packed, false, photons, m_->params.photon_noise ? noise : nullptr, slopes_out, &m_->ref_f);
}

void ShackHartmannSensor::pack(const double* full_grid, double* packed) const {
  const std::vector<int>& pix = m_->run.pixel;
  for (std::size_t i = 0; i < pix.size(); ++i) packed[i] = full_grid[pix[i]];
}
void ShackHartmannSensor::pack(const double* full_grid, float* packed) const {
  const std::vector<int>& pix = m_->run.pixel;
  for (std::size_t i = 0; i < pix.size(); ++i) packed[i] = float(full_grid[pix[i]]);
}

std::vector<double> ShackHartmannSensor::camera_image(const double* phase_rad, double photons) const {
  check_photons(photons);
  const std::size_t nl = m_->lenslets.size();
  std::vector<double> image(m_->grid.size(), 0.0), cx(nl), cy(nl);
  if (m_->fresnel) {
    std::vector<int> ids(nl);
    for (std::size_t i = 0; i < nl; ++i) ids[i] = int(i);
    fresnel_centroids(*m_, ids, phase_rad, photons, nullptr, cx.data(), cy.data(), nullptr, image.data());
  } else {
    propagate<double>(*m_, m_->all, phase_rad, true, photons, nullptr, cx.data(), cy.data(), nullptr, image.data());
  }
  return image;
}

Eigen::MatrixXd interaction_matrix(const ShackHartmannSensor& sensor, const std::vector<std::vector<double>>& mode_surfaces_m,
                                   double probe_m, CalibrationConvention convention) {
  if (!(probe_m > 0) || !std::isfinite(probe_m))
    throw InputError("interaction_matrix: probe must be > 0 metres, got " + std::to_string(probe_m));
  if (mode_surfaces_m.empty()) throw InputError("interaction_matrix: no modes");
  const int npix = sensor.pupil_grid().size();
  const int ns = sensor.num_slopes();
  const double k2 = 2.0 * kTwoPi / sensor.params().wavelength;  // reflection: phase = 2k·surface
  const double denom = convention == CalibrationConvention::reference ? probe_m : 2.0 * probe_m;
  Eigen::MatrixXd im(ns, int(mode_surfaces_m.size()));
  std::vector<double> phase(npix), sp(ns), sm(ns);
  for (int j = 0; j < int(mode_surfaces_m.size()); ++j) {
    const auto& mode = mode_surfaces_m[j];
    if (int(mode.size()) != npix)
      throw InputError("interaction_matrix: mode " + std::to_string(j) + " has " + std::to_string(mode.size()) +
                       " values, the grid " + std::to_string(npix));
    for (int i = 0; i < npix; ++i) phase[i] = k2 * probe_m * mode[i];
    sensor.calibration_slopes(phase.data(), sp.data());
    for (int i = 0; i < npix; ++i) phase[i] = -k2 * probe_m * mode[i];
    sensor.calibration_slopes(phase.data(), sm.data());
    for (int i = 0; i < ns; ++i) im(i, j) = (sp[i] - sm[i]) / denom;
  }
  return im;
}

Eigen::MatrixXd interaction_matrix(const ShackHartmannSensor& sensor, const std::vector<std::vector<double>>& mode_surfaces_m,
                                   CalibrationConvention convention) {
  return interaction_matrix(sensor, mode_surfaces_m, 0.01 * sensor.params().wavelength, convention);
}

}  // namespace sapps
