#include "moeps/common/json.h"

#include <stdexcept>

#include "moeps/common/files.h"

namespace moeps {

std::string JsonText(const Json& j, int indent) {
  return j.dump(indent, ' ', /*ensure_ascii=*/false, nlohmann::json::error_handler_t::replace) + "\n";
}

void WriteJsonAtomically(const std::string& path, const Json& j, int indent) {
  WriteTextAtomically(path, JsonText(j, indent));
}

Json ParseJson(const std::string& text, const std::string& source) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    throw std::invalid_argument(source + ": invalid JSON: " + e.what());
  }
}

Json JsonArray(const Eigen::Ref<const Eigen::VectorXd>& v) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

Json JsonRows(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  Json a = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    a.push_back(std::move(row));
  }
  return a;
}

}  // namespace moeps
