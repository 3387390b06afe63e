#include "moeps/common/config_text.h"

#include <map>
#include <sstream>
#include <stdexcept>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"

namespace moeps {

void ThrowUnknownConfigKey(const std::string& what, const std::string& key, const std::vector<std::string>& known) {
  throw std::invalid_argument("unknown " + what + " config key '" + key + "'" + DidYouMean(key, known) +
                              " (known: " + JoinNames(known) + ")");
}

std::string WithoutFieldPrefix(const std::string& message, const std::string& prefix) {
  return message.rfind(prefix, 0) == 0 ? message.substr(prefix.size()) : message;
}

std::string JoinConfigNumbers(const std::vector<double>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + FormatDouble(v[i]);
  return out;
}

std::vector<double> SplitConfigNumbers(const std::string& key, const std::string& text) {
  std::vector<double> out;
  if (text.find_first_not_of(" \t\r") == std::string::npos) return out;
  auto item = [&](const std::string& token) {
    out.push_back(ParseDouble(key + "[" + std::to_string(out.size()) + "]", token));
  };
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    std::istringstream part(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    bool any = false;
    for (std::string token; part >> token; any = true) item(token);
    if (!any) item("");  // an empty item between commas is an error naming its position
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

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
