// JSON files of moeps (eval.json, summary.json, validate.json, the benchmarks' --json files), all written
// through nlohmann-json so that every file is valid JSON with one number format:
//   - doubles: the shortest decimal that reads back as exactly the same double (nlohmann's writer);
//   - NaN, +Inf and -Inf are written as null (JSON has no such numbers); a reader that finds null where a
//     number belongs knows the value was not finite;
//   - integers exactly; strings escaped, invalid UTF-8 replaced by U+FFFD instead of failing;
//   - keys in the order they were added (moeps::Json is nlohmann::ordered_json), two-space indentation,
//     one trailing newline.
// This header is for the library's own writers, the command line and the benchmarks; the public headers do
// not include it (reports hand out their JSON as text, see SkillEvalReport::Json).
#pragma once

#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace moeps {

using Json = nlohmann::ordered_json;

// The text of j with the rules above (indent < 0: one line, as nlohmann's dump(-1)), ending in '\n'.
std::string JsonText(const Json& j, int indent = 2);

// Writes JsonText(j, indent) atomically (WriteTextAtomically: path.tmp + rename; on failure std::runtime_error
// naming the path and the system's reason, and no .tmp left behind).
void WriteJsonAtomically(const std::string& path, const Json& j, int indent = 2);

// Parses JSON text; std::invalid_argument "source: invalid JSON: <parser message>" on a syntax error.
Json ParseJson(const std::string& text, const std::string& source);

// A vector as a JSON array; a matrix as an array of rows (non-finite entries become null when written).
Json JsonArray(const Eigen::Ref<const Eigen::VectorXd>& v);
Json JsonRows(const Eigen::Ref<const Eigen::MatrixXd>& m);

}  // namespace moeps
