// Line-oriented text files of moeps (models, checkpoints): "key v1 v2 ..." lines, '#' comments. Numbers go
// through common/numbers.h: written with 17 significant digits (exact on reading back, subnormals and -0
// included; non-finite values as nan / inf / -inf), read with std::from_chars and range checks. TextReader's
// errors are std::invalid_argument naming the source, the line, the field and the value.
#pragma once

#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/common/files.h"  // WriteTextAtomically, ReadTextFile
#include "moeps/common/numbers.h"

namespace moeps {

// Appends "key v1 v2 ...\n" (row-major, 17 significant digits each) to out.
void AppendNumbers(std::string& out, const char* key, const Eigen::Ref<const Eigen::MatrixXd>& m);
void AppendNumbers(std::ostringstream& os, const char* key, const Eigen::Ref<const Eigen::MatrixXd>& m);

// Reads "key v1 v2 ..." lines with exact counts; every error names the source, the line and what was expected.
class TextReader {
 public:
  TextReader(const std::string& text, std::string source) : in_(text), source_(std::move(source)) {}

  // std::invalid_argument "source: line N: [context]what".
  [[noreturn]] void Fail(const std::string& what) const;

  // Next non-empty, non-comment line split into tokens; fails with "truncated" at the end of the text.
  std::vector<std::string> Next(const std::string& expecting);

  // The next line, which must start with key and hold count values (count < 0: any number); returns the values.
  std::vector<std::string> Expect(const std::string& key, long long count);

  // One number; non-finite values ("nan", "inf", "-inf") only with NonFinite::kAllow.
  double Number(const std::string& key, const std::string& token, NonFinite non_finite = NonFinite::kAllow) const;
  // One base-10 integer in [lo, hi] (no wrap-around, no trailing characters).
  long Integer(const std::string& key, const std::string& token, long lo = std::numeric_limits<long>::lowest(),
               long hi = std::numeric_limits<long>::max()) const;
  // A line "key <integer in [lo, hi]>".
  long ExpectInteger(const std::string& key, long lo, long hi);

  // A line "key" with rows * cols numbers (row-major); finite: non-finite values are errors naming the entry.
  Eigen::MatrixXd ExpectMatrix(const std::string& key, Eigen::Index rows, Eigen::Index cols, bool finite = true);
  // A line "key" with an n x n lower-triangular factor (row-major): finite, every entry above the diagonal
  // exactly 0 and the diagonal > 0, else an error naming the line and the entry.
  Eigen::MatrixXd ExpectCholesky(const std::string& key, Eigen::Index n);

  // A nested block for its own parser (e.g. an Mlp written by SerializeMlp): the lines from the next
  // non-empty, non-comment one through the first line that is exactly "end" (inclusive), verbatim. *first_line
  // receives the block's first line number (for error messages); a missing "end" fails as truncated.
  std::string ReadBlock(const std::string& expecting, int* first_line);

  // Runs f, turning its std::invalid_argument into one that names this line.
  template <typename F>
  auto Checked(const std::string& what, F&& f) -> decltype(f()) {
    try {
      return f();
    } catch (const std::invalid_argument& e) {
      Fail(what + ": " + e.what());
    }
  }

  // Text put after "line N: " in every later error (for example "component 3: "), until changed.
  void set_context(std::string context) { context_ = std::move(context); }

  int line() const { return line_no_; }
  const std::string& source() const { return source_; }

 private:
  std::istringstream in_;
  std::string source_;
  std::string context_;
  int line_no_ = 0;
};

}  // namespace moeps
