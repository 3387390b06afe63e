#include "moeps/common/checksum.h"

#include <cstdio>
#include <stdexcept>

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

}  // namespace moeps
