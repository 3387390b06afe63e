#include "moeps/common/numbers.h"

#include <cmath>
#include <cstdio>

namespace moeps {

std::string QuoteValue(std::string_view text) {
  std::string out = "'";
  const std::size_t shown = text.size() > kMaxQuoted ? kMaxQuoted : text.size();
  for (std::size_t i = 0; i < shown; ++i) {
    const unsigned char ch = static_cast<unsigned char>(text[i]);
    if (ch < 0x20 || ch == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", ch);
      out += buf;
    } else {
      out += static_cast<char>(ch);
    }
  }
  if (shown < text.size()) out += "... (" + std::to_string(text.size()) + " characters)";
  out += "'";
  return out;
}

void ThrowBadNumber(std::string_view field, std::string_view text, std::string_view rule) {
  throw std::invalid_argument(std::string(field) + " = " + QuoteValue(text) + ": " + std::string(rule));
}

void AppendDouble(std::string& out, double x) {
  if (std::isnan(x)) {
    out += "nan";  // never "-nan": the sign of a NaN carries no meaning here
    return;
  }
  if (std::isinf(x)) {
    out += x > 0 ? "inf" : "-inf";
    return;
  }
  // printf's "%.15g", else "%.16g", else "%.17g": the first that reads back exactly. %g drops trailing zeros,
  // so this is the fewest significant digits for every normal number (0.1, not 0.10000000000000001), laid
  // out as people write numbers ("0.0001", "350", "1e-05"). Subnormals, which carry fewer digits, get up
  // to 15.
  char buf[40];
  std::to_chars_result r{};
  for (int digits = 15; digits <= 17; ++digits) {
    r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, digits);
    double back = 0;
    std::from_chars(buf, r.ptr, back);
    if (back == x) break;
  }
  out.append(buf, r.ptr);
}

void AppendDouble17(std::string& out, double x) {
  if (!std::isfinite(x)) {
    AppendDouble(out, x);
    return;
  }
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 17);
  out.append(buf, r.ptr);
}

std::string FormatDouble(double x) {
  std::string s;
  AppendDouble(s, x);
  return s;
}

bool TryParseDouble(std::string_view text, double* out, NonFinite non_finite, const char** rule) {
  if (text == "nan" || text == "inf" || text == "-inf") {
    if (non_finite == NonFinite::kReject) {
      *rule = "must be a finite number";
      return false;
    }
    if (text == "nan") {
      *out = std::numeric_limits<double>::quiet_NaN();
    } else {
      *out = text == "inf" ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
    }
    return true;
  }
  std::string_view digits = text;
  // One leading '+' as people write it; "+-1" and "++1" stay errors.
  if (digits.size() > 1 && digits[0] == '+' && digits[1] != '+' && digits[1] != '-') digits.remove_prefix(1);
  const char* first = digits.data();
  const char* last = digits.data() + digits.size();
  double value = 0;
  const std::from_chars_result r = std::from_chars(first, last, value, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range && r.ptr == last) {
    *rule = "is outside the range of a double (magnitudes 4.9e-324 to 1.8e308, or 0)";
    return false;
  }
  if (digits.empty() || r.ec != std::errc() || r.ptr != last) {
    *rule = "must be a number";
    return false;
  }
  // from_chars also reads other spellings of the non-finite values ("infinity", "nan(1)", "INF").
  if (!std::isfinite(value)) {
    *rule = non_finite == NonFinite::kReject ? "must be a finite number"
                                             : "must be a number (non-finite values are written nan, inf or -inf)";
    return false;
  }
  *out = value;
  return true;
}

double ParseDouble(std::string_view field, std::string_view text, NonFinite non_finite) {
  double value = 0;
  const char* rule = nullptr;
  if (!TryParseDouble(text, &value, non_finite, &rule)) ThrowBadNumber(field, text, rule);
  return value;
}

}  // namespace moeps
