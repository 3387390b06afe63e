// Tests of render/offscreen.h: the image files decode to what was encoded (PNG through zlib, GIF through an
// LZW decoder written here), and, in a build with the renderer, a headless frame of the beer-pong scene has
// the model's size, shows something, is reproducible and changes when the arm moves.
#define BOOST_TEST_MODULE render
#include <boost/test/unit_test.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "moeps/render/offscreen.h"
#include "moeps_config/config.h"
#include "test_util.h"

using moeps::render::Image;
using moeps_test::MessageHas;

#if !MOEPS_HAVE_RENDER

BOOST_AUTO_TEST_CASE(without_the_renderer_it_says_so) {
  BOOST_TEST(!moeps::render::Available());
  BOOST_CHECK_EXCEPTION(moeps::render::EncodePng(Image{}), std::invalid_argument,
                        MessageHas({"no offscreen renderer"}));
}

#else

#include <zlib.h>

#include "moeps/rollouts/beerpong.h"
#include "moeps/rollouts/table_tennis.h"

namespace {

Image Pattern(int w, int h, int seed) {
  Image im;
  im.width = w;
  im.height = h;
  im.rgb.resize(3 * w * h);
  std::uint32_t s = 12345u + seed;
  for (auto& b : im.rgb) {
    s = s * 1664525u + 1013904223u;
    b = static_cast<std::uint8_t>(s >> 24);
  }
  for (int x = 0; x < w; ++x) im.rgb[3 * x] = 255;  // a line of full red at the top
  return im;
}

std::uint32_t Be32(const std::string& s, std::size_t at) {
  return (std::uint32_t(std::uint8_t(s[at])) << 24) | (std::uint32_t(std::uint8_t(s[at + 1])) << 16) |
         (std::uint32_t(std::uint8_t(s[at + 2])) << 8) | std::uint8_t(s[at + 3]);
}
int Le16(const std::string& s, std::size_t at) { return std::uint8_t(s[at]) | (std::uint8_t(s[at + 1]) << 8); }

// A plain GIF LZW decoder (variable code size, as any viewer does), for the frame at `at` (image descriptor).
std::vector<std::uint8_t> DecodeGifFrame(const std::string& g, std::size_t* at, int* w, int* h) {
  BOOST_REQUIRE(g[*at] == 0x2C);
  *w = Le16(g, *at + 5);
  *h = Le16(g, *at + 7);
  *at += 10;
  const int min_size = std::uint8_t(g[(*at)++]);
  std::string data;
  for (;;) {
    const int n = std::uint8_t(g[(*at)++]);
    if (n == 0) break;
    data.append(g, *at, n);
    *at += n;
  }
  const int clear = 1 << min_size, end = clear + 1;
  std::vector<std::vector<std::uint8_t> > table;
  auto reset = [&] {
    table.assign(clear + 2, {});
    for (int i = 0; i < clear; ++i) table[i] = {static_cast<std::uint8_t>(i)};
  };
  reset();
  int size = min_size + 1, prev = -1;
  std::size_t bit = 0;
  std::vector<std::uint8_t> out;
  for (;;) {
    int code = 0;
    for (int i = 0; i < size; ++i, ++bit) code |= ((std::uint8_t(data[bit / 8]) >> (bit % 8)) & 1) << i;
    if (code == clear) {
      reset();
      size = min_size + 1;
      prev = -1;
      continue;
    }
    if (code == end) break;
    std::vector<std::uint8_t> entry;
    if (code < static_cast<int>(table.size())) {
      entry = table[code];
      if (prev >= 0) {
        std::vector<std::uint8_t> add = table[prev];
        add.push_back(entry[0]);
        table.push_back(add);
      }
    } else {
      BOOST_REQUIRE(prev >= 0);
      entry = table[prev];
      entry.push_back(table[prev][0]);
      table.push_back(entry);
    }
    out.insert(out.end(), entry.begin(), entry.end());
    prev = code;
    if (static_cast<int>(table.size()) == (1 << size) && size < 12) ++size;
  }
  return out;
}

}  // namespace

