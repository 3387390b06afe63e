// Tests of the number module (common/numbers.h): exact round trip of random bit patterns (subnormals,
// ±0, the extremes), the spellings of non-finite values, range-checked integers (no silent wrap), and the
// rejection of garbage, hex, spaces and overflow with messages that name the field and quote the value
// (cut after 60 characters).
#define BOOST_TEST_MODULE numbers
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "moeps/common/numbers.h"
#include "test_util.h"

using moeps::FormatDouble;
using moeps::NonFinite;
using moeps::ParseDouble;
using moeps::ParseInteger;
using moeps_test::MessageHas;

namespace {

std::uint64_t Bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

double FromBits(std::uint64_t b) {
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

}  // namespace

BOOST_AUTO_TEST_CASE(random_bit_patterns_round_trip_exactly) {
  std::mt19937_64 rng(7);
  int finite = 0, subnormal = 0;
  for (int i = 0; i < 200000; ++i) {
    std::uint64_t b = rng();
    if (i % 4 == 1) b &= 0x800fffffffffffffULL;  // exponent 0: subnormal (or ±0)
    const double x = FromBits(b);
    if (!std::isfinite(x)) continue;
    ++finite;
    if (std::fpclassify(x) == FP_SUBNORMAL) ++subnormal;
    const std::string s = FormatDouble(x);
    const double y = ParseDouble("x", s);
    if (Bits(y) != Bits(x)) BOOST_FAIL("'" + s + "' did not read back exactly");
  }
  BOOST_TEST(finite > 190000);
  BOOST_TEST(subnormal > 40000);
}

BOOST_AUTO_TEST_CASE(seventeen_digit_form_matches_printf_and_round_trips) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 100000; ++i) {
    std::uint64_t b = rng();
    if (i % 4 == 1) b &= 0x800fffffffffffffULL;
    const double x = FromBits(b);
    if (!std::isfinite(x)) continue;
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    std::string s;
    moeps::AppendDouble17(s, x);
    if (s != buf) BOOST_FAIL("AppendDouble17 wrote '" + s + "', printf '" + buf + "'");
    if (Bits(ParseDouble("x", s)) != Bits(x)) BOOST_FAIL("'" + s + "' did not read back exactly");
  }
  std::string s;
  moeps::AppendDouble17(s, -std::numeric_limits<double>::infinity());
  BOOST_TEST(s == "-inf");
}

// The config writer's earlier rule: the first of %.15g, %.16g, %.17g that reads back exactly. FormatDouble
// keeps its bytes (config files and the checkpoints that embed them stay byte-identical).
BOOST_AUTO_TEST_CASE(format_double_keeps_the_printf_g_layout) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 100000; ++i) {
    double x;
    switch (i % 4) {
      case 0: x = FromBits(rng()); break;
      case 1: x = std::round(unit(rng) * 1e6) / 1e3; break;  // 3-decimal values as people write them
      case 2: x = std::ldexp(unit(rng), static_cast<int>(rng() % 200) - 100); break;
      default: x = FromBits(rng() & 0x800fffffffffffffULL); break;
    }
    if (!std::isfinite(x)) continue;
    char buf[40];
    for (int digits = 15; digits <= 17; ++digits) {
      std::snprintf(buf, sizeof buf, "%.*g", digits, x);
      if (std::strtod(buf, nullptr) == x) break;
    }
    const std::string s = FormatDouble(x);
    if (s != buf) BOOST_FAIL("FormatDouble wrote '" + s + "', the %g rule '" + buf + "'");
  }
  BOOST_TEST(FormatDouble(0.0001) == "0.0001");
  BOOST_TEST(FormatDouble(1e-5) == "1e-05");
  BOOST_TEST(FormatDouble(350) == "350");
  BOOST_TEST(FormatDouble(123456789012345678.0) == "1.2345678901234568e+17");
}

BOOST_AUTO_TEST_CASE(special_values_round_trip) {
  const double values[] = {0.0,
                           -0.0,
                           std::numeric_limits<double>::min(),
                           -std::numeric_limits<double>::min(),
                           std::numeric_limits<double>::denorm_min(),
                           -std::numeric_limits<double>::denorm_min(),
                           std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::lowest(),
                           std::nextafter(1.0, 2.0),
                           std::nextafter(std::numeric_limits<double>::min(), 0.0),
                           0.1,
                           1e21,
                           1e-7,
                           9007199254740993.0};
  for (double x : values) {
    const double y = ParseDouble("x", FormatDouble(x));
    BOOST_TEST(Bits(y) == Bits(x), FormatDouble(x));
  }
  BOOST_TEST(FormatDouble(-0.0) == "-0");
  BOOST_TEST(FormatDouble(0.3) == "0.3");  // shortest, not 0.29999999999999999
  BOOST_TEST(FormatDouble(5e-324) == "4.94065645841247e-324");
  BOOST_TEST(FormatDouble(std::numeric_limits<double>::max()) == "1.7976931348623157e+308");
}

