// The MuJoCo-independent parts of the 5-link reacher (rollouts/reacher5.h): options, the goal region, the
// desired trajectory and its validity. The simulation is in reacher5_mujoco.cc (no_mujoco.cc without MuJoCo).
#include "moeps/rollouts/reacher5.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "moeps/common/check.h"

namespace moeps {

namespace {
constexpr int kJoints = 5;

std::string Shape(Eigen::Index r, Eigen::Index c) {
  std::ostringstream os;
  os << r << " x " << c;
  return os.str();
}
}  // namespace

const char* Reacher5RewardName(Reacher5Reward r) {
  switch (r) {
    case Reacher5Reward::kSparse: return "sparse";
    case Reacher5Reward::kEq15: return "eq15";
    case Reacher5Reward::kEq16: return "eq16";
    case Reacher5Reward::kEq17: return "eq17";
  }
  return "?";
}

// ------------------------------------------------------------------------------------------------ options
bool Reacher5Options::IsValid(std::string* why) const {
  auto fail = [&](const std::string& field, double value, const std::string& rule) {
    if (why) *why = FieldMessage(field, value, rule);
    return false;
  };
  if (name.empty()) {
    if (why) *why = "name = '': must not be empty";
    return false;
  }
  if (!(std::isfinite(reach) && reach > 0)) return fail("reach", reach, "must be finite and > 0");
  if (steps < 10) return fail("steps", steps, "must be >= 10");
  if (frame_skip < 1) return fail("frame_skip", frame_skip, "must be >= 1");
  if (basis_per_joint < 1 || basis_per_joint > 60)
    return fail("basis_per_joint", basis_per_joint, "must be in [1, 60]");
  if (!(std::isfinite(kp) && kp >= 0)) return fail("kp", kp, "must be finite and >= 0");
  if (!(std::isfinite(kd) && kd >= 0)) return fail("kd", kd, "must be finite and >= 0");
  if (!(std::isfinite(outside_factor) && outside_factor >= 0))
    return fail("outside_factor", outside_factor, "must be finite and >= 0");
  if (!(std::isfinite(invalid_punishment) && invalid_punishment >= 0))
    return fail("invalid_punishment", invalid_punishment, "must be finite and >= 0");
  if (!(std::isfinite(violation_slope) && violation_slope >= 0))
    return fail("violation_slope", violation_slope, "must be finite and >= 0");
  if (!(std::isfinite(unstable_punishment) && unstable_punishment >= 0))
    return fail("unstable_punishment", unstable_punishment, "must be finite and >= 0");
  if (!(max_velocity > 0)) return fail("max_velocity", max_velocity, "must be > 0");
  if (!(std::isfinite(success_distance) && success_distance > 0))
    return fail("success_distance", success_distance, "must be finite and > 0");
  if (final_terms_before_last_action && reward != Reacher5Reward::kSparse) {
    if (why)
      *why = std::string("final_terms_before_last_action = true: needs the sparse reward, not ") +
             Reacher5RewardName(reward);
    return false;
  }
  if (primitive == Reacher5Primitive::kProDMP) {
    if (!(std::isfinite(dmp_duration) && dmp_duration > 0))
      return fail("dmp_duration", dmp_duration, "must be finite and > 0");
    if (!(std::isfinite(dmp_alpha) && dmp_alpha > 0)) return fail("dmp_alpha", dmp_alpha, "must be finite and > 0");
    if (!(std::isfinite(dmp_weight_scale) && dmp_weight_scale > 0))
      return fail("dmp_weight_scale", dmp_weight_scale, "must be finite and > 0");
    if (!(std::isfinite(dmp_goal_scale) && dmp_goal_scale > 0))
      return fail("dmp_goal_scale", dmp_goal_scale, "must be finite and > 0");
  }
  if (why) why->clear();
  return true;
}

Reacher5Options Reacher5SparseOptions() { return Reacher5Options(); }

Reacher5Options Reacher5DiskillOptions() {
  Reacher5Options o;
  o.name = "reacher5-diskill";
  o.primitive = Reacher5Primitive::kProDMP;
  o.kp = 200.0;  // Kp = 1 and Kd = 0.1 on the normalised action, times the motors' gear 200
  o.kd = 20.0;
  o.gravity_compensation = false;
  o.reject_invalid_trajectories = false;
  o.only_last_joint_limited = true;
  o.final_terms_before_last_action = true;
  return o;
}

Reacher5Options Reacher5SvslOptions(Reacher5Reward reward) {
  MOEPS_REQUIRE(reward != Reacher5Reward::kSparse, "reward", Reacher5RewardName(reward),
                "must be eq15, eq16 or eq17 for the SVSL variant");
  Reacher5Options o;
  o.reward = reward;
  o.goals = Reacher5Goals::kRightHalfDisk;
  o.start_left = true;
  o.outside_factor = reward == Reacher5Reward::kEq17 ? 50000.0 : 1000.0;
  o.name =
      reward == Reacher5Reward::kEq17 ? "reacher5-svsl" : std::string("reacher5-svsl-") + Reacher5RewardName(reward);
  return o;
}

Reacher5::~Reacher5() = default;

int Reacher5::parameter_dim() const {
  return options_.primitive == Reacher5Primitive::kProDMP ? kJoints * (options_.basis_per_joint + 1)
                                                          : kJoints * options_.basis_per_joint;
}

const MovementPrimitive& Reacher5::primitive() const {
  if (dmp_) return *dmp_;
  return *promp_;
}

bool Reacher5::InContextRegion(const Eigen::Ref<const Eigen::VectorXd>& c) const {
  MOEPS_REQUIRE(c.size() == 2, "context.size()", c.size(), "must be 2 (goal x, y)");
  if (!c.allFinite()) return false;
  return DistanceToRegion(c[0], c[1]) == 0.0;
}

double Reacher5::DistanceToRegion(double x, double y) const {
  const double R = options_.reach;
  if (options_.goals == Reacher5Goals::kRightHalfDisk && x < 0.0) {
    // The nearest point of the half-disk lies on its flat edge {x = 0, |y| <= R}.
    const double ey = std::fabs(y) > R ? std::fabs(y) - R : 0.0;
    return std::hypot(x, ey);
  }
  const double r = std::hypot(x, y);
  return r > R ? r - R : 0.0;
}

void Reacher5::DesiredTrajectory(const Eigen::Ref<const Eigen::VectorXd>& theta, Eigen::MatrixXd* q,
                                 Eigen::MatrixXd* qd) const {
  if (dmp_) {
    MOEPS_REQUIRE(theta.size() == parameter_dim(), "theta.size()", theta.size(),
                  "must be " + std::to_string(parameter_dim()));
    const int rows = options_.steps + 1;
    q->resize(rows, kJoints);
    qd->resize(rows, kJoints);
    // The stacked vectors are step-major (k * 5 + j); q and qd are column-major.
    const Eigen::VectorXd qv = q_offset_ + q_basis_ * theta, qdv = qd_offset_ + qd_basis_ * theta;
    for (int k = 0; k < rows; ++k)
      for (int j = 0; j < kJoints; ++j) {
        (*q)(k, j) = qv(k * kJoints + j);
        (*qd)(k, j) = qdv(k * kJoints + j);
      }
    return;
  }
  // = promp_->Trajectory(theta, q0_, qd0_, control_dt(), options_.steps + 1, q, qd), without recomputing the basis
  promp_->TrajectoryFromBasis(theta, psi_, dpsi_, q0_, q, qd);
}

bool Reacher5::TrajectoryValid(const Eigen::Ref<const Eigen::MatrixXd>& q, double* violation) const {
  MOEPS_REQUIRE(q.cols() == kJoints, "q", Shape(q.rows(), q.cols()), "must have 5 columns");
  double v = 0.0;
  for (int j = 0; j < kJoints; ++j) {
    if (!joint_limited_[j]) continue;
    const double over = q.col(j).maxCoeff() - joint_upper_[j];
    const double under = joint_lower_[j] - q.col(j).minCoeff();
    v += std::max(0.0, std::max(over, under));
  }
  if (violation) *violation = v;
  return v == 0.0;
}

std::unique_ptr<Task> MakeReacher5(const Reacher5Options& options) { return std::make_unique<Reacher5>(options); }

}  // namespace moeps