BOOST_AUTO_TEST_CASE(png_decodes_to_the_image) {
  const Image im = Pattern(37, 11, 1);
  const std::string png = moeps::render::EncodePng(im);
  BOOST_REQUIRE(png.size() > 8 + 25 + 12);
  BOOST_TEST(png.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) == 0);
  BOOST_TEST(png.compare(12, 4, "IHDR") == 0);
  BOOST_TEST(Be32(png, 16) == 37u);
  BOOST_TEST(Be32(png, 20) == 11u);
  const std::size_t idat = 8 + 25;
  BOOST_TEST(png.compare(idat + 4, 4, "IDAT") == 0);
  const std::uint32_t len = Be32(png, idat);
  const std::uint32_t crc = Be32(png, idat + 8 + len);
  BOOST_TEST(crc ==
             static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(png.data() + idat + 4), len + 4)));
  std::vector<std::uint8_t> raw((3 * 37 + 1) * 11);
  uLongf raw_len = raw.size();
  BOOST_REQUIRE(uncompress(raw.data(), &raw_len, reinterpret_cast<const Bytef*>(png.data() + idat + 8), len) == Z_OK);
  BOOST_REQUIRE(raw_len == raw.size());
  int wrong = 0;
  for (int y = 0; y < 11; ++y) {
    wrong += raw[y * (3 * 37 + 1)] != 0;
    for (int i = 0; i < 3 * 37; ++i) wrong += raw[y * (3 * 37 + 1) + 1 + i] != im.rgb[y * 3 * 37 + i];
  }
  BOOST_TEST(wrong == 0);
  BOOST_TEST(png.compare(png.size() - 8, 4, "IEND") == 0);
}

BOOST_AUTO_TEST_CASE(gif_decodes_to_the_palette_image_of_every_frame) {
  // Big enough for the coder to clear its table many times; colours already on the palette come back exactly.
  std::vector<Image> frames = {Pattern(120, 90, 2), Pattern(120, 90, 3)};
  for (Image& f : frames)
    for (std::size_t p = 0; p < f.rgb.size() / 3; ++p) {
      f.rgb[3 * p] = static_cast<std::uint8_t>((f.rgb[3 * p] % 6) * 255 / 5);
      f.rgb[3 * p + 1] = static_cast<std::uint8_t>((f.rgb[3 * p + 1] % 7) * 255 / 6);
      f.rgb[3 * p + 2] = static_cast<std::uint8_t>((p % 3 == 0 ? 0 : f.rgb[3 * p + 2] % 6) * 255 / 5);
    }
  const std::string g = moeps::render::EncodeGif(frames, 7);
  BOOST_TEST(g.compare(0, 6, "GIF89a") == 0);
  BOOST_TEST(Le16(g, 6) == 120);
  BOOST_TEST(Le16(g, 8) == 90);
  BOOST_TEST(std::uint8_t(g.back()) == 0x3B);
  std::size_t at = 13 + 3 * 256 + 19;
  for (const Image& f : frames) {
    BOOST_REQUIRE(std::uint8_t(g[at]) == 0x21);
    BOOST_TEST(Le16(g, at + 4) == 7);  // the delay
    at += 8;
    int w = 0, h = 0;
    const std::vector<std::uint8_t> idx = DecodeGifFrame(g, &at, &w, &h);
    BOOST_REQUIRE(idx.size() == 120u * 90u);
    int wrong = 0;
    for (std::size_t p = 0; p < idx.size(); ++p) {
      const int i = idx[p];
      const std::size_t pal = 13 + 3 * i;
      for (int c = 0; c < 3; ++c) wrong += std::uint8_t(g[pal + c]) != f.rgb[3 * p + c];
    }
    BOOST_TEST(wrong == 0);
  }
  BOOST_TEST(at == g.size() - 1);
}

BOOST_AUTO_TEST_CASE(strip_and_downscale) {
  const Image a = Pattern(4, 2, 4), b = Pattern(3, 4, 5);
  const Image s = moeps::render::Strip({a, b});
  BOOST_TEST(s.width == 7);
  BOOST_TEST(s.height == 4);
  BOOST_TEST(s.rgb[3 * (1 * 7 + 5) + 2] == b.rgb[3 * (1 * 3 + 1) + 2]);
  BOOST_TEST(s.rgb[3 * (3 * 7 + 1)] == 255);  // padding below the shorter image
  const Image d = moeps::render::Downscale2(a);
  BOOST_TEST(d.width == 2);
  BOOST_TEST(d.height == 1);
  // Pixel (1, 0), red: the mean of source pixels (2, 0), (3, 0), (2, 1), (3, 1), rounded.
  const int want = (a.rgb[3 * 2] + a.rgb[3 * 3] + a.rgb[3 * 6] + a.rgb[3 * 7] + 2) / 4;
  BOOST_TEST(d.rgb[3] == want);
  BOOST_CHECK_EXCEPTION(moeps::render::EncodeGif({a, b}, 5), std::invalid_argument, MessageHas({"frames[1]", "4 x 2"}));
}

