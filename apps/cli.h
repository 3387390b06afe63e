// Small helpers of the moeps command line: argument parsing with clear errors, atomic file writes,
// and gnuplot for pictures (a missing gnuplot degrades to data files plus a message).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace moeps::cli {

// "--key value" and "--flag" arguments. Unknown keys are an error (std::invalid_argument).
class Args {
 public:
  // value_keys take a value, flag_keys do not.
  Args(const std::vector<std::string>& args, const std::vector<std::string>& value_keys,
       const std::vector<std::string>& flag_keys = {});
  bool Has(const std::string& key) const { return values_.count(key) > 0; }
  std::string Get(const std::string& key, const std::string& fallback) const;
  long GetInt(const std::string& key, long fallback) const;
  double GetDouble(const std::string& key, double fallback) const;

 private:
  std::map<std::string, std::string> values_;
};

// Writes `text` to path.tmp, then renames it over `path` (a reader never sees half a file).
void WriteFileAtomically(const std::string& path, const std::string& text);
// Creates the directory (and parents); throws std::invalid_argument naming it if impossible.
void MakeDirectories(const std::string& dir);
// Runs gnuplot on `script` (written next to the output as script_path). Returns false, with a message on
// stderr, if gnuplot is not installed or fails — never throws.
bool RunGnuplot(const std::string& script_path, const std::string& script);
// JSON string escaping.
std::string JsonString(const std::string& s);

}  // namespace moeps::cli
