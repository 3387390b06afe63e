#include "moeps/common/config_text.h"

#include <map>
#include <sstream>
#include <stdexcept>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"

namespace moeps {

std::string TrimConfigSpace(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

void ApplyConfigText(const std::string& text, const std::string& source,
                     const std::function<void(const std::string& key, const std::string& value)>& set) {
  std::istringstream in(text);
  std::string line;
  int no = 0;
  std::map<std::string, int> seen;  // key -> the line that set it
  int first_other_line = 0;         // the first line that sets a key other than preset
  while (std::getline(in, line)) {
    ++no;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    line = TrimConfigSpace(line);
    if (line.empty()) continue;
    const auto eq = line.find('=');
    const std::string where = source + ": line " + std::to_string(no) + ": ";
    if (eq == std::string::npos)
      throw std::invalid_argument(where + "expected 'key = value', found " + QuoteValue(line));
    const std::string key = TrimConfigSpace(line.substr(0, eq)), value = TrimConfigSpace(line.substr(eq + 1));
    const auto [it, fresh] = seen.emplace(key, no);
    if (!fresh)
      throw std::invalid_argument(where +
                                  FieldMessage(key, QuoteValue(value),
                                               "config key " + QuoteValue(key) + " is set twice (lines " +
                                                   std::to_string(it->second) + " and " + std::to_string(no) + ")"));
    if (key == "preset" && first_other_line > 0)
      throw std::invalid_argument(where + "preset must come before every other key (it resets them; line " +
                                  std::to_string(first_other_line) + " sets one)");
    if (key != "preset" && first_other_line == 0) first_other_line = no;
    try {
      set(key, value);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + e.what());
    }
  }
}

}  // namespace moeps
