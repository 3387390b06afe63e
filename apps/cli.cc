#include "cli.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "moeps_config/config.h"

extern char** environ;

namespace moeps::cli {

std::string Shorten(const std::string& value) {
  if (value.size() > 62 && value.front() == '\'' && value.back() == '\'')  // a quoted value: the quotes stay
    return "'" + Shorten(value.substr(1, value.size() - 2)) + "'";
  if (value.size() <= 60 || IsPathLike(value)) return value;
  return value.substr(0, 60) + "... (" + std::to_string(value.size()) + " characters)";
}

namespace {
constexpr std::size_t kPathMax = 4096;
bool HasControl(const std::string& s) {
  for (const char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return true;
  return false;
}
}  // namespace

bool IsPathLike(const std::string& word) {
  if (word.empty() || word.size() > kPathMax || HasControl(word)) return false;
  struct stat st {};
  return word.find('/') != std::string::npos || ::stat(word.c_str(), &st) == 0;
}

std::string ShortenPath(const std::string& path) {
  return path.size() <= kPathMax && !HasControl(path) ? path : Shorten(path);
}

std::string ShortenMessage(std::string message, const std::vector<std::string>& long_values) {
  for (const std::string& v : long_values) {
    if (v.size() <= 60) continue;
    const std::string s = Shorten(v);
    for (std::size_t at = message.find(v); at != std::string::npos; at = message.find(v, at + s.size()))
      message.replace(at, v.size(), s);
  }
  std::string out;
  std::size_t i = 0;
  while (i < message.size()) {
    std::size_t j = i;
    while (j < message.size() && message[j] != ' ' && message[j] != '\n') ++j;
    out += j - i > 200 ? Shorten(message.substr(i, j - i)) : message.substr(i, j - i);
    if (j < message.size()) out += message[j];
    i = j + 1;
  }
  return out;
}

void ThrowUsage(const std::string& field, const std::string& value, const std::string& rule) {
  throw ExitError(kExitUsage, field + " = " + Shorten(value) + ": " + rule);
}

void RequireInputFile(const std::string& option, const std::string& path) {
  struct stat st {};
  if (path.empty()) throw ExitError(kExitUsage, option + " = '': needs a file name");
  if (::stat(path.c_str(), &st) != 0)
    throw ExitError(kExitBadInput, option + " = '" + ShortenPath(path) + "': " + std::strerror(errno));
  if (S_ISDIR(st.st_mode))
    throw ExitError(kExitBadInput,
                    option + " = '" + ShortenPath(path) + "': " + ShortenPath(path) + ": is a directory");
  if (!S_ISREG(st.st_mode))
    throw ExitError(kExitBadInput, option + " = '" + ShortenPath(path) + "': not a regular file");
  if (::access(path.c_str(), R_OK) != 0)
    throw ExitError(kExitBadInput, option + " = '" + ShortenPath(path) + "': " + std::strerror(errno));
}

void RequireResumableRun(const std::string& dir) {
  const std::string ckpt = dir + "/checkpoint.txt", model = dir + "/model.txt";
  struct stat st {};
  if (::stat(ckpt.c_str(), &st) != 0 && errno == ENOENT) {
    std::string message = "--resume: '" + ShortenPath(ckpt) + "': " + std::strerror(ENOENT);
    if (::stat(model.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
      // The task the run's config.txt names, for the eval command shown.
      std::string task;
      std::ifstream config(dir + "/config.txt");
      for (std::string line; task.empty() && std::getline(config, line);)
        if (line.rfind("task = ", 0) == 0) task = line.substr(7);
      message += "; '" + ShortenPath(model) +
                 "' is there: the run finished and its checkpoint was removed, so there is nothing to resume "
                 "(moeps eval --model " +
                 ShortenPath(model) + (task.empty() ? "" : " --task " + Shorten(task)) + " evaluates it)";
    }
    throw ExitError(kExitBadInput, message);
  }
  RequireInputFile("--resume", ckpt);
}

namespace {
[[noreturn]] void ThrowNotBuilt(const std::string& field, const std::string& name, const std::string& what) {
  throw ExitError(kExitUsage, field + " = '" + Shorten(name) + "': not built into this moeps (" + what +
                                  " is off in this build; `moeps backends` lists what is built)");
}
}  // namespace

void RequireSolverBuilt(const std::string& field, const std::string& name) {
  if (name == "nlopt" && !MOEPS_HAVE_NLOPT) ThrowNotBuilt(field, name, "NLopt");
  if (name == "ipopt" && !MOEPS_HAVE_IPOPT) ThrowNotBuilt(field, name, "Ipopt");
}

void RequireFitterBuilt(const std::string& field, const std::string& name) {
  if (name == "ceres" && !MOEPS_HAVE_CERES) ThrowNotBuilt(field, name, "Ceres");
}

void RequireTaskBuilt(const std::string& field, const std::string& name) {
  const bool mujoco_task =
      name.rfind("reacher5", 0) == 0 || name.rfind("beerpong", 0) == 0 || name.rfind("table-tennis", 0) == 0;
  if (mujoco_task && !MOEPS_HAVE_MUJOCO) ThrowNotBuilt(field, name, "MuJoCo");
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  auto fail = [&](const std::string& what, int err) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write '" + path + "': " + what + std::strerror(err));
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    throw std::runtime_error("cannot write '" + path + "': " + std::strerror(err));
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      fail("", err);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) fail("", errno);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail("rename failed: ", errno);
}

void MakeDirectories(const std::string& dir) {
  std::string partial;
  for (size_t i = 0; i <= dir.size(); ++i) {
    if (i == dir.size() || dir[i] == '/') {
      if (!partial.empty() && partial != ".") {
        if (::mkdir(partial.c_str(), 0755) != 0) {
          const int err = errno;
          struct stat st {};
          if (err != EEXIST || ::stat(partial.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
            throw std::runtime_error("cannot create directory '" + dir + "': " + partial + ": " +
                                     std::strerror(err == EEXIST ? ENOTDIR : err));
        }
      }
    }
    if (i < dir.size()) partial += dir[i];
  }
}

int RunProgram(const std::vector<std::string>& args, std::string* output, const std::string& err_path) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int pipe_fds[2] = {-1, -1};
  if (output && ::pipe2(pipe_fds, O_CLOEXEC) != 0) return -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  if (output) {
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 1);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 2);
  } else {
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    if (!err_path.empty())
      posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (output) ::close(pipe_fds[1]);
  if (rc != 0) {
    if (output) ::close(pipe_fds[0]);
    return -1;
  }
  if (output) {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(pipe_fds[0], buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      output->append(buf, static_cast<std::size_t>(n));
    }
    ::close(pipe_fds[0]);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) return -1;  // the child could not run the program
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

bool RunGnuplot(const std::string& script_path, const std::string& script) {
  WriteFileAtomically(script_path, script);
  const int rc = RunProgram({"gnuplot", script_path}, nullptr, script_path + ".log");
  if (rc < 0) {
    std::fprintf(stderr,
                 "moeps: gnuplot is not installed (apt-get install gnuplot-nox); the data files and the "
                 "plot script %s are written, the picture is not\n",
                 script_path.c_str());
    return false;
  }
  if (rc != 0) {
    std::fprintf(stderr, "moeps: gnuplot failed on %s (see %s.log); the data files are written\n", script_path.c_str(),
                 script_path.c_str());
    return false;
  }
  return true;
}

std::string JsonString(const std::string& s) {
  return nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace moeps::cli
