#include "moeps/common/checksum.h"

#include <cstdio>
#include <stdexcept>

#include "moeps/common/numbers.h"

namespace moeps {

std::uint64_t Fnv1a64(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char ch : bytes) {
    h ^= ch;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string CheckpointChecksumLine(const std::string& body) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "checksum fnv1a64 %016llx\n", static_cast<unsigned long long>(Fnv1a64(body)));
  return buf;
}

std::string VerifiedChecksummedBody(const std::string& path, const std::string& text, const std::string& magic_line,
                                    const std::string& description) {
  const std::string first = text.substr(0, text.find('\n'));
  if (first != magic_line)
    throw std::invalid_argument(path + ": line 1: not a " + description + " (found '" + first.substr(0, 60) + "')");
  // The last line must be the checksum line, complete with its newline.
  long lines = 0;
  for (char ch : text) lines += ch == '\n';
  const bool complete = !text.empty() && text.back() == '\n';
  const std::size_t start = complete ? text.rfind('\n', text.size() - 2) + 1 : text.rfind('\n') + 1;
  const std::string last = text.substr(start, complete ? text.size() - 1 - start : std::string::npos);
  const long last_no = complete ? lines : lines + 1;
  const std::string prefix = "checksum fnv1a64 ";
  if (last.compare(0, prefix.size(), prefix) != 0 || last.size() != prefix.size() + 16 || !complete)
    throw std::invalid_argument(path + ": line " + std::to_string(last_no) +
                                ": truncated: the file ends before its checksum line ('" + last.substr(0, 60) +
                                "' found instead of '" + prefix + "<16 hex digits>')");
  const std::string body = text.substr(0, start);
  if (CheckpointChecksumLine(body) != text.substr(start))
    throw std::invalid_argument(path + ": checksum mismatch: the file was altered or damaged");
  return body;
}

CheckpointLines::CheckpointLines(const std::string& body, std::string path) : in_(body), path_(std::move(path)) {
  Next("the magic line");
  while (in_.peek() == '#') Next("a comment");
}

std::string CheckpointLines::Next(const std::string& what) {
  std::string l;
  if (!std::getline(in_, l))
    throw std::invalid_argument(path_ + ": line " + std::to_string(line_ + 1) + ": expected " + what +
                                ", found the end");
  ++line_;
  return l;
}

std::string CheckpointLines::Value(const std::string& key) {
  const std::string l = Next("'" + key + " ...'");
  if (l.rfind(key + " ", 0) != 0)
    throw std::invalid_argument(path_ + ": line " + std::to_string(line_) + ": expected '" + key + " ...', found '" +
                                l.substr(0, 60) + "'");
  return l.substr(key.size() + 1);
}

void CheckpointLines::Expect(const std::string& word) {
  if (Next("'" + word + "'") != word)
    throw std::invalid_argument(path_ + ": line " + std::to_string(line_) + ": expected '" + word + "'");
}

std::vector<double> CheckpointLines::Numbers(const std::string& key) {
  std::istringstream w(Value(key));
  std::string tok;
  w >> tok;
  const int n = ParseInteger<int>(key, tok, 0, 100000000);
  std::vector<double> v;
  v.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    if (!(w >> tok))
      throw std::invalid_argument(path_ + ": line " + std::to_string(line_) + ": " + key + ": " + std::to_string(n) +
                                  " numbers announced, " + std::to_string(i) + " found");
    v.push_back(ParseDouble(key, tok));
  }
  return v;
}

std::string CheckpointLines::ConfigBlock(std::string* task) {
  *task = Value("task");
  const int lines = ParseInteger<int>("config", Value("config"), 0, 100000);
  std::string text;
  for (int i = 0; i < lines; ++i) text += Next("a config line") + "\n";
  return text;
}

std::string CheckpointLines::Rest() {
  std::ostringstream rest;
  rest << in_.rdbuf();
  return rest.str();
}

}  // namespace moeps