BOOST_AUTO_TEST_CASE(a_headless_frame_of_the_beerpong_scene) {
  BOOST_TEST(moeps::render::Available());
  const moeps::Beerpong task;
  moeps::render::Offscreen view(task.model());
  const Eigen::Vector2d c(0.0, -1.7);
  const Eigen::Vector3d ball(0.0, -0.849176, 0.784391);
  const Eigen::VectorXd start = task.StateQpos(moeps::Beerpong::StartPosture(), ball);
  const Image a = view.Render(start, {moeps::Beerpong::CupPosition(c)}, "side");
  BOOST_TEST(a.width == 640);
  BOOST_TEST(a.height == 480);
  double mean = 0, var = 0;
  for (std::uint8_t v : a.rgb) mean += v;
  mean /= a.rgb.size();
  for (std::uint8_t v : a.rgb) var += (v - mean) * (v - mean);
  BOOST_TEST(var / a.rgb.size() > 100.0);  // not a blank picture
  const Image again = view.Render(start, {moeps::Beerpong::CupPosition(c)}, "side");
  BOOST_TEST((again.rgb == a.rgb));
  Eigen::Matrix<double, 7, 1> up = moeps::Beerpong::StartPosture();
  up[1] = 0.0;  // shoulder pitch: the arm straight up
  const Image moved = view.Render(task.StateQpos(up, ball), {moeps::Beerpong::CupPosition(c)}, "side");
  std::size_t changed = 0;
  for (std::size_t i = 0; i < a.rgb.size(); ++i) changed += a.rgb[i] != moved.rgb[i];
  BOOST_TEST(changed > a.rgb.size() / 100);
  BOOST_CHECK_EXCEPTION(view.Render(start, {}, "nope"), std::invalid_argument, MessageHas({"camera", "nope"}));
}

// The table-tennis scene (no mocap body) with a marker on the table: the marker changes the picture where it
// is drawn, the ball goes where StateQpos puts it; an invalid marker is refused naming its field.
BOOST_AUTO_TEST_CASE(a_marker_in_the_table_tennis_scene) {
  const moeps::TableTennis task;
  moeps::render::Offscreen view(task.model());
  const Eigen::VectorXd start = task.StateQpos(moeps::TableTennis::StartPosture(), Eigen::Vector3d(-0.7, 0.0, 1.76));
  const Image plain = view.Render(start, {}, "side");
  moeps::render::Marker disk;
  disk.position = Eigen::Vector3d(-0.5, 0.0, 0.771);
  disk.radius = 0.2;
  const Image marked = view.Render(start, {}, "side", {disk});
  std::size_t changed = 0;
  for (std::size_t i = 0; i < plain.rgb.size(); ++i) changed += plain.rgb[i] != marked.rgb[i];
  BOOST_TEST(changed > plain.rgb.size() / 500);
  BOOST_TEST(changed < plain.rgb.size() / 4);  // a disk on the table, not the whole picture
  const Image again = view.Render(start, {}, "side");
  BOOST_TEST((again.rgb == plain.rgb));  // markers do not stay in the scene
  const Image moved =
      view.Render(task.StateQpos(moeps::TableTennis::StartPosture(), Eigen::Vector3d(-0.2, 0.0, 1.2)), {}, "side");
  BOOST_TEST((moved.rgb != plain.rgb));
  moeps::render::Marker bad = disk;
  bad.radius = -1.0;
  BOOST_CHECK_EXCEPTION(view.Render(start, {}, "side", {disk, bad}), std::invalid_argument,
                        MessageHas({"markers[1].radius", "-1"}));
}

#endif  // MOEPS_HAVE_RENDER
