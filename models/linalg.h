// Small linear-algebra helpers shared by the models and the steps.
#pragma once

#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace moeps {

constexpr double kLog2Pi = 1.8378770664093454835606594728112;

// Throws std::invalid_argument naming `field` and the first non-finite entry's position.
void RequireFinite(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& m);
// "rows x cols", for messages.
std::string ShapeString(Eigen::Index rows, Eigen::Index cols);
void RequireRows(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& m, Eigen::Index rows,
                 Eigen::Index cols);

// Lower Cholesky factor of a symmetric matrix; throws std::invalid_argument ("<field> is not positive
// definite: ...") if it is not. Symmetry is checked to a relative 1e-10 and then enforced.
Eigen::MatrixXd CholeskyOrThrow(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& symmetric);

// log det(L L^T) for a lower-triangular L with a positive diagonal.
inline double LogDetFromCholesky(const Eigen::MatrixXd& L) { return 2.0 * L.diagonal().array().log().sum(); }

// True if the vector c (a row or a column, any stride) lies in the box [lo, hi], bounds included; a NaN
// entry compares false, so a non-finite c is outside. No temporaries: it runs per buffer row in the steps.
template <typename Derived>
bool InBox(const Eigen::DenseBase<Derived>& c, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  for (Eigen::Index i = 0; i < c.size(); ++i)
    if (!(c(i) >= lo(i) && c(i) <= hi(i))) return false;
  return true;
}

// Row-wise log-sum-exp with the per-row maximum subtracted (rows may contain -inf).
Eigen::VectorXd LogSumExpRows(const Eigen::Ref<const Eigen::MatrixXd>& m);
double LogSumExp(const Eigen::Ref<const Eigen::VectorXd>& v);

}  // namespace moeps
