// The MuJoCo-independent parts of Di-SkilL's table tennis (rollouts/table_tennis_fg.h): options, the context
// region, the trajectory and its validity. The simulation is in table_tennis_fg_mujoco.cc (no_mujoco.cc
// without MuJoCo).
#include "moeps/rollouts/table_tennis_fg.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"

namespace moeps {

namespace {
constexpr int kJoints = 7;
constexpr int kBasis = 3;
constexpr double kMinTau = 0.56, kMaxTau = 1.5, kMinDelay = 0.05, kMaxDelay = 0.6;
constexpr double kGravity = 9.81, kBallVz = 0.5, kServeSpeed4d = 2.5;
constexpr double kBallZ = 1.85;  // world height of the serve (fancy_gym's slide at 1.75 plus the body offset 0.1)
constexpr double kTableZ = 0.77;
}  // namespace

bool TableTennisFgOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& field, double value, const std::string& rule) {
    if (why) *why = FieldMessage(field, value, rule);
    return false;
  };
  if (name.empty()) {
    if (why) *why = "name = '': must not be empty";
    return false;
  }
  if (max_steps < 1 || max_steps > 100000) return fail("max_steps", max_steps, "must be in [1, 100000]");
  if (!(std::isfinite(success_distance) && success_distance > 0))
    return fail("success_distance", success_distance, "must be finite and > 0");
  if (why) why->clear();
  return true;
}

TableTennisFg::~TableTennisFg() = default;

Eigen::Vector3d TableTennisFg::BallStart(const Eigen::Ref<const Eigen::VectorXd>& c) const {
  return {c[0], c[1], kBallZ};
}

Eigen::Vector3d TableTennisFg::BallVelocity(const Eigen::Ref<const Eigen::VectorXd>& c) const {
  return {options_.five_d ? c[2] : kServeSpeed4d, 0.0, kBallVz};
}

Eigen::Vector2d TableTennisFg::Goal(const Eigen::Ref<const Eigen::VectorXd>& c) const {
  const int g = options_.five_d ? 3 : 2;
  return {c[g], c[g + 1]};
}

bool TableTennisFg::ContextInRegion(const Eigen::Ref<const Eigen::VectorXd>& c) const {
  MOEPS_REQUIRE(c.size() == context_dim(), "context.size()", c.size(), "must be " + std::to_string(context_dim()));
  if (!InContextBox(c)) return false;
  const double vx = BallVelocity(c).x(), h = kBallZ - kTableZ;
  const double a = kBallVz / kGravity, b = a * a;
  const double t_net = a + std::sqrt(b + 2.0 * (h - 0.1) / kGravity);
  const double t_land = a + std::sqrt(b + 2.0 * h / kGravity);
  return vx >= 0.0 && c[0] + vx * t_net >= 0.05 && c[0] + vx * t_land <= 1.1 && std::abs(c[1]) <= 0.6;
}

Eigen::VectorXi TableTennisFg::Success(const TaskOutcome& outcome) const { return outcome.success; }

std::string TableTennisFg::SuccessDescription() const {
  return "returned: the first contact after the hit is the table, on the opponent's half, within 0.2 m of the goal";
}

void TableTennisFg::DesiredTrajectory(const Eigen::Ref<const Eigen::VectorXd>& theta, Eigen::MatrixXd* q,
                                      Eigen::MatrixXd* qd) const {
  MOEPS_REQUIRE(theta.size() == 23, "theta.size()", theta.size(), "must be 23 (tau, delay, 21 weights)");
  // Our ProDMP's layout: the weights, then the duration, then the delay.
  Eigen::VectorXd p(23);
  p.head(21) = theta.tail(21);
  p(21) = std::clamp(theta(0), kMinTau, kMaxTau);
  p(22) = std::clamp(theta(1), kMinDelay, kMaxDelay);
  const Eigen::VectorXd q0 = TableTennis::StartPosture();
  Eigen::MatrixXd qa, qda;
  dmp_->Trajectory(p, q0, Eigen::VectorXd::Zero(kJoints), kControlDt, options_.max_steps + 1, &qa, &qda);
  *q = qa.bottomRows(options_.max_steps);  // t = dt .. max_steps dt
  *qd = qda.bottomRows(options_.max_steps);
}

bool TableTennisFg::PreCheck(const Eigen::Ref<const Eigen::VectorXd>& theta, double* punishment, Eigen::MatrixXd* q,
                             Eigen::MatrixXd* qd) const {
  DesiredTrajectory(theta, q, qd);
  const double tau_excess = std::max(0.0, theta(0) - kMaxTau) + std::max(0.0, kMinTau - theta(0));
  const double delay_excess = std::max(0.0, theta(1) - kMaxDelay) + std::max(0.0, kMinDelay - theta(1));
  const Eigen::Matrix<double, 7, 1>& lo = TableTennis::ClipLow();
  const Eigen::Matrix<double, 7, 1>& hi = TableTennis::ClipHigh();
  double over = 0.0, under = 0.0;
  bool outside = false;
  for (Eigen::Index k = 0; k < q->rows(); ++k)
    for (int j = 0; j < kJoints; ++j) {
      const double v = (*q)(k, j);
      if (v > hi[j]) over += v - hi[j], outside = true;
      if (v < lo[j]) under += lo[j] - v, outside = true;
    }
  const double entries = static_cast<double>(q->size());
  if (tau_excess == 0.0 && delay_excess == 0.0 && !outside) return true;
  if (punishment) *punishment = -(3.0 * tau_excess + 3.0 * delay_excess + over / entries + under / entries);
  return false;
}

// The primitive (shared by the MuJoCo constructor and the stub).
std::unique_ptr<ProDMP> MakeTableTennisFgPrimitive() {
  ProDMPOptions o;
  o.num_joints = kJoints;
  o.basis_per_joint = kBasis;
  o.alpha = 25.0;
  o.alpha_phase = 3.0;
  o.learn_goal = false;
  o.weight_scale = 0.7;
  o.canonical_phase_basis = true;
  o.auto_scale_basis = true;
  o.learn_duration = true;
  o.min_duration = kMinTau;
  o.max_duration = kMaxTau;
  o.learn_delay = true;
  o.min_delay = kMinDelay;
  o.max_delay = kMaxDelay;
  return std::make_unique<ProDMP>(o);
}

}  // namespace moeps
