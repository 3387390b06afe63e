// QuadraticRidge: closed-form weighted ridge regression of a full quadratic (docs/formulas.md Sec. 3): features
// [z_i z_j (i <= j), z_i] are z-scored (weighted), the targets too, the normal equations
// (F W F^T + lambda I) beta = F W y are solved by Cholesky, and the scalings are undone.
#pragma once

#include "moeps/objectives/surrogate.h"

namespace moeps {

struct QuadraticRidgeOptions {
  double ridge = 1e-10;  // lambda on the standardised non-bias coefficients
  bool IsValid(std::string* why) const;
};

class QuadraticRidge final : public QuadraticFitter {
 public:
  explicit QuadraticRidge(QuadraticRidgeOptions options = {});
  std::string name() const override { return "ridge"; }
  const QuadraticRidgeOptions& options() const { return options_; }

 protected:
  QuadraticFit DoFit(const Eigen::Ref<const Eigen::MatrixXd>& z, const Eigen::Ref<const Eigen::VectorXd>& y,
                     const Eigen::Ref<const Eigen::VectorXd>& w) const override;

 private:
  QuadraticRidgeOptions options_;
};

// Buffers for AddGramLower, reused across calls (they only grow).
struct GramWorkspace {
  Eigen::VectorXd pack_lhs, pack_rhs;
};

// lower triangle of *normal += x^T x (x: N x F, *normal: F x F): bit for bit what
// normal->selfadjointView<Eigen::Lower>().rankUpdate(x.transpose()) computes (the same Eigen kernel and block
// sizes), with Eigen's two packing buffers (about N x F doubles each) taken from *ws instead of allocated per
// call: freed blocks that large go back to the kernel under glibc's default settings and are page-faulted
// back in at the next call.
void AddGramLower(const Eigen::MatrixXd& x, Eigen::MatrixXd* normal, GramWorkspace* ws);

}  // namespace moeps
