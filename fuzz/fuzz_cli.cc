// libFuzzer target: the command line (moeps::app::ParseOnly, apps/app.h), which parses and validates a whole
// command line without running it. The input is split into arguments at every '\0' and '\n' (so corpus files
// are one argument per line). ParseOnly is documented never to throw and to return 0 (valid, --help,
// --version) or 2 (a usage error); anything else is a finding.
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "moeps/apps/app.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> args;
  std::string current;
  for (std::size_t i = 0; i < size; ++i) {
    const char ch = static_cast<char>(data[i]);
    if (ch == '\0' || ch == '\n') {
      args.push_back(current);
      current.clear();
    } else {
      current += ch;
    }
  }
  if (!current.empty()) args.push_back(current);
  if (args.size() > 256) return 0;  // a command line, not a file
  const int code = moeps::app::ParseOnly(args);
  FUZZ_CHECK(code == 0 || code == 2, "ParseOnly returned " + std::to_string(code));
  return 0;
}
