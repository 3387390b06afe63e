// Small helpers of the moeps command line: the exit codes and the errors that carry them, the parsed options of
// each command, atomic file writes, and gnuplot for pictures (a missing gnuplot degrades to data files plus a
// message).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace moeps::cli {

// Process exit codes (listed by `moeps --help`).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailed = 1,        // the run failed: a write failed, a solver crashed, ...
  kExitUsage = 2,         // the command line is wrong
  kExitBadInput = 3,      // a config, model or checkpoint file is missing, unreadable or malformed
  kExitInterrupted = 130  // SIGINT / SIGTERM; the checkpoint was written
};

// An error that knows its exit code. Run prints what() and returns code().
class ExitError : public std::runtime_error {
 public:
  ExitError(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// A usage error "field = value: rule" (exit 2); value is shortened by Shorten.
[[noreturn]] void ThrowUsage(const std::string& field, const std::string& value, const std::string& rule);

// Runs f; a std::invalid_argument it throws becomes an ExitError with `code` (the same message).
template <class F>
decltype(auto) WithExitCode(int code, F&& f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    throw ExitError(code, e.what());
  }
}

// A value for a message: itself when short or path-like (IsPathLike), else its first 60 characters +
// "... (N characters)".
std::string Shorten(const std::string& value);
// Whether a word can be a file path that a message must show whole: at most 4,096 characters (PATH_MAX on
// Linux), no control character, and a '/' in it or an existing file system entry of that name.
bool IsPathLike(const std::string& word);
// A path for a message: whole if it is at most 4,096 characters without control characters, else Shorten.
std::string ShortenPath(const std::string& path);
// Shortens, in an error message, every maximal run of non-blank characters longer than 200 characters and
// every occurrence of one of `long_values` (command-line words longer than 60 characters), through Shorten
// (so path-like words stay whole: a user needs the whole name of the file a message is about).
std::string ShortenMessage(std::string message, const std::vector<std::string>& long_values);

// An input file named by `option` must exist, be a regular file and be readable: else ExitError(3) naming it
// ("PATH: is a directory", "PATH: no such file", ...).
void RequireInputFile(const std::string& option, const std::string& path);

// `train --resume` of run directory `dir`: its checkpoint.txt must be an input file (RequireInputFile, option
// "--resume"). A missing checkpoint beside a model.txt says that the run finished and its checkpoint was removed.
void RequireResumableRun(const std::string& dir);

// Backends compiled out of this build: ExitError(2) "FIELD = 'NAME': not built into this moeps ...". The
// same exit code whatever the backend (a solver, the Ceres fitter, a MuJoCo task).
void RequireSolverBuilt(const std::string& field, const std::string& name);
void RequireFitterBuilt(const std::string& field, const std::string& name);
void RequireTaskBuilt(const std::string& field, const std::string& name);

// ---------------------------------------------------------------- the parsed options of each command

struct TrainOptions {
  std::string method = "svsl";  // svsl | diskill | bbrl | hireps
  bool has_method = false;
  std::string task = "planar-reacher";
  std::string out;
  std::string config;                                     // empty: none
  std::string preset;                                     // --set preset=NAME (the first --set); empty: the task's
  std::vector<std::pair<std::string, std::string>> sets;  // the other --set key=value, in order
  bool has_seed = false, has_threads = false, has_checkpoint_every = false;
  bool has_task = false;  // --task given (a resume without it takes the checkpoint's task)
  std::int64_t seed = 0;
  int threads = 1;
  int checkpoint_every = 0;
  bool has_eval_every = false;
  int eval_every = 50;  // the whole model on the fixed test contexts every N iterations and at the last (0: off)
  int eval_grid = 30, eval_draws = 100;  // the final evaluation's grid per axis and draws per context
  bool resume = false, quiet = false, no_pictures = false;
};

struct EvalOptions {
  std::string model, task = "planar-reacher", json, out;  // json, out: empty = none
  int grid = 30, draws = 100, threads = 1;
  int contexts = 1000;  // Di-SkilL models: test contexts from the task's p(c)
  bool has_grid_or_draws = false, has_contexts = false;
  bool exclude_last = false;  // leave out the newest component (SVSL's test protocol)
  std::int64_t seed = 0;
};

struct ReplayOptions {
  std::string model, task = "beerpong", context, out;  // context: "x,y" (the task's m numbers)
  int component = -1;                                  // -1: drawn from the gating pi(o|c)
  std::int64_t seed = 0;
};

// Limit of the evaluation protocol's rollouts, grid^2 * draws (the default 30 x 30 x 100 = 90,000).
constexpr std::int64_t kMaxEvalRollouts = 10'000'000;

// ---------------------------------------------------------------- files and pictures

// Writes `text` to path.tmp, then renames it over `path` (a reader never sees half a file). On failure the
// .tmp file is removed and a std::runtime_error names the path and the reason (exit 1).
void WriteFileAtomically(const std::string& path, const std::string& text);
// Creates the directory (and parents); a std::runtime_error names it and the reason if impossible.
void MakeDirectories(const std::string& dir);
// Runs gnuplot on `script` (written next to the output as script_path), without a shell: gnuplot gets the
// script path as its one argument. Returns false, with a message on stderr, if gnuplot is not installed or
// fails — never throws for that.
bool RunGnuplot(const std::string& script_path, const std::string& script);
// Runs a program (looked up in PATH) with argv, stdin from /dev/null and its stdout + stderr captured into
// *output (if not null; else stderr goes to the file err_path when not empty). Returns its exit status, or
// -1 if it could not be started (e.g. not installed).
int RunProgram(const std::vector<std::string>& argv, std::string* output, const std::string& err_path = "");
// JSON string escaping.
std::string JsonString(const std::string& s);

}  // namespace moeps::cli
