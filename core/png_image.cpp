#include "core/png_image.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>

#include "core/atomic_file.hpp"
#include "core/error.hpp"

namespace sapps {

Image8::Image8(int w, int h, int ch) : width(w), height(h), channels(ch) {
  if (w <= 0 || h <= 0) throw InputError("Image8: size must be positive");
  if (ch != 1 && ch != 3) throw InputError("Image8: channels must be 1 or 3");
  pixels.assign(size_t(w) * h * ch, 0);
}

namespace {

// matplotlib's colormaps at t = i/9, i = 0..9 (rounded to 8 bits).
constexpr std::uint8_t kViridis[10][3] = {
    {0x44, 0x01, 0x54}, {0x48, 0x28, 0x78}, {0x3e, 0x49, 0x89}, {0x31, 0x68, 0x8e},
    {0x26, 0x82, 0x8e}, {0x1f, 0x9e, 0x89}, {0x35, 0xb7, 0x79}, {0x6e, 0xce, 0x58},
    {0xb5, 0xde, 0x2b}, {0xfd, 0xe7, 0x25}};
constexpr std::uint8_t kMagma[10][3] = {
    {0x00, 0x00, 0x04}, {0x18, 0x0f, 0x3d}, {0x44, 0x0f, 0x76}, {0x72, 0x1f, 0x81},
    {0x9e, 0x2f, 0x7f}, {0xcd, 0x40, 0x71}, {0xf1, 0x60, 0x5d}, {0xfd, 0x96, 0x68},
    {0xfe, 0xca, 0x8d}, {0xfc, 0xfd, 0xbf}};

std::uint8_t to_byte(double v) { return std::uint8_t(std::lround(std::clamp(v, 0.0, 255.0))); }

// Maps every value to t in [0, 1] (NaN stays NaN), following the options.
std::vector<double> normalise(const double* values, int width, int height,
                              const ColorizeOptions& o) {
  if (!values) throw InputError("colorize: null values");
  if (width <= 0 || height <= 0) throw InputError("colorize: size must be positive");
  const size_t count = size_t(width) * height;
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < count; ++i) {
    if (std::isnan(values[i])) continue;
    lo = std::min(lo, values[i]);
    hi = std::max(hi, values[i]);
  }
  if (!std::isnan(o.vmin)) lo = o.vmin;
  if (!std::isnan(o.vmax)) hi = o.vmax;
  std::vector<double> t(count);
  if (o.log_scale) {
    if (!(o.log_floor > 0 && o.log_floor < 1))
      throw InputError("colorize: log_floor must be in (0, 1)");
    if (!(hi > 0)) throw InputError("colorize: log scale needs a positive maximum");
    const double floor_value = hi * o.log_floor;
    const double lhi = std::log10(hi);
    const double llo = std::isnan(o.vmin) ? std::log10(floor_value)
                                          : std::log10(std::max(o.vmin, floor_value));
    const double span = lhi - llo;
    for (size_t i = 0; i < count; ++i) {
      if (std::isnan(values[i])) { t[i] = NAN; continue; }
      const double lv = std::log10(std::max(values[i], floor_value));
      t[i] = span > 0 ? (lv - llo) / span : 0.0;
    }
  } else {
    const double span = hi - lo;
    for (size_t i = 0; i < count; ++i) {
      if (std::isnan(values[i])) { t[i] = NAN; continue; }
      t[i] = span > 0 ? (values[i] - lo) / span : 0.0;  // a constant image maps to 0
    }
  }
  for (double& v : t)
    if (!std::isnan(v)) v = std::clamp(v, 0.0, 1.0);
  return t;
}

// libpng writes through this callback into a std::string.
void append_to_string(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), length);
}
void no_flush(png_structp) {}

}  // namespace

