// Image files for render/offscreen.h: PNG through zlib, animated GIF through our own LZW coder.
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "moeps/common/check.h"
#include "moeps/render/offscreen.h"

namespace moeps::render {

namespace {

void RequireImage(const Image& image, const std::string& field) {
  MOEPS_REQUIRE(image.width > 0 && image.height > 0 &&
                    image.rgb.size() == 3 * static_cast<std::size_t>(image.width) * image.height,
                field, std::to_string(image.width) + " x " + std::to_string(image.height),
                "must be a non-empty image with 3 bytes per pixel");
}

void PutBigEndian32(std::string* out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out->push_back(static_cast<char>((v >> s) & 0xff));
}

void PngChunk(std::string* out, const char* type, const std::string& body) {
  PutBigEndian32(out, static_cast<std::uint32_t>(body.size()));
  const std::string typed = std::string(type, 4) + body;
  out->append(typed);
  PutBigEndian32(out, static_cast<std::uint32_t>(
                          crc32(0L, reinterpret_cast<const Bytef*>(typed.data()), static_cast<uInt>(typed.size()))));
}

// The GIF palette: 6 levels of red, 7 of green, 6 of blue (252 colours; the last 4 entries unused, black).
std::uint8_t PaletteIndex(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  const int ri = (r * 5 + 127) / 255, gi = (g * 6 + 127) / 255, bi = (b * 5 + 127) / 255;
  return static_cast<std::uint8_t>(ri * 42 + gi * 6 + bi);
}

// Codes of LZW_bits bits, least significant bit first, into 255-byte sub-blocks.
class BitWriter {
 public:
  explicit BitWriter(std::string* out) : out_(out) {}
  void Put(int code, int bits) {
    acc_ |= static_cast<std::uint32_t>(code) << nbits_;
    nbits_ += bits;
    while (nbits_ >= 8) {
      Byte(static_cast<std::uint8_t>(acc_ & 0xff));
      acc_ >>= 8;
      nbits_ -= 8;
    }
  }
  void Finish() {
    if (nbits_ > 0) Byte(static_cast<std::uint8_t>(acc_ & 0xff));
    Flush();
    out_->push_back('\0');  // block terminator
  }

 private:
  void Byte(std::uint8_t b) {
    block_.push_back(static_cast<char>(b));
    if (block_.size() == 255) Flush();
  }
  void Flush() {
    if (block_.empty()) return;
    out_->push_back(static_cast<char>(block_.size()));
    out_->append(block_);
    block_.clear();
  }
  std::string* out_;
  std::string block_;
  std::uint32_t acc_ = 0;
  int nbits_ = 0;
};

// LZW with 8-bit symbols and 9-bit codes throughout: the table is cleared before it would need 10-bit codes
// (a little less compression, and no code-size switch for encoder and decoder to agree on).
void LzwEncode(const std::vector<std::uint8_t>& symbols, std::string* out) {
  constexpr int kClear = 256, kEnd = 257, kBits = 9, kLastCode = 509;
  out->push_back(8);  // minimum code size
  BitWriter w(out);
  std::unordered_map<std::uint32_t, int> table;
  table.reserve(512);
  int next = kEnd + 1;
  w.Put(kClear, kBits);
  int prefix = symbols.empty() ? -1 : symbols[0];
  for (std::size_t i = 1; i < symbols.size(); ++i) {
    const std::uint32_t key = static_cast<std::uint32_t>(prefix) << 8 | symbols[i];
    const auto it = table.find(key);
    if (it != table.end()) {
      prefix = it->second;
      continue;
    }
    w.Put(prefix, kBits);
    if (next <= kLastCode) {
      table.emplace(key, next++);
    } else {
      w.Put(kClear, kBits);
      table.clear();
      next = kEnd + 1;
    }
    prefix = symbols[i];
  }
  if (prefix >= 0) w.Put(prefix, kBits);
  w.Put(kEnd, kBits);
  w.Finish();
}

void PutLittleEndian16(std::string* out, int v) {
  out->push_back(static_cast<char>(v & 0xff));
  out->push_back(static_cast<char>((v >> 8) & 0xff));
}

}  // namespace

Image Downscale2(const Image& image) {
  RequireImage(image, "image");
  Image out;
  out.width = std::max(1, image.width / 2);
  out.height = std::max(1, image.height / 2);
  out.rgb.resize(3 * static_cast<std::size_t>(out.width) * out.height);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int c = 0; c < 3; ++c) {
        int sum = 0, n = 0;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const int sx = 2 * x + dx, sy = 2 * y + dy;
            if (sx < image.width && sy < image.height) {
              sum += image.rgb[3 * (static_cast<std::size_t>(sy) * image.width + sx) + c];
              ++n;
            }
          }
        out.rgb[3 * (static_cast<std::size_t>(y) * out.width + x) + c] = static_cast<std::uint8_t>((sum + n / 2) / n);
      }
  return out;
}

