// Line-oriented text files of moeps (models, checkpoints, configs): "key v1 v2 ..." lines, '#' comments,
// numbers with 17 significant digits so that every double round-trips exactly. TextReader's errors name the
// source, the line and what was expected (std::invalid_argument).
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace moeps {

// Writes path.tmp, then renames it over path (a reader never sees half a file). On failure std::runtime_error
// "path: cannot be written: <reason>" (e.g. "No space left on device"), and no .tmp is left.
void WriteTextAtomically(const std::string& path, const std::string& text);
// The whole file; std::invalid_argument naming the path if it cannot be read.
std::string ReadTextFile(const std::string& path);

inline void AppendNumbers(std::ostringstream& os, const char* key, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  os << key;
  char buf[40];
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      std::snprintf(buf, sizeof buf, " %.17g", m(r, c));
      os << buf;
    }
  os << '\n';
}

// Reads "key v1 v2 ..." lines with exact counts; every error names the source, the line and what was expected.
class TextReader {
 public:
  TextReader(const std::string& text, std::string source) : in_(text), source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw std::invalid_argument(source_ + ": line " + std::to_string(line_no_) + ": " + what);
  }

  // Next non-empty, non-comment line split into tokens; fails with "truncated" at the end of the text.
  std::vector<std::string> Next(const std::string& expecting) {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_no_;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const auto first = line.find_first_not_of(" \t");
      if (first == std::string::npos || line[first] == '#') continue;
      std::istringstream ls(line);
      std::vector<std::string> tokens;
      for (std::string t; ls >> t;) tokens.push_back(t);
      // A line of other blanks (e.g. a vertical tab) has no token: blank too, never an empty token list.
      if (!tokens.empty()) return tokens;
    }
    ++line_no_;
    Fail("unexpected end of file (truncated?): expected " + expecting);
  }

  std::vector<std::string> Expect(const std::string& key, int count) {
    std::vector<std::string> t = Next("'" + key + "'");
    if (t[0] != key) Fail("expected '" + key + "', found '" + t[0] + "'");
    if (count >= 0 && static_cast<int>(t.size()) - 1 != count)
      Fail("'" + key + "' needs " + std::to_string(count) + " values, found " + std::to_string(t.size() - 1));
    t.erase(t.begin());
    return t;
  }

  double Number(const std::string& key, const std::string& token) const {
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || errno == ERANGE)
      Fail("'" + key + "': '" + token + "' is not a number");
    return v;
  }

  long Integer(const std::string& key, const std::string& token) const {
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(token.c_str(), &end, 10);
    if (end == token.c_str() || *end != '\0' || errno == ERANGE)
      Fail("'" + key + "': '" + token + "' is not an integer");
    return v;
  }

  long ExpectInteger(const std::string& key, long lo, long hi) {
    const long v = Integer(key, Expect(key, 1)[0]);
    if (v < lo || v > hi)
      Fail("'" + key + "' = " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "]");
    return v;
  }

  Eigen::MatrixXd ExpectMatrix(const std::string& key, int rows, int cols, bool finite = true) {
    const std::vector<std::string> t = Expect(key, rows * cols);
    Eigen::MatrixXd m(rows, cols);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        const double v = Number(key, t[r * cols + c]);
        if (finite && !std::isfinite(v)) Fail("'" + key + "' value " + std::to_string(r * cols + c) + " is not finite");
        m(r, c) = v;
      }
    return m;
  }

  // Runs f, turning its std::invalid_argument into one that names this line.
  template <typename F>
  auto Checked(const std::string& what, F&& f) -> decltype(f()) {
    try {
      return f();
    } catch (const std::invalid_argument& e) {
      Fail(what + ": " + e.what());
    }
  }

  int line() const { return line_no_; }
  const std::string& source() const { return source_; }

 private:
  std::istringstream in_;
  std::string source_;
  int line_no_ = 0;
};

}  // namespace moeps
