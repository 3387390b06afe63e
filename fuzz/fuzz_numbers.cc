// libFuzzer target: the number module (common/numbers.h), the one reader and writer of numbers in text.
// The first input byte picks what is tested, the rest is the text (or, for mode 0, the bits of a double):
//   0  FormatDouble(bits) reads back bit for bit (ParseDouble with NonFinite::kAllow; NaN stays NaN);
//   1  ParseDouble(text): an accepted text is finite and its FormatDouble reads back to the same bits;
//   2  ParseDouble(text, kAllow): the same, non-finite values included;
//   3  ParseInteger<int>(text) within [-1000, 1000]: in range, and std::to_string reads back equal;
//   4  ParseInteger<long long> and <std::uint64_t> over their full ranges: the same;
//   5  QuoteValue(text): one line, bounded length.
// Bad text must be std::invalid_argument; nothing else may escape.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include "fuzz_util.h"
#include "moeps/common/numbers.h"

namespace {

std::uint64_t Bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

void CheckDoubleRoundTrip(double x) {
  const std::string s = moeps::FormatDouble(x);
  std::string appended = "x";
  moeps::AppendDouble(appended, x);
  FUZZ_CHECK(appended == "x" + s, "AppendDouble differs from FormatDouble: " + s);
  double back = 0;
  try {
    back = moeps::ParseDouble("value", s, moeps::NonFinite::kAllow);
  } catch (const std::invalid_argument& e) {
    FUZZ_CHECK(false, "FormatDouble's '" + s + "' does not read back: " + e.what());
  }
  if (std::isnan(x)) FUZZ_CHECK(std::isnan(back), s);
  else FUZZ_CHECK(Bits(back) == Bits(x), "round trip changed the bits: " + s);
}

template <typename T>
void CheckInteger(const std::string& text, T lo, T hi) {
  T v{};
  if (!moeps_fuzz::Accepts([&] { v = moeps::ParseInteger<T>("value", text, lo, hi); })) return;
  FUZZ_CHECK(v >= lo && v <= hi, "out of range: " + text);
  const T back = moeps::ParseInteger<T>("value", std::to_string(v), lo, hi);
  FUZZ_CHECK(back == v, "integer round trip: " + text);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int mode = data[0] % 6;
  const std::string text = moeps_fuzz::AsText(data + 1, size - 1);
  switch (mode) {
    case 0: {
      if (text.size() < sizeof(double)) return 0;
      double x;
      std::memcpy(&x, text.data(), sizeof x);
      CheckDoubleRoundTrip(x);
      break;
    }
    case 1:
    case 2: {
      const auto nf = mode == 1 ? moeps::NonFinite::kReject : moeps::NonFinite::kAllow;
      double x = 0;
      if (!moeps_fuzz::Accepts([&] { x = moeps::ParseDouble("value", text, nf); })) return 0;
      if (mode == 1) FUZZ_CHECK(std::isfinite(x), "kReject accepted a non-finite value: " + text);
      CheckDoubleRoundTrip(x);
      break;
    }
    case 3: CheckInteger<int>(text, -1000, 1000); break;
    case 4:
      CheckInteger<long long>(text, std::numeric_limits<long long>::lowest(), std::numeric_limits<long long>::max());
      CheckInteger<std::uint64_t>(text, 0, std::numeric_limits<std::uint64_t>::max());
      break;
    default: {
      const std::string q = moeps::QuoteValue(text);
      FUZZ_CHECK(q.find('\n') == std::string::npos && q.find('\r') == std::string::npos,
                 "QuoteValue kept a line break");
      FUZZ_CHECK(q.size() <= 4 * moeps::kMaxQuoted + 64, "QuoteValue too long: " + std::to_string(q.size()));
      break;
    }
  }
  return 0;
}
