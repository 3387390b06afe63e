// QuadraticRidge: closed-form weighted ridge regression of a full quadratic (docs/formulas.md Sec. 3): features
// [z_i z_j (i <= j), z_i] are z-scored (weighted), the targets too, the normal equations
// (F W F^T + lambda I) beta = F W y are solved by Cholesky, and the scalings are undone.
#pragma once

#include <vector>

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
  std::vector<double> pack;
};

// lower triangle of *normal += x^T x (x: N x F, *normal: F x F), each entry summed over the samples in order
// (bit for bit the naive loop; the same doubles on every CPU, with the vector width it has), with the
// transposed copy the kernel streams held in *ws: no allocation once it has grown. Allocating per call was
// costly: glibc serves blocks of a few hundred KB by mmap or trims them when freed, so every call would
// page-fault them back in.
void AddGramLower(const Eigen::MatrixXd& x, Eigen::MatrixXd* normal, GramWorkspace* ws);

}  // namespace moeps
