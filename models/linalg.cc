#include "moeps/models/linalg.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/models/kernels.h"

namespace moeps {

void RequireFinite(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  if (m.allFinite()) return;
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m(i, j))) {
        std::ostringstream os;
        os << field << "(" << i << ", " << j << ")";
        ThrowInvalid(os.str(), m(i, j), "must be finite");
      }
}

std::string ShapeString(Eigen::Index rows, Eigen::Index cols) {
  std::ostringstream os;
  os << rows << " x " << cols;
  return os.str();
}

void RequireRows(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& m, Eigen::Index rows,
                 Eigen::Index cols) {
  if ((rows >= 0 && m.rows() != rows) || (cols >= 0 && m.cols() != cols)) {
    std::ostringstream got, want;
    got << m.rows() << "x" << m.cols();
    want << "must be " << (rows >= 0 ? std::to_string(rows) : std::string("any")) << "x"
         << (cols >= 0 ? std::to_string(cols) : std::string("any"));
    ThrowInvalid(field + " size", got.str(), want.str());
  }
}

Eigen::MatrixXd CholeskyOrThrow(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& s) {
  if (s.rows() != s.cols()) RequireRows(field, s, s.rows(), s.rows());
  RequireFinite(field, s);
  const double scale = std::max(1e-300, s.cwiseAbs().maxCoeff());
  const double asym = (s - s.transpose()).cwiseAbs().maxCoeff();
  if (asym > 1e-10 * scale) ThrowInvalid(field, "(asymmetry " + FormatDouble(asym) + ")", "must be symmetric");
  const Eigen::MatrixXd sym = 0.5 * (s + s.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(sym);
  if (llt.info() != Eigen::Success || !(llt.matrixL().toDenseMatrix().diagonal().array() > 0).all()) {
    const double min_eig =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sym, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
    ThrowInvalid(field + " smallest eigenvalue", min_eig, "is not positive definite");
  }
  return llt.matrixL();
}

Eigen::VectorXd LogSumExpRows(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  // Column sweeps over the (column-major) matrix with the vectorised exp of models/kernels.h; each row's value
  // depends only on that row (the columns are summed in order), so a row gives the same double in any batch.
  const Eigen::VectorXd mx = m.rowwise().maxCoeff();
  const Eigen::VectorXd shift = mx.unaryExpr([](double v) { return std::isfinite(v) ? v : 0.0; });
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(m.rows());
  Eigen::VectorXd term(m.rows());
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    term = m.col(j) - shift;
    kernels::Exp(term.size(), term.data(), term.data());
    sum += term;
  }
  return (shift.array() + sum.array().log()).matrix();
}

double LogSumExp(const Eigen::Ref<const Eigen::VectorXd>& v) {
  const double mx = v.maxCoeff();
  if (!std::isfinite(mx)) return mx;
  return mx + std::log((v.array() - mx).exp().sum());
}

}  // namespace moeps