BOOST_AUTO_TEST_CASE(non_finite_spellings) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  BOOST_TEST(FormatDouble(nan) == "nan");
  BOOST_TEST(FormatDouble(-nan) == "nan");
  BOOST_TEST(FormatDouble(inf) == "inf");
  BOOST_TEST(FormatDouble(-inf) == "-inf");
  BOOST_TEST(std::isnan(ParseDouble("x", "nan", NonFinite::kAllow)));
  BOOST_TEST(ParseDouble("x", "inf", NonFinite::kAllow) == inf);
  BOOST_TEST(ParseDouble("x", "-inf", NonFinite::kAllow) == -inf);
  for (const char* s : {"nan", "inf", "-inf", "infinity", "INF", "nan(1)", "-nan"})
    BOOST_CHECK_EXCEPTION(ParseDouble("alpha", s), std::invalid_argument, MessageHas({"alpha = '", "finite"}));
  // Other spellings are not what the library writes: refused even when non-finite values are allowed.
  for (const char* s : {"infinity", "INF", "nan(1)", "-nan", "NaN"})
    BOOST_CHECK_THROW(ParseDouble("x", s, NonFinite::kAllow), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(double_garbage_and_range) {
  BOOST_TEST(ParseDouble("x", "+3") == 3.0);
  BOOST_TEST(ParseDouble("x", "1.") == 1.0);
  BOOST_TEST(ParseDouble("x", ".5") == 0.5);
  BOOST_TEST(ParseDouble("x", "1E3") == 1000.0);
  BOOST_TEST(ParseDouble("x", "4.9406564584124654e-324") == std::numeric_limits<double>::denorm_min());
  for (const char* s : {"", " 1", "1 ", "1.5x", "0x10", "0x1p3", "1e", "e5", ".", "+", "-", "++1", "+-1", "--1", "1,5",
                        "1e5.0", "abc", "1\n"})
    BOOST_CHECK_EXCEPTION(ParseDouble("epsilon", s), std::invalid_argument, MessageHas({"epsilon = '"}));
  for (const char* s : {"1e400", "-1e400", "1e-400", "2e-324"})
    BOOST_CHECK_EXCEPTION(ParseDouble("alpha", s), std::invalid_argument,
                          MessageHas({"alpha = '", "outside the range of a double"}));
}

BOOST_AUTO_TEST_CASE(integers_are_range_checked) {
  BOOST_TEST(ParseInteger<int>("n", "42") == 42);
  BOOST_TEST(ParseInteger<int>("n", "+42") == 42);
  BOOST_TEST(ParseInteger<int>("n", "-0") == 0);
  BOOST_TEST(ParseInteger<int>("n", "2147483647") == std::numeric_limits<int>::max());
  BOOST_TEST(ParseInteger<int>("n", "-2147483648") == std::numeric_limits<int>::min());
  BOOST_TEST(ParseInteger<std::uint64_t>("seed", "18446744073709551615") == std::numeric_limits<std::uint64_t>::max());
  BOOST_TEST(ParseInteger<long>("n", "007") == 7);
  BOOST_CHECK_EXCEPTION(ParseInteger<int>("components", "4294967297"), std::invalid_argument,
                        MessageHas({"components = '4294967297': must be an integer in [-2147483648, 2147483647]"}));
  BOOST_CHECK_EXCEPTION(ParseInteger<int>("components", "4294967297", 1, 1000), std::invalid_argument,
                        MessageHas({"components = '4294967297': must be an integer in [1, 1000]"}));
  BOOST_CHECK_EXCEPTION(ParseInteger<int>("components", "0", 1, 1000), std::invalid_argument,
                        MessageHas({"components = '0'", "[1, 1000]"}));
  BOOST_CHECK_THROW(ParseInteger<int>("n", "2147483648"), std::invalid_argument);
  BOOST_CHECK_THROW(ParseInteger<int>("n", "-2147483649"), std::invalid_argument);
  BOOST_CHECK_THROW(ParseInteger<std::uint64_t>("seed", "-1"), std::invalid_argument);
  BOOST_CHECK_THROW(ParseInteger<std::uint64_t>("seed", "18446744073709551616"), std::invalid_argument);
  for (const char* s : {"", " 1", "1 ", "1.0", "1e3", "0x10", "12a", "+", "-", "++1", "+-1", "--1", "1_000"})
    BOOST_CHECK_EXCEPTION(ParseInteger<int>("grid", s), std::invalid_argument, MessageHas({"grid = '"}));
}

BOOST_AUTO_TEST_CASE(long_values_are_cut_in_messages) {
  const std::string huge(10'000'000, '7');  // NOLINT(bugprone-string-constructor): 10 MB on purpose
  try {
    ParseInteger<int>("components", huge);
    BOOST_FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    BOOST_TEST(what.size() < 200u);
    BOOST_TEST(what.find("components = '" + std::string(60, '7') + "... (10000000 characters)'") == 0u, what);
  }
  BOOST_CHECK_EXCEPTION(ParseDouble("alpha", std::string(61, '1') + "x"), std::invalid_argument,
                        MessageHas({"... (62 characters)'"}));
  BOOST_TEST(moeps::QuoteValue("a\tb") == "'a\\x09b'");
  BOOST_TEST(moeps::QuoteValue(std::string(60, 'z')) == "'" + std::string(60, 'z') + "'");
}
