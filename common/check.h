// Error handling shared by every part of moeps (three tiers, see README "Errors"):
//   1. bad user input       -> std::invalid_argument naming the field, the value and the rule (MOEPS_REQUIRE);
//   2. broken invariant     -> MOEPS_CHECK aborts with file:line (always on, also in Release);
//   3. non-convergence      -> never thrown; a termination type in a Summary.
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace moeps {

namespace internal {
[[noreturn]] void CheckFailed(const char* file, int line, const char* expr, const std::string& msg);
}  // namespace internal

// Builds "field = value: rule" messages for std::invalid_argument.
template <typename T>
std::string FieldMessage(const std::string& field, const T& value, const std::string& rule) {
  std::ostringstream os;
  os.precision(17);
  os << field << " = " << value << ": " << rule;
  return os.str();
}

// For messages about a name that is not one of `known` (a config key, a task): the known name nearest to it in
// edits (insert, delete, replace, swap two neighbours) when it is at most max(1, |name| / 3) edits away, else "".
std::string NearestName(const std::string& name, const std::vector<std::string>& known);
// "; did you mean 'x'?" with x = NearestName(name, known), or "" when none is near enough.
std::string DidYouMean(const std::string& name, const std::vector<std::string>& known);
// The names as "a, b, c" ("" for none), for the list of known names such messages end with.
std::string JoinNames(const std::vector<std::string>& names);

template <typename T>
[[noreturn]] void ThrowInvalid(const std::string& field, const T& value, const std::string& rule) {
  throw std::invalid_argument(FieldMessage(field, value, rule));
}

}  // namespace moeps

// Tier 2: an internal invariant. Aborts with file and line; never compiled out.
#define MOEPS_CHECK(cond, msg)                                                     \
  do {                                                                             \
    if (!(cond)) ::moeps::internal::CheckFailed(__FILE__, __LINE__, #cond, (msg)); \
  } while (0)

// Tier 1: a user-input rule. Throws std::invalid_argument("field = value: rule").
#define MOEPS_REQUIRE(cond, field, value, rule)                   \
  do {                                                            \
    if (!(cond)) ::moeps::ThrowInvalid((field), (value), (rule)); \
  } while (0)
