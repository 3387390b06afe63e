// Tests of the movement primitives (rollouts/movement_primitives.h; docs/formulas.md Sec. 8): ProMP basis, fit of
// a known trajectory, zero start, analytic velocities, duration/delay validity; ProDMP initial conditions, the ODE itself
// (against an independent RK4 integration) and convergence to the goal.
#define BOOST_TEST_MODULE primitives
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>

#include "moeps/rollouts/movement_primitives.h"
#include "test_util.h"

using moeps::ProDMP;
using moeps::ProDMPOptions;
using moeps::ProMP;
using moeps::ProMPOptions;
using moeps_test::MessageHas;

namespace {

const double kPi = std::acos(-1.0);

Eigen::VectorXd RandomVector(int n, unsigned seed, double scale = 1.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd(0.0, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = nd(rng);
  return v;
}

// The smooth test curves of joint j at time t.
double Curve(int j, double t) { return j == 0 ? 0.5 * std::sin(2 * kPi * t) + t : std::cos(kPi * t) - 0.3 * t * t; }

// Max over the interior of |central difference of q - qd|, relative to max |qd|.
double FiniteDifferenceError(const Eigen::MatrixXd& q, const Eigen::MatrixXd& qd, double dt, int skip_from = -1,
                             int skip_to = -1) {
  double err = 0.0;
  for (int k = 1; k + 1 < q.rows(); ++k) {
    if (k >= skip_from && k <= skip_to) continue;
    const Eigen::RowVectorXd fd = (q.row(k + 1) - q.row(k - 1)) / (2 * dt);
    err = std::max(err, (fd - qd.row(k)).cwiseAbs().maxCoeff());
  }
  return err / qd.cwiseAbs().maxCoeff();
}

}  // namespace

BOOST_AUTO_TEST_SUITE(promp)

BOOST_AUTO_TEST_CASE(basis_sums_to_one_at_every_phase) {
  for (bool zero_start : {false, true})
    for (int K : {1, 2, 5, 12}) {
      ProMPOptions o;
      o.num_joints = 1;
      o.basis_per_joint = K;
      o.zero_start = zero_start;
      const ProMP mp(o);
      Eigen::VectorXd phi, dphi;
      for (double s = -0.5; s <= 1.5; s += 0.001) {
        mp.NormalisedBasis(s, &phi, &dphi);
        BOOST_TEST(std::abs(phi.sum() - 1.0) < 1e-14);
        BOOST_TEST(std::abs(dphi.sum()) < 1e-10 * (1.0 + dphi.cwiseAbs().maxCoeff()));
        BOOST_TEST((phi.array() >= 0.0).all());
      }
      // Far outside the phase range the basis stays finite and normalised (shifted exponents).
      mp.NormalisedBasis(1e3, &phi, &dphi);
      BOOST_TEST(phi.allFinite());
      BOOST_TEST(std::abs(phi.sum() - 1.0) < 1e-14);
    }
}

BOOST_AUTO_TEST_CASE(basis_derivative_matches_finite_differences) {
  ProMPOptions o;
  o.basis_per_joint = 6;
  const ProMP mp(o);
  Eigen::VectorXd psi_a, psi_b, psi, dpsi;
  const double h = 1e-6;
  for (double s = 0.01; s < 1.0; s += 0.07) {
    mp.WeightBasis(s, &psi, &dpsi);
    mp.WeightBasis(s + h, &psi_a, nullptr);
    mp.WeightBasis(s - h, &psi_b, nullptr);
    BOOST_TEST(((psi_a - psi_b) / (2 * h) - dpsi).cwiseAbs().maxCoeff() < 1e-7);
  }
}

// The trajectory is linear in the weights: fit them by least squares to two smooth curves, then the
// trajectory reproduces the curves within a stated tolerance (10 basis functions over the whole duration: 3e-2 of the
// curve's range with the default width, where the normalised basis flattens at the phase ends; 1e-3 with width 1.5).
// A trajectory made by the primitive itself is reproduced exactly (weights to 1e-9, positions to 1e-12).
BOOST_AUTO_TEST_CASE(reproduces_a_known_trajectory) {
  for (double width : {0.5773502691896258, 1.5})
    for (bool zero_start : {false, true}) {
      ProMPOptions o;
      o.num_joints = 2;
      o.basis_per_joint = 10;
      o.zero_start = zero_start;
      o.width = width;
      o.duration = 2.0;
      const ProMP mp(o);
      const double dt = 0.01;
      const int steps = 201;  // t in [0, 2] = the whole duration
      Eigen::VectorXd q0(2), qd0 = Eigen::VectorXd::Zero(2);
      q0 << Curve(0, 0.0), Curve(1, 0.0);
      // Design matrix of joint 0 (the basis is shared by the joints): column i = trajectory for weight e_i.
      const int K = o.basis_per_joint;
      Eigen::MatrixXd A(steps, K), q, qd;
      for (int i = 0; i < K; ++i) {
        Eigen::VectorXd w = Eigen::VectorXd::Zero(mp.num_parameters());
        w(mp.weight_index(0, i)) = 1.0;
        mp.Trajectory(w, q0, qd0, dt, steps, &q, &qd);
        A.col(i) = q.col(0) - (zero_start ? Eigen::VectorXd::Constant(steps, q0(0)) : Eigen::VectorXd::Zero(steps));
      }
      const auto qr = A.colPivHouseholderQr();
      BOOST_TEST(qr.rank() == K);  // the zero-start basis has no parameter direction without effect
      Eigen::VectorXd params(mp.num_parameters());
      Eigen::MatrixXd target(steps, 2);
      for (int j = 0; j < 2; ++j) {
        Eigen::VectorXd y(steps);
        for (int k = 0; k < steps; ++k) {
          y(k) = Curve(j, k * dt / o.duration);
          target(k, j) = y(k);
        }
        const Eigen::VectorXd rhs = zero_start ? Eigen::VectorXd(y.array() - q0(j)) : y;
        params.segment(j * K, K) = qr.solve(rhs);
      }
      mp.Trajectory(params, q0, qd0, dt, steps, &q, &qd);
      const double tol = width < 1.0 ? 3e-2 : 1e-3;
      for (int j = 0; j < 2; ++j) {
        const double range = target.col(j).maxCoeff() - target.col(j).minCoeff();
        const double err = (q.col(j) - target.col(j)).cwiseAbs().maxCoeff();
        BOOST_TEST_MESSAGE("width " << width << " zero_start " << zero_start << " joint " << j << " max error " << err
                                    << " (range " << range << ")");
        BOOST_TEST(err < tol * range);
      }
      // Round trip: weights -> trajectory -> least-squares weights.
      const Eigen::VectorXd w_true = RandomVector(mp.num_parameters(), 41);
      mp.Trajectory(w_true, q0, qd0, dt, steps, &q, &qd);
      for (int j = 0; j < 2; ++j) {
        const Eigen::VectorXd rhs = zero_start ? Eigen::VectorXd(q.col(j).array() - q0(j)) : Eigen::VectorXd(q.col(j));
        params.segment(j * K, K) = qr.solve(rhs);
      }
      BOOST_TEST((params - w_true).cwiseAbs().maxCoeff() < 1e-9);
      Eigen::MatrixXd q2, qd2;
      mp.Trajectory(params, q0, qd0, dt, steps, &q2, &qd2);
      BOOST_TEST((q2 - q).cwiseAbs().maxCoeff() < 1e-12);
    }
}

BOOST_AUTO_TEST_CASE(zero_start_starts_at_q0) {
  ProMPOptions o;
  o.num_joints = 3;
  o.basis_per_joint = 5;
  o.learn_delay = true;
  const ProMP mp(o);
  const Eigen::VectorXd q0 = RandomVector(3, 1), qd0 = RandomVector(3, 2);
  Eigen::VectorXd params = RandomVector(mp.num_parameters(), 3, 2.0);
  Eigen::MatrixXd q, qd;
  params(mp.delay_index()) = 0.0;
  mp.Trajectory(params, q0, qd0, 0.01, 50, &q, &qd);
  BOOST_TEST((q.row(0).transpose() - q0).cwiseAbs().maxCoeff() < 1e-14);
  // With a delay the trajectory holds q0 with zero velocity until the delay and then starts from q0.
  params(mp.delay_index()) = 0.2;
  mp.Trajectory(params, q0, qd0, 0.01, 150, &q, &qd);
  for (int k = 0; k <= 20; ++k) BOOST_TEST((q.row(k).transpose() - q0).cwiseAbs().maxCoeff() < 1e-14);
  for (int k = 0; k < 20; ++k) BOOST_TEST(qd.row(k).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST((q.row(40).transpose() - q0).cwiseAbs().maxCoeff() > 1e-3);  // it does move afterwards
  // After delay + T the trajectory holds its final value.
  BOOST_TEST((q.row(125) - q.row(149)).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST(qd.row(130).cwiseAbs().maxCoeff() == 0.0);
}

BOOST_AUTO_TEST_CASE(velocities_match_finite_differences) {
  for (bool zero_start : {false, true}) {
    ProMPOptions o;
    o.num_joints = 2;
    o.basis_per_joint = 7;
    o.zero_start = zero_start;
    o.learn_duration = true;
    o.min_duration = 0.5;
    o.max_duration = 2.0;
    const ProMP mp(o);
    Eigen::VectorXd params = RandomVector(mp.num_parameters(), 7);
    params(mp.duration_index()) = 0.8;
    Eigen::MatrixXd q, qd;
    const double dt = 1e-4;
    const int steps = 8000;  // 0.8 s: the phase is inside (0, 1) at every interior sample
    mp.Trajectory(params, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2), dt, steps, &q, &qd);
    const double err = FiniteDifferenceError(q, qd, dt);
    BOOST_TEST_MESSAGE("ProMP zero_start " << zero_start << " relative FD error " << err);
    BOOST_TEST(err < 1e-6);
  }
}

BOOST_AUTO_TEST_CASE(duration_outside_the_range_is_invalid) {
  ProMPOptions o;
  o.num_joints = 2;
  o.learn_duration = true;
  o.min_duration = 0.45;
  o.max_duration = 1.7;
  o.learn_delay = true;
  o.max_delay = 0.5;
  const ProMP mp(o);
  BOOST_TEST(mp.num_parameters() == 2 * 5 + 2);
  BOOST_TEST(mp.duration_index() == 10);
  BOOST_TEST(mp.delay_index() == 11);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(mp.num_parameters());
  p(10) = 1.0;
  std::string why;
  BOOST_TEST(mp.ParametersValid(p, &why));
  BOOST_TEST(why.empty());
  p(10) = 1.8;
  BOOST_TEST(!mp.ParametersValid(p, &why));
  BOOST_TEST(why.find("duration = 1.8") != std::string::npos, why);
  p(10) = 0.4;
  BOOST_TEST(!mp.ParametersValid(p, &why));
  p(10) = 0.45;
  BOOST_TEST(mp.ParametersValid(p));
  p(11) = 0.75;
  BOOST_TEST(!mp.ParametersValid(p, &why));
  BOOST_TEST(why.find("delay = 0.75: outside [0, 0.5]") != std::string::npos, why);
  p(11) = 0.1;
  p(3) = std::nan("");
  BOOST_TEST(!mp.ParametersValid(p, &why));
  BOOST_TEST(why.find("params(3)") != std::string::npos, why);
  BOOST_TEST(!mp.ParametersValid(Eigen::VectorXd::Zero(3), &why));
  BOOST_TEST(moeps::DurationValid(1.0, 0.45, 1.7));
  BOOST_TEST(!moeps::DurationValid(2.0, 0.45, 1.7));
  BOOST_TEST(!moeps::DurationValid(std::nan(""), 0.45, 1.7));
  BOOST_TEST(moeps::MovementPrimitive::DurationViolation(2.0, 0.45, 1.7) == 2.0 - 1.7,
             boost::test_tools::tolerance(1e-15));
  BOOST_TEST(moeps::MovementPrimitive::DurationViolation(1.0, 0.45, 1.7) == 0.0);
}

BOOST_AUTO_TEST_CASE(limits_and_input_errors) {
  Eigen::MatrixXd q(3, 2);
  q << 0, 0, 0.5, -0.5, 1.0, 0.2;
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(2, -1.0), hi = Eigen::VectorXd::Constant(2, 1.0);
  std::string why;
  BOOST_TEST(moeps::TrajectoryWithinLimits(q, lo, hi, &why));
  q(2, 0) = 1.01;
  BOOST_TEST(!moeps::TrajectoryWithinLimits(q, lo, hi, &why));
  BOOST_TEST(why.find("q(2, 0)") != std::string::npos, why);

  ProMPOptions o;
  o.num_joints = 2;
  const ProMP mp(o);
  Eigen::MatrixXd qq, qd;
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  BOOST_CHECK_EXCEPTION(mp.Trajectory(Eigen::VectorXd::Zero(3), z, z, 0.01, 10, &qq, &qd), std::invalid_argument,
                        MessageHas({"params.size() = 3"}));
  BOOST_CHECK_EXCEPTION(mp.Trajectory(Eigen::VectorXd::Zero(10), z, z, 0.0, 10, &qq, &qd), std::invalid_argument,
                        MessageHas({"dt = 0"}));
  o.basis_per_joint = 0;
  BOOST_CHECK_EXCEPTION(ProMP{o}, std::invalid_argument, MessageHas({"basis_per_joint = 0"}));
  o.basis_per_joint = 3;
  o.learn_duration = true;
  o.min_duration = 2.0;
  o.max_duration = 1.0;
  BOOST_CHECK_EXCEPTION(ProMP{o}, std::invalid_argument, MessageHas({"max_duration = 1"}));
}

// The two halves of Trajectory. TimeBasis's rows are WeightBasis at the clamped phase (dpsi scaled by 1 / T inside
// [delay, delay + T], zero outside), the same doubles; TrajectoryFromBasis on that basis is Trajectory bit for bit
// (learned and fixed timing, zero_start on and off), which is what a task caching the basis relies on.
BOOST_AUTO_TEST_CASE(time_basis_and_trajectory_from_basis_make_the_trajectory) {
  for (bool zero_start : {false, true})
    for (bool learned : {false, true}) {
      ProMPOptions o;
      o.num_joints = 3;
      o.basis_per_joint = 6;
      o.zero_start = zero_start;
      o.duration = 1.3;
      o.delay = 0.1;
      o.learn_duration = learned;
      o.learn_delay = learned;
      o.weight_scale = 0.7;
      const ProMP mp(o);
      std::mt19937 rng(3);
      std::normal_distribution<double> n01;
      Eigen::VectorXd params(mp.num_parameters());
      for (Eigen::Index i = 0; i < params.size(); ++i) params(i) = n01(rng);
      if (learned) {
        params(mp.duration_index()) = 0.9;
        params(mp.delay_index()) = 0.25;
      }
      const double T = mp.Duration(params), delay = mp.Delay(params), dt = 0.02;
      const int steps = 90;  // runs past delay + T
      Eigen::MatrixXd psi, dpsi;
      mp.TimeBasis(T, delay, dt, steps, &psi, &dpsi);
      BOOST_TEST_REQUIRE(psi.rows() == steps);
      BOOST_TEST_REQUIRE(psi.cols() == o.basis_per_joint);
      int mismatches = 0, inside = 0;
      for (int k = 0; k < steps; ++k) {
        const double u = k * dt - delay;
        const bool in = u >= 0.0 && u <= T;
        inside += in ? 1 : 0;
        Eigen::VectorXd w, dw;
        mp.WeightBasis(std::min(std::max(u * (1.0 / T), 0.0), 1.0), &w, &dw);
        for (int i = 0; i < o.basis_per_joint; ++i) {
          if (psi(k, i) != w(i)) ++mismatches;
          if (dpsi(k, i) != (in ? (1.0 / T) * dw(i) : 0.0)) ++mismatches;
        }
      }
      BOOST_TEST(mismatches == 0);
      BOOST_TEST(inside > 10);
      BOOST_TEST(inside < steps - 10);
      const Eigen::VectorXd q0 = Eigen::VectorXd::LinSpaced(3, -0.5, 0.4), qd0 = Eigen::VectorXd::Zero(3);
      Eigen::MatrixXd q1, qd1, q2, qd2;
      mp.Trajectory(params, q0, qd0, dt, steps, &q1, &qd1);
      mp.TrajectoryFromBasis(params, psi, dpsi, q0, &q2, &qd2);
      BOOST_TEST((q1.array() == q2.array()).all());
      BOOST_TEST((qd1.array() == qd2.array()).all());
      BOOST_TEST(q1.row(1).norm() > 0.0);
    }
  ProMPOptions o;
  o.num_joints = 2;
  o.basis_per_joint = 4;
  const ProMP mp(o);
  Eigen::MatrixXd psi, dpsi, q, qd;
  BOOST_CHECK_EXCEPTION(mp.TimeBasis(0.0, 0.0, 0.01, 10, &psi, &dpsi), std::invalid_argument,
                        MessageHas({"duration = 0"}));
  BOOST_CHECK_EXCEPTION(mp.TimeBasis(1.0, -0.5, 0.01, 10, &psi, &dpsi), std::invalid_argument,
                        MessageHas({"delay = -0.5"}));
  BOOST_CHECK_EXCEPTION(mp.TimeBasis(1.0, 0.0, 0.01, -1, &psi, &dpsi), std::invalid_argument,
                        MessageHas({"steps = -1"}));
  mp.TimeBasis(1.0, 0.0, 0.01, 10, &psi, &dpsi);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  BOOST_CHECK_EXCEPTION(mp.TrajectoryFromBasis(Eigen::VectorXd::Zero(8), psi.leftCols(3), dpsi, z, &q, &qd),
                        std::invalid_argument, MessageHas({"psi", "basis_per_joint (4)"}));
  BOOST_CHECK_EXCEPTION(mp.TrajectoryFromBasis(Eigen::VectorXd::Zero(5), psi, dpsi, z, &q, &qd), std::invalid_argument,
                        MessageHas({"params.size() = 5"}));
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(prodmp)

namespace {

ProDMPOptions DmpOptions() {
  ProDMPOptions o;
  o.num_joints = 3;
  o.basis_per_joint = 5;
  o.duration = 1.5;
  return o;
}

}  // namespace

BOOST_AUTO_TEST_CASE(meets_the_initial_conditions) {
  for (bool relative : {false, true}) {
    ProDMPOptions o = DmpOptions();
    o.relative_goal = relative;
    const ProDMP dmp(o);
    BOOST_TEST(dmp.num_parameters() == 3 * 5 + 3);
    BOOST_TEST(dmp.goal_index(1) == 16);
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const Eigen::VectorXd q0 = RandomVector(3, 10 * seed), qd0 = RandomVector(3, 10 * seed + 1, 3.0);
      const Eigen::VectorXd params = RandomVector(dmp.num_parameters(), 10 * seed + 2, 2.0);
      Eigen::MatrixXd q, qd;
      dmp.Trajectory(params, q0, qd0, 0.01, 100, &q, &qd);
      BOOST_TEST((q.row(0).transpose() - q0).cwiseAbs().maxCoeff() < 1e-12);
      BOOST_TEST((qd.row(0).transpose() - qd0).cwiseAbs().maxCoeff() < 1e-12);
      BOOST_TEST(q.allFinite());
    }
  }
}

// The closed form solves the DMP: compare with an independent RK4 integration of
//   T^2 q'' = alpha (beta (g - q) - T q') + alpha beta exp(-alpha_phase t/T) sum_i phi_i(t/T) w_i.
BOOST_AUTO_TEST_CASE(solves_the_dmp_ode) {
  ProDMPOptions o = DmpOptions();
  o.num_joints = 1;
  const ProDMP dmp(o);
  ProMPOptions po;
  po.basis_per_joint = o.basis_per_joint;
  po.zero_start = false;
  po.width = o.width;
  const ProMP basis(po);  // the same normalised Gaussians (centres evenly on [0, 1])
  const Eigen::VectorXd params = RandomVector(dmp.num_parameters(), 99, 1.5);
  Eigen::VectorXd q0(1), qd0(1);
  q0 << 0.3;
  qd0 << -0.7;
  const double T = o.duration, alpha = o.alpha, beta = alpha / 4, g = params(dmp.goal_index(0));
  const Eigen::VectorXd w = params.head(o.basis_per_joint);
  auto accel = [&](double t, double y, double v) {
    Eigen::VectorXd phi;
    basis.NormalisedBasis(t / T, &phi, nullptr);
    const double f = alpha * beta * std::exp(-o.alpha_phase * t / T) * phi.dot(w);
    return (alpha * (beta * (g - y) - T * v) + f) / (T * T);
  };
  const double dt = 0.01;
  const int steps = 301;  // 3 s = 2 T: also past the duration
  Eigen::MatrixXd q, qd;
  dmp.Trajectory(params, q0, qd0, dt, steps, &q, &qd);
  double y = q0(0), v = qd0(0), err = 0.0;
  const int sub = 20;
  const double h = dt / sub;
  for (int k = 0; k < steps; ++k) {
    err = std::max(err, std::max(std::abs(q(k, 0) - y), std::abs(qd(k, 0) - v) * T));
    for (int m = 0; m < sub; ++m) {
      const double t = k * dt + m * h;
      const double k1y = v, k1v = accel(t, y, v);
      const double k2y = v + 0.5 * h * k1v, k2v = accel(t + 0.5 * h, y + 0.5 * h * k1y, v + 0.5 * h * k1v);
      const double k3y = v + 0.5 * h * k2v, k3v = accel(t + 0.5 * h, y + 0.5 * h * k2y, v + 0.5 * h * k2v);
      const double k4y = v + h * k3v, k4v = accel(t + h, y + h * k3y, v + h * k3v);
      y += h / 6 * (k1y + 2 * k2y + 2 * k3y + k4y);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
  BOOST_TEST_MESSAGE("ProDMP vs RK4 max error " << err);
  BOOST_TEST(err < 1e-9);
}

BOOST_AUTO_TEST_CASE(velocities_match_finite_differences_and_coarse_grids_agree) {
  const ProDMP dmp(DmpOptions());
  const Eigen::VectorXd params = RandomVector(dmp.num_parameters(), 5, 2.0);
  const Eigen::VectorXd q0 = RandomVector(3, 6), qd0 = RandomVector(3, 7);
  Eigen::MatrixXd q, qd, qc, qdc;
  const double dt = 1e-4;
  dmp.Trajectory(params, q0, qd0, dt, 20001, &q, &qd);
  BOOST_TEST(FiniteDifferenceError(q, qd, dt) < 1e-6);
  // A coarse grid (one sample per 0.25 s, subdivided internally) gives the same values at its times.
  dmp.Trajectory(params, q0, qd0, 0.25, 9, &qc, &qdc);
  for (int k = 0; k < 9; ++k) {
    BOOST_TEST((qc.row(k) - q.row(2500 * k)).cwiseAbs().maxCoeff() < 1e-10);
    BOOST_TEST((qdc.row(k) - qd.row(2500 * k)).cwiseAbs().maxCoeff() < 1e-9);
  }
}

BOOST_AUTO_TEST_CASE(converges_to_the_goal) {
  for (bool learn_goal : {true, false}) {
    ProDMPOptions o = DmpOptions();
    o.learn_goal = learn_goal;
    const ProDMP dmp(o);
    const Eigen::VectorXd params = RandomVector(dmp.num_parameters(), 17, 2.0);
    const Eigen::VectorXd q0 = RandomVector(3, 18), qd0 = RandomVector(3, 19);
    Eigen::MatrixXd q, qd;
    const double dt = 0.01;
    const int steps = static_cast<int>(std::round(8 * o.duration / dt)) + 1;
    dmp.Trajectory(params, q0, qd0, dt, steps, &q, &qd);
    Eigen::VectorXd g(3);
    for (int j = 0; j < 3; ++j) g(j) = dmp.Goal(params, q0, j);
    if (!learn_goal) BOOST_TEST((g - q0).norm() == 0.0);
    // The forcing decays as exp(-alpha_phase t/T) (3 per duration): after 8 T it is below 1e-10.
    BOOST_TEST((q.row(steps - 1).transpose() - g).cwiseAbs().maxCoeff() < 1e-8);
    BOOST_TEST(qd.row(steps - 1).cwiseAbs().maxCoeff() < 1e-7);
    // Without forcing the critically damped system approaches the goal without overshoot from rest.
    Eigen::VectorXd p0 = params;
    p0.head(15).setZero();
    dmp.Trajectory(p0, q0, Eigen::VectorXd::Zero(3), dt, steps, &q, &qd);
    for (int j = 0; j < 3; ++j)
      for (int k = 1; k < steps; ++k) BOOST_TEST(std::abs(q(k, j) - g(j)) <= std::abs(q(k - 1, j) - g(j)) + 1e-15);
  }
}

BOOST_AUTO_TEST_CASE(delay_and_duration) {
  ProDMPOptions o = DmpOptions();
  o.learn_duration = true;
  o.min_duration = 0.45;
  o.max_duration = 1.7;
  o.learn_delay = true;
  const ProDMP dmp(o);
  BOOST_TEST(dmp.num_parameters() == 15 + 3 + 2);
  Eigen::VectorXd params = RandomVector(dmp.num_parameters(), 23);
  params(dmp.duration_index()) = 1.0;
  params(dmp.delay_index()) = 0.105;  // not a multiple of dt
  BOOST_TEST(dmp.ParametersValid(params));
  const Eigen::VectorXd q0 = RandomVector(3, 24), qd0 = Eigen::VectorXd::Zero(3);
  Eigen::MatrixXd q, qd, q_ref, qd_ref;
  dmp.Trajectory(params, q0, qd0, 0.005, 400, &q, &qd);
  for (int k = 0; k <= 20; ++k) BOOST_TEST((q.row(k).transpose() - q0).cwiseAbs().maxCoeff() == 0.0);
  // The delayed trajectory is the undelayed one shifted by the delay (0.105 = 21 steps of 0.005).
  Eigen::VectorXd p2 = params;
  p2(dmp.delay_index()) = 0.0;
  dmp.Trajectory(p2, q0, qd0, 0.005, 400, &q_ref, &qd_ref);
  for (int k = 21; k < 400; ++k) BOOST_TEST((q.row(k) - q_ref.row(k - 21)).cwiseAbs().maxCoeff() < 1e-12);
  params(dmp.duration_index()) = 1.75;
  std::string why;
  BOOST_TEST(!dmp.ParametersValid(params, &why));
  BOOST_TEST(why.find("duration = 1.75") != std::string::npos, why);
  params(dmp.duration_index()) = -1.0;
  BOOST_CHECK_EXCEPTION(dmp.Trajectory(params, q0, qd0, 0.01, 10, &q, &qd), std::invalid_argument,
                        MessageHas({"duration = -1"}));
}

// Di-SkilL's ProDMP: Gaussians on the canonical phase, every basis scaled to a peak of one.
BOOST_AUTO_TEST_CASE(auto_scaled_canonical_phase_basis) {
  ProDMPOptions o = DmpOptions();
  o.alpha = 10.0;
  o.relative_goal = true;
  o.canonical_phase_basis = true;
  o.auto_scale_basis = true;
  o.weight_scale = 0.3;
  o.goal_scale = 0.3;
  const ProDMP dmp(o);
  BOOST_TEST(dmp.goal_factor() == 0.3 / (1.0 - 26.0 * std::exp(-25.0)), boost::test_tools::tolerance(1e-15));
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(3), qd0 = Eigen::VectorXd::Zero(3);
  const double dt = 0.001;
  const int steps = static_cast<int>(5 * o.duration / dt) + 1;
  Eigen::MatrixXd q, qd;
  for (int i = 0; i < 5; ++i) {
    // A unit weight from rest (the goal at the start): its response peaks at weight_scale.
    Eigen::VectorXd p = Eigen::VectorXd::Zero(dmp.num_parameters());
    p(dmp.weight_index(1, i)) = 1.0;
    dmp.Trajectory(p, q0, qd0, dt, steps, &q, &qd);
    // The test's own grid (ds = 1/1500) can only miss the peak from below, by ~1e-6 relative.
    BOOST_TEST(q.col(1).maxCoeff() <= 0.3 * (1 + 1e-9));
    BOOST_TEST(q.col(1).maxCoeff() == 0.3, boost::test_tools::tolerance(2e-6));
    BOOST_TEST(q.col(0).cwiseAbs().maxCoeff() == 0.0);
    // The Gaussians sit on the canonical phase: the earliest basis peaks first, the last latest.
    Eigen::Index at = 0;
    q.col(1).maxCoeff(&at);
    if (i > 0) {
      Eigen::VectorXd pp = Eigen::VectorXd::Zero(dmp.num_parameters());
      pp(dmp.weight_index(1, i - 1)) = 1.0;
      Eigen::MatrixXd q2, qd2;
      dmp.Trajectory(pp, q0, qd0, dt, steps, &q2, &qd2);
      Eigen::Index before = 0;
      q2.col(1).maxCoeff(&before);
      BOOST_TEST(before < at);
    }
  }
  // A relative goal g: the joint converges to q0 + 0.3 g / (1 - 26 e^-25).
  Eigen::VectorXd p = Eigen::VectorXd::Zero(dmp.num_parameters());
  p(dmp.goal_index(2)) = 2.0;
  const Eigen::VectorXd start = Eigen::Vector3d(0.1, -0.2, 0.5);
  dmp.Trajectory(p, start, qd0, dt, steps, &q, &qd);
  BOOST_TEST(q(steps - 1, 2) == 0.5 + 2.0 * dmp.goal_factor(), boost::test_tools::tolerance(1e-9));
  BOOST_TEST(q(steps - 1, 0) == 0.1, boost::test_tools::tolerance(1e-9));
  // Velocities are the time derivative of the positions.
  p = RandomVector(dmp.num_parameters(), 7, 1.0);
  dmp.Trajectory(p, start, qd0, dt, steps, &q, &qd);
  for (int k = 100; k < 1500; k += 97) {
    const double fd = (q(k + 1, 0) - q(k - 1, 0)) / (2 * dt);
    BOOST_TEST(qd(k, 0) == fd, boost::test_tools::tolerance(1e-4));
  }
  // Without the options the basis and the factors are the previous ones.
  const ProDMP plain(DmpOptions());
  BOOST_TEST(plain.goal_factor() == 1.0);
  BOOST_TEST(plain.weight_factors().isConstant(1.0));
  ProDMPOptions bad = DmpOptions();
  bad.canonical_phase_basis = true;
  bad.alpha_phase = 0.0;
  BOOST_CHECK_EXCEPTION(ProDMP{bad}, std::invalid_argument, (MessageHas{"alpha_phase"}));
  bad = DmpOptions();
  bad.goal_scale = -1.0;
  BOOST_CHECK_EXCEPTION(ProDMP{bad}, std::invalid_argument, (MessageHas{"goal_scale"}));
}

BOOST_AUTO_TEST_SUITE_END()
