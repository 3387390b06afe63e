#include "cli.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "moeps/common/check.h"

namespace moeps::cli {

Args::Args(const std::vector<std::string>& args, const std::vector<std::string>& value_keys,
           const std::vector<std::string>& flag_keys) {
  auto is = [](const std::vector<std::string>& v, const std::string& k) {
    for (const auto& x : v)
      if (x == k) return true;
    return false;
  };
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) != 0) ThrowInvalid("argument", "'" + a + "'", "expected an option starting with --");
    const std::string key = a.substr(2);
    if (is(flag_keys, key)) {
      values_[key] = "1";
    } else if (is(value_keys, key)) {
      if (i + 1 >= args.size()) ThrowInvalid("--" + key, "(missing)", "needs a value");
      values_[key] = args[++i];
    } else {
      std::string known;
      for (const auto& k : value_keys) known += " --" + k;
      for (const auto& k : flag_keys) known += " --" + k;
      ThrowInvalid("option", "'" + a + "'", "unknown; known options:" + known);
    }
  }
}

std::string Args::Get(const std::string& key, const std::string& fallback) const {
  auto it = values_.find(key);
  return it == values_.end() ? fallback : it->second;
}

long Args::GetInt(const std::string& key, long fallback) const {
  if (!Has(key)) return fallback;
  const std::string& s = values_.at(key);
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || errno != 0) ThrowInvalid("--" + key, "'" + s + "'", "must be an integer");
  return v;
}

double Args::GetDouble(const std::string& key, double fallback) const {
  if (!Has(key)) return fallback;
  const std::string& s = values_.at(key);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0') ThrowInvalid("--" + key, "'" + s + "'", "must be a number");
  return v;
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) ThrowInvalid("output file", "'" + path + "'", std::string("cannot be written: ") + std::strerror(errno));
    out << text;
    out.flush();
    if (!out) ThrowInvalid("output file", "'" + path + "'", "write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    ThrowInvalid("output file", "'" + path + "'", std::string("rename failed: ") + std::strerror(errno));
}

void MakeDirectories(const std::string& dir) {
  std::string partial;
  for (size_t i = 0; i <= dir.size(); ++i) {
    if (i == dir.size() || dir[i] == '/') {
      if (!partial.empty() && partial != ".") {
        if (::mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST)
          ThrowInvalid("--out", "'" + dir + "'", std::string("cannot create directory: ") + std::strerror(errno));
      }
    }
    if (i < dir.size()) partial += dir[i];
  }
}

bool RunGnuplot(const std::string& script_path, const std::string& script) {
  WriteFileAtomically(script_path, script);
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    std::fprintf(stderr, "moeps: gnuplot is not installed (apt-get install gnuplot-nox); the data files and the "
                         "plot script %s are written, the picture is not\n", script_path.c_str());
    return false;
  }
  const std::string cmd = "gnuplot '" + script_path + "' 2> '" + script_path + ".log'";
  if (std::system(cmd.c_str()) != 0) {
    std::fprintf(stderr, "moeps: gnuplot failed on %s (see %s.log); the data files are written\n", script_path.c_str(),
                 script_path.c_str());
    return false;
  }
  return true;
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

}  // namespace moeps::cli
