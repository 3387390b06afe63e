// The config file format shared by every trainer's config (SVSL's, Di-SkilL's): "key = value" lines, '#' starts
// a comment, blank lines are skipped, spaces around key and value are trimmed. A key set twice is an error
// naming both lines (it would silently keep the last value), as is "preset" after any other key (it would
// silently reset them).
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/common/numbers.h"

namespace moeps {

// Calls set(key, value) for every entry of text in order. std::invalid_argument "SOURCE: line N: ..." for a
// line without '=', for the two rules above, and for whatever set throws (its message prefixed the same way).
void ApplyConfigText(const std::string& text, const std::string& source,
                     const std::function<void(const std::string& key, const std::string& value)>& set);

// s without leading and trailing spaces, tabs and carriage returns.
std::string TrimConfigSpace(const std::string& s);

// A list of numbers as "a, b, c" (the shortest decimals that read back exactly; an empty list is "") and back:
// items separated by commas and/or blanks, each read by ParseDouble and named "key[i]" when it is bad.
std::string JoinConfigNumbers(const std::vector<double>& v);
std::vector<double> SplitConfigNumbers(const std::string& key, const std::string& text);

// A config struct's keys as a table (the baselines' configs): the name, the field as text, the field from text.
template <typename C>
struct ConfigKey {
  const char* name;
  std::string (*get)(const C&);
  void (*set)(C&, const std::string&);
};

// The error of every trainer's config for a key it does not have: std::invalid_argument "unknown <what> config
// key 'k'; did you mean 'x'? (known: a, b, ...)", the suggestion by NearestName (common/check.h) and absent when
// no known key is near.
[[noreturn]] void ThrowUnknownConfigKey(const std::string& what, const std::string& key,
                                        const std::vector<std::string>& known);

// message without a leading `prefix`: a config whose values are checked by an options struct that names its
// fields "hireps.kappa" reports them as the user typed them ("kappa = 1.5: must be in [0, 1]").
std::string WithoutFieldPrefix(const std::string& message, const std::string& prefix);

// Sets `key` from the table; an unknown key goes to ThrowUnknownConfigKey.
template <typename C>
void SetConfigKey(const std::vector<ConfigKey<C>>& keys, const std::string& what, const std::string& key,
                  const std::string& value, C* config) {
  for (const ConfigKey<C>& k : keys)
    if (key == k.name) {
      k.set(*config, value);
      return;
    }
  std::vector<std::string> names;
  names.reserve(keys.size());
  for (const ConfigKey<C>& k : keys) names.emplace_back(k.name);
  ThrowUnknownConfigKey(what, key, names);
}

// header, then "name = value" for every key of the table.
template <typename C>
std::string ConfigKeysText(const std::vector<ConfigKey<C>>& keys, const char* header, const C& config) {
  std::string s = std::string(header) + "\n";
  for (const ConfigKey<C>& k : keys) s += std::string(k.name) + " = " + k.get(config) + "\n";
  return s;
}

// Table rows for a double, an integer of type T and a list of doubles field f of config type C.
#define MOEPS_CONFIG_DOUBLE(C, f)                                                                                      \
  ::moeps::ConfigKey<C> {                                                                                              \
#f, [](const C& c) { return ::moeps::FormatDouble(c.f); }, [](C & c, const std::string&                            \
                                                                             v) { c.f = ::moeps::ParseDouble(#f, v); } \
  }
#define MOEPS_CONFIG_INT(C, f, T)                                                                                   \
  ::moeps::ConfigKey<C> {                                                                                           \
#f, [](const C& c) { return std::to_string(c.f); }, [](C & c, const std::string&                                \
                                                                      v) { c.f = ::moeps::ParseInteger<T>(#f, v); } \
  }
#define MOEPS_CONFIG_NUMBERS(C, f)                                                                                     \
  ::moeps::ConfigKey<C> {                                                                                              \
#f, [](const C&                                                                                                    \
               c) { return ::moeps::JoinConfigNumbers(c.f); }, [](C & c,                                               \
                                                                  const std::string&                                   \
                                                                      v) { c.f = ::moeps::SplitConfigNumbers(#f, v); } \
  }

}  // namespace moeps
