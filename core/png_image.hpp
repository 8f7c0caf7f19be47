#pragma once
// Small images for looking at fields: 8-bit grayscale / RGB buffers, a float -> colour mapping
// (gray, viridis, magma; optional log scale), nearest-neighbour upscaling, circle outlines, and
// PNG encoding with libpng (in memory, then written atomically).
//
// Pixel layout: row-major, row 0 at the top of the picture, `channels` bytes per pixel.
// Fields use index iy * n + ix with y increasing with iy; colorize() by default puts iy = 0 at
// the bottom (y up, like HCIPy's imshow_field / matplotlib origin='lower').
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace sapps {

struct Image8 {
  int width = 0;
  int height = 0;
  int channels = 0;  // 1 = gray, 3 = RGB
  std::vector<std::uint8_t> pixels;

  Image8() = default;
  Image8(int w, int h, int ch);  // zero-filled; throws InputError for bad sizes
  std::uint8_t* at(int x, int y) { return pixels.data() + (size_t(y) * width + x) * channels; }
  const std::uint8_t* at(int x, int y) const {
    return pixels.data() + (size_t(y) * width + x) * channels;
  }
};

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

enum class Colormap { gray, viridis, magma };

struct ColorizeOptions {
  Colormap colormap = Colormap::viridis;
  bool log_scale = false;
  // Log scale: values are shown as log10(max(v, vmax * log_floor)); the range spans
  // [log10(vmax * log_floor), log10(vmax)] unless vmin is given.
  double log_floor = 1e-4;
  // Linear range; NaN means the data's min / max. Values outside are clipped.
  double vmin = std::numeric_limits<double>::quiet_NaN();
  double vmax = std::numeric_limits<double>::quiet_NaN();
  bool y_up = true;  // field row iy = 0 at the bottom of the picture
};

// Colour of t in [0, 1] (clipped) for a colormap: linear interpolation in a 10-entry table
// (matplotlib's viridis / magma sampled at i/9).
Rgb colormap_color(Colormap map, double t);

// A width x height field (index iy * width + ix) to an RGB image (channels 3), or to a gray
// image (channels 1; the colormap is ignored, gray levels 0..255). NaN values map to 0 (black).
Image8 colorize(const double* values, int width, int height, const ColorizeOptions& options = {});
Image8 to_gray(const double* values, int width, int height, const ColorizeOptions& options = {});

// Each pixel becomes a factor x factor block.
Image8 upscale_nearest(const Image8& image, int factor);

// Outline of a circle of `radius` pixels centred at (cx, cy), in pixel coordinates where pixel
// (x, y) has its centre at (x, y). Pixels whose centre lies within thickness/2 of the circle
// are set to `color` (gray images take color.r).
void draw_circle(Image8& image, double cx, double cy, double radius, Rgb color,
                 double thickness = 1.0);

// PNG bytes of an 8-bit gray or RGB image.
std::string encode_png(const Image8& image);
// Encodes and writes through write_file_atomically. Throws FileError on failure.
void write_png(const std::string& path, const Image8& image);

}  // namespace sapps