Rgb colormap_color(Colormap map, double t) {
  if (std::isnan(t)) return {};
  t = std::clamp(t, 0.0, 1.0);
  if (map == Colormap::gray) {
    const std::uint8_t g = to_byte(255.0 * t);
    return {g, g, g};
  }
  const auto& table = (map == Colormap::viridis) ? kViridis : kMagma;
  const double pos = t * 9.0;
  const int i = std::min(int(pos), 8);
  const double f = pos - i;
  auto mix = [&](int c) { return to_byte(table[i][c] + f * (table[i + 1][c] - table[i][c])); };
  return {mix(0), mix(1), mix(2)};
}

Image8 colorize(const double* values, int width, int height, const ColorizeOptions& options) {
  const auto t = normalise(values, width, height, options);
  Image8 img(width, height, 3);
  for (int iy = 0; iy < height; ++iy) {
    const int row = options.y_up ? height - 1 - iy : iy;
    for (int ix = 0; ix < width; ++ix) {
      const Rgb c = colormap_color(options.colormap, t[size_t(iy) * width + ix]);
      std::uint8_t* p = img.at(ix, row);
      p[0] = c.r; p[1] = c.g; p[2] = c.b;
    }
  }
  return img;
}

Image8 to_gray(const double* values, int width, int height, const ColorizeOptions& options) {
  const auto t = normalise(values, width, height, options);
  Image8 img(width, height, 1);
  for (int iy = 0; iy < height; ++iy) {
    const int row = options.y_up ? height - 1 - iy : iy;
    for (int ix = 0; ix < width; ++ix) {
      const double v = t[size_t(iy) * width + ix];
      *img.at(ix, row) = std::isnan(v) ? 0 : to_byte(255.0 * v);
    }
  }
  return img;
}

Image8 upscale_nearest(const Image8& image, int factor) {
  if (factor < 1) throw InputError("upscale_nearest: factor must be >= 1");
  Image8 out(image.width * factor, image.height * factor, image.channels);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      std::copy_n(image.at(x / factor, y / factor), image.channels, out.at(x, y));
  return out;
}

void draw_circle(Image8& image, double cx, double cy, double radius, Rgb color,
                 double thickness) {
  if (!(radius >= 0) || !(thickness > 0))
    throw InputError("draw_circle: radius must be >= 0 and thickness > 0");
  const double half = 0.5 * thickness;
  // Only the bounding box of the ring can be touched.
  const int x0 = std::max(0, int(std::floor(cx - radius - half)));
  const int x1 = std::min(image.width - 1, int(std::ceil(cx + radius + half)));
  const int y0 = std::max(0, int(std::floor(cy - radius - half)));
  const int y1 = std::min(image.height - 1, int(std::ceil(cy + radius + half)));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const double d = std::hypot(x - cx, y - cy);
      if (std::abs(d - radius) > half) continue;
      std::uint8_t* p = image.at(x, y);
      if (image.channels == 1) {
        p[0] = color.r;
      } else {
        p[0] = color.r; p[1] = color.g; p[2] = color.b;
      }
    }
  }
}

std::string encode_png(const Image8& image) {
  if (image.width <= 0 || image.height <= 0 || (image.channels != 1 && image.channels != 3) ||
      image.pixels.size() != size_t(image.width) * image.height * image.channels)
    throw InputError("encode_png: inconsistent image");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) throw Error("encode_png: png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw Error("encode_png: png_create_info_struct failed");
  }
  std::string out;
  std::vector<png_bytep> rows(size_t(image.height));
  // libpng reports errors by longjmp; nothing with a destructor is created after this point.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw Error("encode_png: libpng error");
  }
  png_set_write_fn(png, &out, append_to_string, no_flush);
  png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8,
               image.channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  const size_t stride = size_t(image.width) * image.channels;
  for (int y = 0; y < image.height; ++y)
    rows[size_t(y)] = const_cast<png_bytep>(image.pixels.data() + size_t(y) * stride);
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

void write_png(const std::string& path, const Image8& image) {
  write_file_atomically(path, encode_png(image));
}

}  // namespace sapps
