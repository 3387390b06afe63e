#include "moeps/models/text_io.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <thread>

namespace moeps {

namespace {
// Test hook of the crash test (ctest cli_kill9): with MOEPS_TEST_PAUSE_WRITE=<file name> in the environment, a
// write of a file of that name stops half-way through its .tmp (the first half written and flushed) and waits
// there for up to a minute (saying so on stderr), so that a test can kill the process inside the write. The
// variable is read once; unset, the hook costs one empty-string test per write.
const std::string& PauseWriteName() {
  static const std::string name = [] {
    const char* v = std::getenv("MOEPS_TEST_PAUSE_WRITE");
    return std::string(v ? v : "");
  }();
  return name;
}

bool PauseHere(const std::string& path) {
  const std::string& name = PauseWriteName();
  if (name.empty() || path.size() < name.size() || path.compare(path.size() - name.size(), name.size(), name) != 0)
    return false;
  return path.size() == name.size() || path[path.size() - name.size() - 1] == '/';
}
}  // namespace

void WriteTextAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot open '" + tmp + "' for writing");
    if (PauseHere(path)) {
      f.write(text.data(), static_cast<std::streamsize>(text.size() / 2));
      f.flush();
      std::fprintf(stderr, "MOEPS_TEST_PAUSE_WRITE: paused inside the write of %s\n", tmp.c_str());
      std::this_thread::sleep_for(std::chrono::seconds(60));
      f.write(text.data() + text.size() / 2, static_cast<std::streamsize>(text.size() - text.size() / 2));
    } else {
      f << text;
    }
    f.flush();
    if (!f) throw std::runtime_error("cannot write '" + tmp + "' (disk full?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "'");
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::invalid_argument("file = '" + path + "': cannot be opened for reading");
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace moeps