Image Strip(const std::vector<Image>& images) {
  MOEPS_REQUIRE(!images.empty(), "images", "(none)", "must hold at least one image");
  Image out;
  for (std::size_t i = 0; i < images.size(); ++i) {
    RequireImage(images[i], "images[" + std::to_string(i) + "]");
    out.width += images[i].width;
    out.height = std::max(out.height, images[i].height);
  }
  out.rgb.assign(3 * static_cast<std::size_t>(out.width) * out.height, 255);
  int x0 = 0;
  for (const Image& im : images) {
    for (int y = 0; y < im.height; ++y)
      std::copy(im.rgb.begin() + 3 * static_cast<std::size_t>(y) * im.width,
                im.rgb.begin() + 3 * static_cast<std::size_t>(y + 1) * im.width,
                out.rgb.begin() + 3 * (static_cast<std::size_t>(y) * out.width + x0));
    x0 += im.width;
  }
  return out;
}

std::string EncodePng(const Image& image) {
  RequireImage(image, "image");
  const std::size_t row = 3 * static_cast<std::size_t>(image.width);
  std::string raw;
  raw.reserve((row + 1) * image.height);
  for (int y = 0; y < image.height; ++y) {
    raw.push_back('\0');  // filter type 0 (none)
    raw.append(reinterpret_cast<const char*>(image.rgb.data()) + y * row, row);
  }
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(&packed[0]), &size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw std::runtime_error("EncodePng: zlib compression failed");
  packed.resize(size);
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  PutBigEndian32(&header, static_cast<std::uint32_t>(image.width));
  PutBigEndian32(&header, static_cast<std::uint32_t>(image.height));
  header += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bits, RGB, deflate, no filter set, no interlace
  PngChunk(&out, "IHDR", header);
  PngChunk(&out, "IDAT", packed);
  PngChunk(&out, "IEND", "");
  return out;
}

std::string EncodeGif(const std::vector<Image>& frames, int delay_centiseconds) {
  MOEPS_REQUIRE(!frames.empty(), "frames", "(none)", "must hold at least one frame");
  MOEPS_REQUIRE(delay_centiseconds >= 0 && delay_centiseconds <= 65535, "delay_centiseconds", delay_centiseconds,
                "must be in [0, 65535]");
  const int w = frames[0].width, h = frames[0].height;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    RequireImage(frames[i], "frames[" + std::to_string(i) + "]");
    MOEPS_REQUIRE(frames[i].width == w && frames[i].height == h, "frames[" + std::to_string(i) + "]",
                  std::to_string(frames[i].width) + " x " + std::to_string(frames[i].height),
                  "must be the first frame's size " + std::to_string(w) + " x " + std::to_string(h));
  }
  MOEPS_REQUIRE(w <= 65535 && h <= 65535, "frame size", std::to_string(w) + " x " + std::to_string(h),
                "must be at most 65535 x 65535");
  std::string out = "GIF89a";
  PutLittleEndian16(&out, w);
  PutLittleEndian16(&out, h);
  out.push_back(static_cast<char>(0xF7));  // global colour table of 256 entries, 8 bits per primary
  out.push_back('\0');                     // background colour
  out.push_back('\0');                     // pixel aspect ratio
  for (int i = 0; i < 256; ++i) {
    const int ri = i / 42, gi = (i / 6) % 7, bi = i % 6;
    const bool used = i < 252;
    out.push_back(static_cast<char>(used ? ri * 255 / 5 : 0));
    out.push_back(static_cast<char>(used ? gi * 255 / 6 : 0));
    out.push_back(static_cast<char>(used ? bi * 255 / 5 : 0));
  }
  out += std::string("\x21\xFF\x0BNETSCAPE2.0\x03\x01\x00\x00\x00", 19);  // loop forever
  std::vector<std::uint8_t> symbols(static_cast<std::size_t>(w) * h);
  for (const Image& f : frames) {
    out += std::string("\x21\xF9\x04\x00", 4);  // graphic control: no disposal, no transparency
    PutLittleEndian16(&out, delay_centiseconds);
    out += std::string("\x00\x00", 2);
    out.push_back(0x2C);  // image descriptor at (0, 0), full size, no local colour table
    PutLittleEndian16(&out, 0);
    PutLittleEndian16(&out, 0);
    PutLittleEndian16(&out, w);
    PutLittleEndian16(&out, h);
    out.push_back('\0');
    for (std::size_t p = 0; p < symbols.size(); ++p)
      symbols[p] = PaletteIndex(f.rgb[3 * p], f.rgb[3 * p + 1], f.rgb[3 * p + 2]);
    LzwEncode(symbols, &out);
  }
  out.push_back(0x3B);
  return out;
}

}  // namespace moeps::render
