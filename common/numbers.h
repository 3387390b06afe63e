// Numbers in text: the one place where moeps turns doubles and integers into text and back (config files,
// model files, checkpoints, the command line). Built on std::to_chars / std::from_chars, so it ignores the
// locale and every double the library writes reads back bit for bit.
//
// Writing (FormatDouble): the fewest significant digits that read back as exactly the same double, laid out
// as printf's %g does ("0.1", "0.0001", "350", "1e-05", "1.7976931348623157e+308"; subnormals with up to 15
// digits, "4.94065645841247e-324"); -0 is written "-0" and keeps its sign. Non-finite values are written "nan",
// "inf" and "-inf" (never "-nan" or "1.#INF"); the model and config readers reject them, ParseDouble accepts
// them only when asked to (NonFinite::kAllow).
//
// Reading: the whole text must be the number - no leading or trailing spaces (callers trim), no hex ("0x10"),
// no trailing garbage ("1.5x"). A single leading '+' is accepted ("+3"), as people write it. A double whose
// magnitude is beyond the double range, or a non-zero literal that rounds to zero ("1e-400"), is an error;
// subnormal numbers (down to 4.9e-324) are exact and accepted. Integers are parsed in base 10 against an
// explicit range [lo, hi] - nothing wraps: "4294967297" for an int is an error, never 1.
//
// Every error is std::invalid_argument "field = 'value': rule"; values longer than kMaxQuoted characters are
// cut: "field = 'first 60 characters... (N characters)': rule" (the form the command line uses too).
#pragma once

#include <charconv>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>

namespace moeps {

// How many characters of a bad value an error message quotes.
inline constexpr std::size_t kMaxQuoted = 60;

// 'text' quoted for an error message: at most kMaxQuoted characters, then "... (N characters)'"; control
// characters are shown as \xNN so the message stays on one line.
std::string QuoteValue(std::string_view text);

// "field = 'value': rule" as std::invalid_argument, the value quoted by QuoteValue.
[[noreturn]] void ThrowBadNumber(std::string_view field, std::string_view text, std::string_view rule);

// The shortest round-trip decimal of x (see the header comment for ±0 and the non-finite spellings).
std::string FormatDouble(double x);
// Appends FormatDouble(x) to out without a temporary string.
void AppendDouble(std::string& out, double x);
// Appends x with exactly 17 significant digits, byte for byte what printf's "%.17g" writes (also exact on
// reading back); model files and checkpoints keep this form so that files written by earlier versions and
// the recorded runs stay byte-identical. Non-finite values as in AppendDouble.
void AppendDouble17(std::string& out, double x);

enum class NonFinite { kReject, kAllow };

// The non-throwing core of ParseDouble: true and *out on success; false and *rule (why it is not a number)
// otherwise. For readers that build their own field names (for example "expert_cholesky(2, 1)") only on error.
bool TryParseDouble(std::string_view text, double* out, NonFinite non_finite, const char** rule);

// Parses the whole of 'text' as a double. kReject (the default): "nan" / "inf" are errors ("must be finite");
// kAllow: exactly the spellings FormatDouble writes ("nan", "inf", "-inf") are accepted.
double ParseDouble(std::string_view field, std::string_view text, NonFinite non_finite = NonFinite::kReject);

// Parses the whole of 'text' as a base-10 integer of type T in [lo, hi]; otherwise the error
// "field = 'text': must be an integer in [lo, hi]".
template <typename T>
T ParseInteger(std::string_view field, std::string_view text, T lo = std::numeric_limits<T>::lowest(),
               T hi = std::numeric_limits<T>::max()) {
  static_assert(std::is_integral_v<T> && !std::is_same_v<T, bool>, "ParseInteger needs an integer type");
  const auto rule = [&] { return "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"; };
  std::string_view digits = text;
  // One leading '+' as people write it; "+-1" and "++1" stay errors (from_chars sees the second sign).
  if (digits.size() > 1 && digits[0] == '+' && digits[1] != '+' && digits[1] != '-') digits.remove_prefix(1);
  T value{};
  const char* first = digits.data();
  const char* last = digits.data() + digits.size();
  const std::from_chars_result r = std::from_chars(first, last, value, 10);
  if (digits.empty() || r.ec != std::errc() || r.ptr != last || value < lo || value > hi)
    ThrowBadNumber(field, text, rule());
  return value;
}

}  // namespace moeps
