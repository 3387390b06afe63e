// Checksummed text files (the trainers' checkpoints): the last line is "checksum fnv1a64 <16 hex digits>", the
// 64-bit FNV-1a hash (offset basis 0xcbf29ce484222325, prime 0x100000001b3, over bytes) of every byte of the
// file before that line. It detects accidental damage and hand edits; it is not a signature.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

namespace moeps {

// 64-bit FNV-1a over the bytes of `bytes`.
std::uint64_t Fnv1a64(const std::string& bytes);
// "checksum fnv1a64 <hash of body>\n": the line that ends a file whose preceding text is `body`.
std::string CheckpointChecksumLine(const std::string& body);
// The text of a checksummed file without its checksum line, after checking, in this order: the first line is
// exactly magic_line (else "<path>: line 1: not a <description> (found '...')"); the last line is a complete
// checksum line ("<path>: line N: truncated: ..."); the hash matches ("<path>: checksum mismatch: the file was
// altered or damaged"). Each failure is std::invalid_argument.
std::string VerifiedChecksummedBody(const std::string& path, const std::string& text, const std::string& magic_line,
                                    const std::string& description);

// Line-by-line reading of a verified body (the baselines' checkpoints): every error is std::invalid_argument
// "<path>: line N: expected ..., found ...". The magic line and the '#' comments after it are skipped on
// construction.
class CheckpointLines {
 public:
  CheckpointLines(const std::string& body, std::string path);
  // The next line; at the end "expected <what>, found the end".
  std::string Next(const std::string& what);
  // The next line, which must be "<key> <value>": the value.
  std::string Value(const std::string& key);
  // The next line, which must be exactly `word`.
  void Expect(const std::string& word);
  // A line "<key> <n> v1 .. vn": the n numbers.
  std::vector<double> Numbers(const std::string& key);
  // "task <name>", "config <n>" and the n config lines that follow: the lines (with their newlines), the
  // task in *task.
  std::string ConfigBlock(std::string* task);
  // Everything after the last line read, verbatim.
  std::string Rest();
  int line() const { return line_; }
  const std::string& path() const { return path_; }

 private:
  std::istringstream in_;
  std::string path_;
  int line_ = 0;
};

}  // namespace moeps
