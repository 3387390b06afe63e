// Stub used when moeps is built with MOEPS_WITH_CERES=OFF: CeresQuadratic exists but cannot be constructed.
#include "moeps/objectives/surrogate_ceres.h"
#include "moeps/common/check.h"

namespace moeps {

CeresQuadratic::CeresQuadratic(CeresQuadraticOptions options) : options_(options) {
  ThrowInvalid("surrogate.fitter", "ceres", "this build of moeps has no Ceres (configure with MOEPS_WITH_CERES=ON)");
}

QuadraticFit CeresQuadratic::DoFit(const Eigen::Ref<const Eigen::MatrixXd>&, const Eigen::Ref<const Eigen::VectorXd>&,
                                   const Eigen::Ref<const Eigen::VectorXd>&) const {
  MOEPS_CHECK(false, "CeresQuadratic cannot be constructed without Ceres");
  return {};
}

}  // namespace moeps
