#include "envs/ao/ao_render.hpp"

#include <cmath>
#include <complex>
#include <filesystem>

#include "core/error.hpp"
#include "core/png_image.hpp"
#include "optics/mft.hpp"
#include "optics/zonal_dm.hpp"

namespace sapps {

std::vector<std::string> render_ao_env(const AoEnv& env, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw FileError(dir + ": cannot create directory: " + ec.message());
  const AoSystem& sys = env.system();
  const auto& c = sys.config();
  const Grid& pupil = sys.pupil();
  std::vector<double> screen;
  env.screen_phase(screen);
  // Mirror phase: reflection doubles the surface.
  std::vector<double> surface(pupil.size(), 0.0);
  if (sys.modal_dm()) sys.modal_dm()->surface(env.actuators().data(), surface.data());
  else sys.zonal_dm()->surface(env.actuators().data(), surface.data());
  const double k = 2 * 2 * M_PI / c.sim.wavelength;
  std::vector<double> phase(pupil.size(), NAN);
  std::vector<cdouble> field(pupil.size(), 0.0);
  const double amp = 1.0 / std::sqrt(sys.aperture_pixels() * pupil.pixel_area());
  for (int p = 0; p < pupil.size(); ++p) {
    if (sys.aperture()[p] == 0) continue;
    phase[p] = screen[p] + k * surface[p];
    field[p] = std::polar(amp, phase[p]);
  }
  std::vector<std::string> paths;
  // Residual phase over the aperture (outside: the lowest colour).
  double lo = INFINITY, hi = -INFINITY;
  for (double v : phase)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  for (double& v : phase)
    if (!std::isfinite(v)) v = lo;
  ColorizeOptions po;
  po.vmin = lo;
  po.vmax = hi;
  paths.push_back(dir + "/phase.png");
  write_png(paths.back(), upscale_nearest(colorize(phase.data(), pupil.n, pupil.n, po), std::max(1, 480 / pupil.n)));

  // Fibre focal plane, log intensity, with the core radius drawn.
  const Grid focal = Grid::symmetric(c.fiber.focal_pixels, c.fiber.focal_extent);
  const double f = c.fiber.focal_length > 0 ? c.fiber.focal_length : c.sim.telescope_diameter / (2 * c.fiber.numerical_aperture);
  const MatrixFourierTransform mft(pupil, focal, c.sim.wavelength, f);
  const std::vector<double> intensity = power(mft.forward(field), focal.pixel_area());
  ColorizeOptions fo;
  fo.colormap = Colormap::magma;
  fo.log_scale = true;
  const int scale = std::max(1, 512 / focal.n);
  Image8 img = upscale_nearest(colorize(intensity.data(), focal.n, focal.n, fo), scale);
  const double radius_m = c.fiber.type == "step_index" ? c.fiber.core_radius
                          : c.fiber.mode_field_radius > 0 ? c.fiber.mode_field_radius
                                                          : matched_mode_field_radius(c.sim.telescope_diameter, f, c.sim.wavelength);
  const double centre = 0.5 * focal.n * scale;
  draw_circle(img, centre, centre, radius_m / focal.delta * scale, Rgb{0, 255, 255}, 1.5);
  paths.push_back(dir + "/focal_plane.png");
  write_png(paths.back(), img);

  // Detector pixels.
  const auto& obs = env.last_measurement().obs;
  const int p = c.detector.pixels;
  ColorizeOptions dopt;
  dopt.colormap = Colormap::gray;
  dopt.vmin = 0;
  dopt.vmax = sys.observation_max();
  paths.push_back(dir + "/detector.png");
  write_png(paths.back(), upscale_nearest(colorize(obs.data(), p, p, dopt), std::max(1, 200 / p)));
  return paths;
}

}  // namespace sapps
