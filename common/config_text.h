// The config file format shared by every trainer's config (SVSL's, Di-SkilL's): "key = value" lines, '#' starts
// a comment, blank lines are skipped, spaces around key and value are trimmed. A key set twice is an error
// naming both lines (it would silently keep the last value), as is "preset" after any other key (it would
// silently reset them).
#pragma once

#include <functional>
#include <string>

namespace moeps {

// Calls set(key, value) for every entry of text in order. std::invalid_argument "SOURCE: line N: ..." for a
// line without '=', for the two rules above, and for whatever set throws (its message prefixed the same way).
void ApplyConfigText(const std::string& text, const std::string& source,
                     const std::function<void(const std::string& key, const std::string& value)>& set);

// s without leading and trailing spaces, tabs and carriage returns.
std::string TrimConfigSpace(const std::string& s);

}  // namespace moeps
