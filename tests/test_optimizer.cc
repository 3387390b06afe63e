// MoreOptimizer: reaches the stated targets within the stated budgets (with margin), is deterministic,
// and rejects bad input with messages that name the field.
#define BOOST_TEST_MODULE optimizer
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "moeps/objectives/more_optimizer.h"

namespace tt = boost::test_tools;
using moeps::MinimizeResult;
using moeps::MoreOptimizerOptions;

namespace {
double Sphere(const Eigen::VectorXd& x) { return x.squaredNorm(); }
double Rosenbrock(const Eigen::VectorXd& x) {
  double s = 0;
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i)
    s += 100.0 * std::pow(x(i + 1) - x(i) * x(i), 2) + std::pow(1.0 - x(i), 2);
  return s;
}
bool Names(const std::exception& e, const std::string& field) {
  return std::string(e.what()).find(field) != std::string::npos;
}
// Stated budget (README): 60,000 evaluations for both 10-D problems; measured about 19,500 (sphere) and
// 18,500-19,000 (Rosenbrock) with the defaults, so the budget leaves a 3x margin.
constexpr long kBudget = 60000;
}  // namespace

BOOST_AUTO_TEST_CASE(sphere_10d_reaches_1e8) {
  for (std::uint64_t seed : {0u, 1u, 2u}) {
    MoreOptimizerOptions o;
    o.seed = seed;
    o.max_evaluations = kBudget;
    o.target_value = 1e-8;
    const MinimizeResult r = moeps::Minimize(Sphere, Eigen::VectorXd::Ones(10), 1.0, o);
    BOOST_TEST_INFO("seed " << seed << ": f = " << r.value << " after " << r.evaluations << " (" << r.stop_reason
                            << ")");
    BOOST_TEST(r.reached_target);
    BOOST_TEST(r.value < 1e-8);
    BOOST_TEST(r.evaluations <= kBudget);
    BOOST_TEST(r.rejected_steps == 0);
  }
}

BOOST_AUTO_TEST_CASE(rosenbrock_10d_reaches_1e6) {
  for (std::uint64_t seed : {0u, 1u, 2u}) {
    MoreOptimizerOptions o;
    o.seed = seed;
    o.max_evaluations = kBudget;
    o.target_value = 1e-6;
    const MinimizeResult r = moeps::Minimize(Rosenbrock, Eigen::VectorXd::Zero(10), 0.5, o);
    BOOST_TEST_INFO("seed " << seed << ": f = " << r.value << " after " << r.evaluations << " (" << r.stop_reason
                            << ")");
    BOOST_TEST(r.reached_target);
    BOOST_TEST(r.value < 1e-6);
    BOOST_TEST((r.x.array() - 1.0).abs().maxCoeff() < 1e-2);
  }
}

BOOST_AUTO_TEST_CASE(same_seed_same_result_and_ask_tell_equals_minimize) {
  MoreOptimizerOptions o;
  o.seed = 7;
  o.max_evaluations = 2000;
  const MinimizeResult a = moeps::Minimize(Rosenbrock, Eigen::VectorXd::Zero(4), 0.5, o);
  const MinimizeResult b = moeps::Minimize(Rosenbrock, Eigen::VectorXd::Zero(4), 0.5, o);
  BOOST_TEST(a.value == b.value);  // bit-identical
  BOOST_TEST((a.x - b.x).norm() == 0.0);
  moeps::MoreOptimizer opt(Eigen::VectorXd::Zero(4), 0.5, o);
  while (!opt.Done()) {
    const Eigen::MatrixXd x = opt.Ask();
    Eigen::VectorXd f(x.rows());
    for (Eigen::Index i = 0; i < x.rows(); ++i) f(i) = Rosenbrock(x.row(i).transpose());
    opt.Tell(x, f);
  }
  BOOST_TEST(opt.best_value() == a.value);
  o.seed = 8;
  const MinimizeResult c = moeps::Minimize(Rosenbrock, Eigen::VectorXd::Zero(4), 0.5, o);
  BOOST_TEST(c.value != a.value);
}

BOOST_AUTO_TEST_CASE(stopping_criteria) {
  MoreOptimizerOptions o;
  o.max_evaluations = 500;
  const MinimizeResult r = moeps::Minimize(Rosenbrock, Eigen::VectorXd::Zero(3), 0.5, o);
  BOOST_TEST(r.evaluations <= 500);
  BOOST_TEST(r.stop_reason.find("budget") != std::string::npos);
  o.max_evaluations = 100000;
  o.stagnation_iterations = 5;
  // A constant function never improves after the first iteration.
  const MinimizeResult s =
      moeps::Minimize([](const Eigen::VectorXd&) { return 1.0; }, Eigen::VectorXd::Zero(3), 1.0, o);
  BOOST_TEST(s.stop_reason.find("stagnation") != std::string::npos);
  BOOST_TEST(s.iterations == 6);
  int calls = 0;
  moeps::Minimize(Sphere, Eigen::VectorXd::Ones(3), 1.0, MoreOptimizerOptions{},
                  [&](const moeps::MoreOptimizerProgress& p) { return ++calls < 3; });
  BOOST_TEST(calls == 3);
}

BOOST_AUTO_TEST_CASE(bad_input_names_the_field) {
  MoreOptimizerOptions o;
  BOOST_TEST(o.IsValid(nullptr));
  o.kl_bound = -1;
  BOOST_CHECK_EXCEPTION(moeps::MoreOptimizer(Eigen::VectorXd::Zero(2), 1.0, o), std::invalid_argument,
                        [](const std::exception& e) { return Names(e, "optimizer.kl_bound = -1"); });
  BOOST_CHECK_EXCEPTION(moeps::MoreOptimizer(Eigen::VectorXd::Zero(2), 0.0, MoreOptimizerOptions{}),
                        std::invalid_argument, [](const std::exception& e) { return Names(e, "sigma0 = 0"); });
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(2);
  x0(1) = std::nan("");
  BOOST_CHECK_EXCEPTION(moeps::MoreOptimizer(x0, 1.0, MoreOptimizerOptions{}), std::invalid_argument,
                        [](const std::exception& e) { return Names(e, "x0(1, 0)"); });
  moeps::MoreOptimizer opt(Eigen::VectorXd::Zero(2), 1.0, MoreOptimizerOptions{});
  const Eigen::MatrixXd x = opt.Ask();
  Eigen::VectorXd f = Eigen::VectorXd::Zero(x.rows());
  f(3) = std::numeric_limits<double>::infinity();
  BOOST_CHECK_EXCEPTION(opt.Tell(x, f), std::invalid_argument,
                        [](const std::exception& e) { return Names(e, "values(3, 0)"); });
}
