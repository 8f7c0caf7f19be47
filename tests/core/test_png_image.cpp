#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/png_image.hpp"

namespace sapps {
namespace {

// Reads a PNG file back with libpng's simplified API, in its own format (gray or RGB).
struct Decoded {
  int width = 0, height = 0, channels = 0;
  std::vector<unsigned char> pixels;
};
Decoded read_png(const std::string& path) {
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, path.c_str())) ADD_FAILURE() << img.message;
  Decoded d;
  d.width = int(img.width);
  d.height = int(img.height);
  d.channels = (img.format & PNG_FORMAT_FLAG_COLOR) ? 3 : 1;
  img.format = d.channels == 3 ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  d.pixels.resize(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, d.pixels.data(), 0, nullptr)) ADD_FAILURE() << img.message;
  png_image_free(&img);
  return d;
}

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "sapps_png_" + std::to_string(::getpid()) + "_" + name;
}

TEST(PngImage, GrayRoundTrip) {
  Image8 img(7, 5, 1);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) *img.at(x, y) = std::uint8_t(10 * y + x);
  const std::string path = temp_path("gray.png");
  write_png(path, img);
  const auto d = read_png(path);
  EXPECT_EQ(d.width, 7);
  EXPECT_EQ(d.height, 5);
  EXPECT_EQ(d.channels, 1);
  EXPECT_EQ(d.pixels, img.pixels);
  std::remove(path.c_str());
}

TEST(PngImage, RgbRoundTripAndPngSignature) {
  Image8 img(3, 2, 3);
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = std::uint8_t(37 * i + 5);
  const std::string bytes = encode_png(img);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  const std::string path = temp_path("rgb.png");
  write_png(path, img);
  const auto d = read_png(path);
  EXPECT_EQ(d.width, 3);
  EXPECT_EQ(d.height, 2);
  EXPECT_EQ(d.channels, 3);
  EXPECT_EQ(d.pixels, img.pixels);
  std::remove(path.c_str());
  EXPECT_THROW(write_png("/nonexistent-dir/x.png", img), FileError);
}

TEST(PngImage, ColormapEndpointsAndInterpolation) {
  const Rgb v0 = colormap_color(Colormap::viridis, 0.0), v1 = colormap_color(Colormap::viridis, 1.0);
  EXPECT_EQ(v0.r, 0x44); EXPECT_EQ(v0.g, 0x01); EXPECT_EQ(v0.b, 0x54);
  EXPECT_EQ(v1.r, 0xfd); EXPECT_EQ(v1.g, 0xe7); EXPECT_EQ(v1.b, 0x25);
  const Rgb m1 = colormap_color(Colormap::magma, 1.0);
  EXPECT_EQ(m1.r, 0xfc); EXPECT_EQ(m1.b, 0xbf);
  // Halfway between the first two viridis entries (t = 1/18): ((0x44+0x48)/2, ...) = (70, 21, 102).
  const Rgb h = colormap_color(Colormap::viridis, 0.5 / 9);
  EXPECT_EQ(h.r, 70); EXPECT_EQ(h.g, 21); EXPECT_EQ(h.b, 102);
  EXPECT_EQ(colormap_color(Colormap::gray, 0.5).g, 128);
  EXPECT_EQ(colormap_color(Colormap::gray, 7.0).g, 255);  // clipped
}

TEST(PngImage, ColorizeOrientationAndLogScale) {
  // 2x2 field, index iy*2 + ix. With y_up the row iy = 0 is the bottom row of the picture.
  const std::vector<double> f{0.0, 1.0, 2.0, 3.0};
  ColorizeOptions o;
  o.colormap = Colormap::gray;
  const Image8 g = to_gray(f.data(), 2, 2, o);
  EXPECT_EQ(*g.at(0, 1), 0);    // field (0,0) -> bottom-left
  EXPECT_EQ(*g.at(1, 1), 85);   // 1/3
  EXPECT_EQ(*g.at(0, 0), 170);  // 2/3, top-left
  EXPECT_EQ(*g.at(1, 0), 255);
  o.y_up = false;
  EXPECT_EQ(*to_gray(f.data(), 2, 2, o).at(0, 0), 0);
  // Log scale, floor 1e-2 of the max: 1e-4 (below the floor) -> 0, 1e-1 -> 1/2, 1 -> 1.
  const std::vector<double> l{1e-4, 1e-1, 1.0, 1e-2};
  ColorizeOptions lo;
  lo.log_scale = true;
  lo.log_floor = 1e-2;
  lo.y_up = false;
  const Image8 lg = to_gray(l.data(), 2, 2, lo);
  EXPECT_EQ(*lg.at(0, 0), 0);
  EXPECT_EQ(*lg.at(1, 0), 128);
  EXPECT_EQ(*lg.at(0, 1), 255);
  EXPECT_EQ(*lg.at(1, 1), 0);
  const Image8 rgb = colorize(l.data(), 2, 2, lo);
  EXPECT_EQ(rgb.channels, 3);
  EXPECT_EQ(rgb.at(0, 1)[0], 0xfd);  // max -> top of viridis
}

TEST(PngImage, UpscaleFiveToTwoHundredAndCircle) {
  std::vector<double> det(25, 0.0);
  det[12] = 1.0;  // bright centre sample
  ColorizeOptions o;
  o.colormap = Colormap::magma;
  const Image8 small = colorize(det.data(), 5, 5, o);
  const Image8 big = upscale_nearest(small, 40);
  EXPECT_EQ(big.width, 200);
  EXPECT_EQ(big.height, 200);
  for (int y : {80, 100, 119})
    for (int x : {80, 100, 119}) EXPECT_EQ(big.at(x, y)[0], small.at(2, 2)[0]);
  EXPECT_EQ(big.at(79, 100)[0], small.at(1, 2)[0]);
  // Circle of radius 30 px about the picture centre (99.5, 99.5), 1 px thick.
  Image8 c = big;
  draw_circle(c, 99.5, 99.5, 30.0, Rgb{0, 255, 0});
  // (129, 99): distance 29.504 -> on the ring; the centre and (140, 99) are untouched.
  EXPECT_EQ(c.at(129, 99)[1], 255);
  EXPECT_EQ(c.at(70, 100)[1], 255);  // mirror of (129, 99): distance 29.504
  EXPECT_EQ(c.at(69, 100)[1], big.at(69, 100)[1]);  // distance 30.504: just off the ring
  EXPECT_EQ(c.at(99, 129)[1], 255);
  EXPECT_EQ(c.at(100, 100)[1], big.at(100, 100)[1]);
  EXPECT_EQ(c.at(140, 99)[1], big.at(140, 99)[1]);
  // Every ring pixel has its centre within 0.5 px of the radius; a closed ring of radius 30
  // has about 2π·30 pixels.
  int ring = 0;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x)
      if (c.at(x, y)[1] == 255 && c.at(x, y)[0] == 0) {
        ++ring;
        EXPECT_LE(std::abs(std::hypot(x - 99.5, y - 99.5) - 30.0), 0.5 + 1e-12);
      }
  EXPECT_GT(ring, 150);  // about 2π·30 ≈ 188 pixels
  // Partly outside the picture: clipped, no crash.
  draw_circle(c, 0, 0, 50, Rgb{255, 0, 0});
  const std::string path = temp_path("detector.png");
  write_png(path, c);
  const auto d = read_png(path);
  EXPECT_EQ(d.width, 200);
  EXPECT_EQ(d.pixels, c.pixels);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace sapps
