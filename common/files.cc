#include "moeps/common/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace moeps {

namespace {

std::string Reason(int err) { return std::strerror(err); }

// Test hook of the crash test (ctest cli_kill9): with MOEPS_TEST_PAUSE_WRITE=<file name> in the environment, a
// write of a file of that name stops half-way through its .tmp (the first half written) and waits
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
  auto fail = [&](int err, bool remove_tmp) {
    if (remove_tmp) ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot be written: " + Reason(err));
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(errno, false);
  auto put = [&](const char* p, std::size_t left) {
    while (left > 0) {
      const ssize_t n = ::write(fd, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        ::close(fd);
        fail(err, true);
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
  };
  if (PauseHere(path)) {
    put(text.data(), text.size() / 2);
    std::fprintf(stderr, "MOEPS_TEST_PAUSE_WRITE: paused inside the write of %s\n", tmp.c_str());
    std::this_thread::sleep_for(std::chrono::seconds(60));
    put(text.data() + text.size() / 2, text.size() - text.size() / 2);
  } else {
    put(text.data(), text.size());
  }
  if (::close(fd) != 0) fail(errno, true);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail(errno, true);
}

std::string ReadTextFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::invalid_argument(path + ": " + Reason(errno));
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw std::invalid_argument(path + ": is a directory");
  }
  std::string out;
  if (st.st_size > 0) out.reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw std::invalid_argument(path + ": " + Reason(err));
    }
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return out;
}

}  // namespace moeps
