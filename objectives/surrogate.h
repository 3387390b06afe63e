// Quadratic surrogate models fitted from samples: the "model" of model-based REPS (MORE).
//
// A fitter works in whitened coordinates z (rows of an N x D matrix) and returns y ~ -1/2 z^T A z + a^T z + a0.
// FitGaussianSurrogate / FitContextualSurrogate whiten by the old distribution (docs/formulas.md Sec. 3), call a
// fitter, and undo the whitening, so the models they return are in the caller's coordinates and reward
// units. Two fitters exist: QuadraticRidge (surrogate_ridge.h, closed-form weighted ridge with Eigen) and
// CeresQuadratic (surrogate_ceres.h: robust losses, A = L L^T for a concave model).
#pragma once

#include <string>

#include <Eigen/Core>

#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"

namespace moeps {

// r(x) = -1/2 x^T A x + a^T x + a0, A symmetric.
struct QuadraticModel {
  Eigen::MatrixXd A;
  Eigen::VectorXd a;
  double a0 = 0.0;

  int dim() const { return static_cast<int>(a.size()); }
  // One value per row of x.
  Eigen::VectorXd Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& x) const;
};

// r(c, theta) = -1/2 theta^T A theta + theta^T (B c + a) - 1/2 c^T F c + f^T c + f0   (docs/formulas.md Sec. 2b).
struct ContextualQuadraticModel {
  Eigen::MatrixXd A;  // d x d
  Eigen::MatrixXd B;  // d x m
  Eigen::VectorXd a;  // d
  Eigen::MatrixXd F;  // m x m (context-only terms: they move the dual's value, not its solution)
  Eigen::VectorXd f;  // m
  double f0 = 0.0;

  int dim() const { return static_cast<int>(a.size()); }
  int context_dim() const { return static_cast<int>(B.cols()); }
  Eigen::VectorXd Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                           const Eigen::Ref<const Eigen::MatrixXd>& theta) const;
};

struct FitDiagnostics {
  std::string fitter;
  int num_samples = 0;
  int num_features = 0;       // quadratic + linear + bias
  double r_squared = 0.0;     // weighted, on the fitted samples
  double target_std = 0.0;    // weighted std of the targets (the z-scoring scale)
  bool concave = false;       // A (theta-theta block) positive definite
  int solver_iterations = 0;  // iterative fitters (Ceres); 0 for closed form
  std::string message;        // e.g. the Ceres termination, or why a fallback was used
};

struct QuadraticFit {
  QuadraticModel model;
  FitDiagnostics diagnostics;
};

struct ContextualQuadraticFit {
  ContextualQuadraticModel model;
  FitDiagnostics diagnostics;
};

// The number of features of a full quadratic in D dimensions: D(D+1)/2 + D + 1.
int QuadraticFeatureCount(int dim);
// The reference buffer size floor(1.5 * features) (docs/formulas.md Sec. 3).
int RecommendedSampleCount(int dim);

// Interface of a quadratic fitter in whitened coordinates. Fit() validates the input (sizes, finite values,
// weights >= 0 with a positive sum, at least QuadraticFeatureCount(D) samples with positive weight) and
// throws std::invalid_argument naming the field otherwise; DoFit() is the fit.
class QuadraticFitter {
 public:
  virtual ~QuadraticFitter() = default;
  virtual std::string name() const = 0;
  // z: N x D (whitened inputs), y: N targets, w: N weights (empty = all ones).
  QuadraticFit Fit(const Eigen::Ref<const Eigen::MatrixXd>& z, const Eigen::Ref<const Eigen::VectorXd>& y,
                   const Eigen::Ref<const Eigen::VectorXd>& w) const;

 protected:
  virtual QuadraticFit DoFit(const Eigen::Ref<const Eigen::MatrixXd>& z, const Eigen::Ref<const Eigen::VectorXd>& y,
                             const Eigen::Ref<const Eigen::VectorXd>& w) const = 0;
};

// Validation shared by Fit() and the callers below (throws std::invalid_argument).
void ValidateSamples(const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y,
                     const Eigen::Ref<const Eigen::VectorXd>& w, int min_samples);

// Whitens x by `old` (z = L^-1 (x - mean)), fits, maps the model back to x coordinates. w may be empty.
QuadraticFit FitGaussianSurrogate(const QuadraticFitter& fitter, const Gaussian& old,
                                  const Eigen::Ref<const Eigen::MatrixXd>& x,
                                  const Eigen::Ref<const Eigen::VectorXd>& y,
                                  const Eigen::Ref<const Eigen::VectorXd>& w = Eigen::VectorXd());

// Joint block-lower-triangular whitening: z_c = L_c^-1 (c - cbar) with L_c from the weighted sample covariance
// of the contexts, z_theta = L^-1 (theta - K c - k) with `old`; fit in (z_c, z_theta); map back.
ContextualQuadraticFit FitContextualSurrogate(const QuadraticFitter& fitter, const LinearGaussian& old,
                                              const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                              const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                              const Eigen::Ref<const Eigen::VectorXd>& y,
                                              const Eigen::Ref<const Eigen::VectorXd>& w = Eigen::VectorXd());

// Feature layout shared by the fitters: for z in R^D, [z_i z_j for i <= j (row-major upper triangle),
// z_1..z_D]; the bias is separate. The coefficient of z_i z_j is -A_ij for i < j and -A_ii / 2 for i == j.
void QuadraticFeatures(const Eigen::Ref<const Eigen::MatrixXd>& z, Eigen::MatrixXd* features_by_column);
QuadraticModel ModelFromCoefficients(int dim, const Eigen::Ref<const Eigen::VectorXd>& coefficients, double bias);

}  // namespace moeps
