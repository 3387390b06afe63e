#include "moeps/models/text_io.h"

#include <cmath>
#include <limits>

namespace moeps {

namespace {

std::string Entry(const std::string& key, Eigen::Index r, Eigen::Index c, Eigen::Index rows) {
  if (rows == 1) return key + "(" + std::to_string(c) + ")";
  return key + "(" + std::to_string(r) + ", " + std::to_string(c) + ")";
}

}  // namespace

void AppendNumbers(std::string& out, const char* key, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  out += key;
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      out += ' ';
      AppendDouble17(out, m(r, c));
    }
  out += '\n';
}

void AppendNumbers(std::ostringstream& os, const char* key, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  std::string line;
  line.reserve(static_cast<std::size_t>(m.size()) * 24 + 32);
  AppendNumbers(line, key, m);
  os << line;
}

void TextReader::Fail(const std::string& what) const {
  throw std::invalid_argument(source_ + ": line " + std::to_string(line_no_) + ": " + context_ + what);
}

std::vector<std::string> TextReader::Next(const std::string& expecting) {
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

std::string TextReader::ReadBlock(const std::string& expecting, int* first_line) {
  std::string line, block;
  bool started = false;
  while (std::getline(in_, line)) {
    ++line_no_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!started) {
      const auto first = line.find_first_not_of(" \t");
      if (first == std::string::npos || line[first] == '#') continue;
      started = true;
      if (first_line) *first_line = line_no_;
    }
    block += line;
    block += '\n';
    const auto a = line.find_first_not_of(" \t"), b = line.find_last_not_of(" \t");
    if (a != std::string::npos && line.substr(a, b - a + 1) == "end") return block;
  }
  ++line_no_;
  Fail("unexpected end of file (truncated?): expected " + expecting + (started ? " ending in 'end'" : ""));
}

std::vector<std::string> TextReader::Expect(const std::string& key, long long count) {
  std::vector<std::string> t = Next("'" + key + "'");
  if (t[0] != key) Fail("expected '" + key + "', found " + QuoteValue(t[0]));
  const long long found = static_cast<long long>(t.size()) - 1;
  if (count >= 0 && found != count)
    Fail("'" + key + "' needs " + std::to_string(count) + " values, found " + std::to_string(found));
  t.erase(t.begin());
  return t;
}

double TextReader::Number(const std::string& key, const std::string& token, NonFinite non_finite) const {
  double v = 0;
  const char* rule = nullptr;
  if (!TryParseDouble(token, &v, non_finite, &rule)) Fail(key + " = " + QuoteValue(token) + ": " + rule);
  return v;
}

long TextReader::Integer(const std::string& key, const std::string& token, long lo, long hi) const {
  try {
    return ParseInteger<long>(key, token, lo, hi);
  } catch (const std::invalid_argument& e) {
    Fail(e.what());
  }
}

long TextReader::ExpectInteger(const std::string& key, long lo, long hi) {
  return Integer(key, Expect(key, 1)[0], lo, hi);
}

Eigen::MatrixXd TextReader::ExpectMatrix(const std::string& key, Eigen::Index rows, Eigen::Index cols, bool finite) {
  if (rows < 0 || cols < 0 || (cols > 0 && rows > std::numeric_limits<long long>::max() / 4 / cols))
    Fail("'" + key + "': " + std::to_string(rows) + " x " + std::to_string(cols) + " values is not a valid size");
  const std::vector<std::string> t = Expect(key, static_cast<long long>(rows) * cols);
  Eigen::MatrixXd m(rows, cols);
  const NonFinite nf = finite ? NonFinite::kReject : NonFinite::kAllow;
  for (Eigen::Index r = 0; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c) {
      const std::string& token = t[static_cast<std::size_t>(r * cols + c)];
      const char* rule = nullptr;
      double v = 0;
      if (!TryParseDouble(token, &v, nf, &rule)) Fail(Entry(key, r, c, rows) + " = " + QuoteValue(token) + ": " + rule);
      m(r, c) = v;
    }
  return m;
}

Eigen::MatrixXd TextReader::ExpectCholesky(const std::string& key, Eigen::Index n) {
  const Eigen::MatrixXd l = ExpectMatrix(key, n, n, /*finite=*/true);
  for (Eigen::Index r = 0; r < n; ++r) {
    for (Eigen::Index c = r + 1; c < n; ++c)
      if (l(r, c) != 0.0)
        Fail(Entry(key, r, c, n) + " = " + FormatDouble(l(r, c)) +
             ": must be 0 (a Cholesky factor is lower triangular; row-major, entries above the diagonal are 0)");
    if (!(l(r, r) > 0.0))
      Fail(Entry(key, r, r, n) + " = " + FormatDouble(l(r, r)) + ": must be > 0 (the diagonal of a Cholesky factor)");
  }
  return l;
}

}  // namespace moeps
