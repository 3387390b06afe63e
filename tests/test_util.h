// Helpers shared by the moeps tests: relative errors of matrices, exception-message predicates, a seeded
// planar-reacher batch, and the list of backends that the per-backend suites run over.
#pragma once

#include <cmath>
#include <initializer_list>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/objectives/svsl/config.h"
#include "moeps/solvers/solver.h"

namespace moeps_test {

// A short SVSL schedule with additions, fine-tuning and a prior phase: 2 x 20 + 10 = 50 iterations.
inline moeps::SvslConfig ShortConfig() {
  moeps::SvslConfig c = moeps::SvslConfig::Preset("planar-reacher");
  c.components = 2;
  c.iterations_per_component = 20;
  c.finetune_every = 10;
  c.prior_iterations = 10;
  return c;
}

// n planar-reacher rows (seeded): targets around the box (some outside it), angles of all sizes (some collide).
inline void ReacherBatch(int n, unsigned seed, Eigen::MatrixXd* c, Eigen::MatrixXd* th) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(4.0, 7.5), y(-6.5, 6.5);
  std::normal_distribution<double> a(0.0, 0.6);
  c->resize(n, 2);
  th->resize(n, 10);
  for (int i = 0; i < n; ++i) {
    (*c)(i, 0) = x(rng);
    (*c)(i, 1) = y(rng);
    for (int j = 0; j < 10; ++j) (*th)(i, j) = a(rng);
  }
}

// ||a - b||_F / ||b||_F (the absolute error if b is zero); +inf if the shapes differ or a is not finite.
inline double RelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return std::numeric_limits<double>::infinity();
  if (!a.allFinite()) return std::numeric_limits<double>::infinity();
  const double denom = b.norm();
  const double diff = (a - b).norm();
  return denom > 0 ? diff / denom : diff;
}

// |a - b| / |b| (the absolute error if b is zero).
inline double RelativeError(double a, double b) {
  if (!std::isfinite(a)) return std::numeric_limits<double>::infinity();
  return b != 0 ? std::abs(a - b) / std::abs(b) : std::abs(a - b);
}

// A predicate for BOOST_CHECK_EXCEPTION: what() contains every one of `parts`. Prints the message when it
// does not, so a failing test says what the library actually said.
struct MessageHas {
  std::vector<std::string> parts;
  MessageHas(std::initializer_list<std::string> p) : parts(p) {}
  template <typename E>
  bool operator()(const E& e) const {
    const std::string what = e.what();
    for (const auto& p : parts) {
      if (what.find(p) == std::string::npos) {
        std::cerr << "exception message \"" << what << "\" does not contain \"" << p << "\"\n";
        return false;
      }
    }
    return true;
  }
};

// The backends of this build, by name (data for BOOST_DATA_TEST_CASE; names print in the test log).
inline std::vector<std::string> BackendNames() {
  std::vector<std::string> out;
  for (moeps::SolverBackend b : moeps::AvailableBackends()) out.push_back(moeps::ToString(b));
  return out;
}

}  // namespace moeps_test
