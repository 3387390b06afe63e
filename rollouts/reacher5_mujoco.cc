// The 5-link reacher tasks (rollouts/reacher5.h) on MuJoCo.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "moeps/rollouts/reacher5.h"
#include "moeps/models/linalg.h"
#include "moeps/common/check.h"
#include "moeps_config/mjcf_reacher5.h"

namespace moeps {

namespace {

constexpr double kPi = 3.141592653589793238462643383279;
constexpr int kJoints = 5;

}  // namespace

// ------------------------------------------------------------------------------------------------ worker
class Reacher5Worker final : public TaskWorker {
 public:
  explicit Reacher5Worker(const Reacher5& task) : task_(task), env_(task.model_, EnvOptions(task)) {}

  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out) override {
    MOEPS_REQUIRE(out != nullptr, "out", "null", "must point to a TaskOutcome");
    task_.RequireBatch(contexts, theta);
    const Eigen::Index n = contexts.rows();
    out->Resize(n);
    for (Eigen::Index r = 0; r < n; ++r) Row(contexts(r, 0), contexts(r, 1), theta.row(r).transpose(), out, r);
  }

 private:
  static MujocoEnvOptions EnvOptions(const Reacher5& task) {
    MujocoEnvOptions o;
    o.max_velocity = task.options_.max_velocity;
    return o;
  }

  void Row(double gx, double gy, const Eigen::VectorXd& theta, TaskOutcome* out, Eigen::Index r) {
    const Reacher5Options& o = task_.options_;
    const double region_dist = task_.DistanceToRegion(gx, gy);
    const double outside = o.outside_factor * region_dist * region_dist;
    out->context_valid[r] = region_dist == 0.0 ? 1 : 0;
    out->collision[r] = 0;

    // Start posture (also what the rejected/unstable rows report as their distance).
    env_.Reset();
    for (int j = 0; j < kJoints; ++j) env_.raw_data()->qpos[task_.motors_[j].qpos_adr] = task_.q0_[j];
    env_.SetMocapPosition(task_.goal_mocap_, Eigen::Vector3d(gx, gy, 0.0));
    env_.UpdateKinematics();
    const Eigen::Vector3d start_tip = env_.SitePosition(task_.tip_site_);
    const double start_dist = std::hypot(start_tip.x() - gx, start_tip.y() - gy);

    task_.DesiredTrajectory(theta, &q_des_, &qd_des_);
    double violation = 0.0;
    if (o.reject_invalid_trajectories && !task_.TrajectoryValid(q_des_, &violation)) {
      out->reward[r] = -(o.invalid_punishment + o.violation_slope * violation) - outside;
      out->distance[r] = start_dist;
      out->simulated[r] = 0;
      return;
    }

    const int T = o.steps;
    // First step that carries task information (tip distance) and the weights of the reward terms.
    int info_from = T - 1;
    double w_dist = 200.0, w_vel_info = 10.0, w_vel_other = 0.0;
    // clang-format off
    switch (o.reward) {
      case Reacher5Reward::kSparse: info_from = T - 1; w_dist = 200.0; w_vel_info = 10.0; w_vel_other = 0.0; break;
      case Reacher5Reward::kEq15: info_from = 0; w_dist = 1.0; w_vel_info = 0.0; w_vel_other = 0.0; break;
      case Reacher5Reward::kEq16: info_from = T - 10; w_dist = 1.0; w_vel_info = 0.0; w_vel_other = 0.0; break;
      case Reacher5Reward::kEq17: info_from = T - 2; w_dist = 500.0; w_vel_info = 1000.0; w_vel_other = 1.0; break;
    }
    // clang-format on
    double reward = 0.0, dist = start_dist;
    const mjData* data = env_.raw_data();
    const bool before = o.final_terms_before_last_action;
    for (int k = 0; k < T; ++k) {
      if (before && k == T - 1) {
        // fancy_gym's order: the last step's reward reads the state after T - 1 actions.
        double v2 = 0.0;
        for (int j = 0; j < kJoints; ++j) {
          const double v = data->qvel[task_.motors_[j].dof_adr];
          v2 += v * v;
        }
        reward -= w_vel_info * v2;
        env_.UpdateKinematics();
        const Eigen::Vector3d tip = env_.SitePosition(task_.tip_site_);
        dist = std::hypot(tip.x() - gx, tip.y() - gy);
        reward -= w_dist * dist;
      }
      const SimStatus st = env_.StepPd(*task_.pd_, task_.motors_, q_des_.row(k + 1).transpose(),
                                       qd_des_.row(k + 1).transpose(), o.frame_skip, &ctrl_);
      if (st != SimStatus::kOk) {
        out->reward[r] = -o.unstable_punishment - outside;
        out->distance[r] = start_dist;
        out->unstable[r] = 1;
        return;
      }
      reward -= ctrl_.squaredNorm();
      if (before && k == T - 1) break;
      const bool info = k >= info_from;
      const double wv = info ? w_vel_info : w_vel_other;
      if (wv != 0.0) {
        double v2 = 0.0;
        for (int j = 0; j < kJoints; ++j) {
          const double v = data->qvel[task_.motors_[j].dof_adr];
          v2 += v * v;
        }
        reward -= wv * v2;
      }
      if (info || k == T - 1) {
        env_.UpdateKinematics();  // the tip after this step (MuJoCo's poses are from before the integration)
        const Eigen::Vector3d tip = env_.SitePosition(task_.tip_site_);
        dist = std::hypot(tip.x() - gx, tip.y() - gy);
        if (info) reward -= w_dist * dist;
      }
    }
    if (!std::isfinite(reward)) {  // cannot happen with the velocity bound; never let it through
      out->reward[r] = -o.unstable_punishment - outside;
      out->distance[r] = start_dist;
      out->unstable[r] = 1;
      return;
    }
    out->reward[r] = reward - outside;
    out->distance[r] = dist;
  }

  const Reacher5& task_;
  MujocoEnv env_;
  Eigen::MatrixXd q_des_, qd_des_;
  Eigen::VectorXd ctrl_;
};

// --------------------------------------------------------------------------------------------------- task
Reacher5::Reacher5(Reacher5Options options) : options_(std::move(options)), lower_(2), upper_(2) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("Reacher5Options: " + why);
  const double R = options_.reach;
  if (options_.goals == Reacher5Goals::kFullDisk) lower_ << -R, -R;
  else lower_ << 0.0, -R;
  upper_ << R, R;

  std::string text = options_.mjcf.empty() ? std::string(mjcf::reacher5) : options_.mjcf;
  if (options_.only_last_joint_limited) {
    for (int j = 1; j <= 3; ++j) {
      const std::string limited = "<joint name=\"joint" + std::to_string(j) + "\" range=\"-3 3\"/>";
      const std::size_t at = text.find(limited);
      MOEPS_REQUIRE(at != std::string::npos, "only_last_joint_limited", "true",
                    "needs the model's '" + limited + "' to remove its range");
      text.replace(at, limited.size(), "<joint name=\"joint" + std::to_string(j) + "\" limited=\"false\"/>");
    }
  }
  model_ = options_.mjcf.empty() && !options_.only_last_joint_limited
               ? MujocoModel::FromString(mjcf::reacher5, "reacher5.xml")
               : MujocoModel::FromString(text, "reacher5_custom.xml");
  const MujocoModel& m = *model_;
  control_dt_ = m.timestep() * options_.frame_skip;
  MOEPS_REQUIRE(m.nu() == kJoints, "model nu", m.nu(), "must be 5 (one motor per joint)");
  const std::vector<MujocoModel::JointMotor> all = m.JointMotors();
  motors_.resize(kJoints);
  joint_lower_.resize(kJoints);
  joint_upper_.resize(kJoints);
  joint_limited_.resize(kJoints);
  for (int j = 0; j < kJoints; ++j) {
    const int id = m.JointId("joint" + std::to_string(j));
    bool found = false;
    for (const auto& mo : all)
      if (mo.joint == id) {
        motors_[j] = mo;
        found = true;
      }
    MOEPS_REQUIRE(found, "joint" + std::to_string(j), "unactuated", "must be driven by a motor");
    joint_limited_[j] = m.JointLimited(id) ? 1 : 0;
    const Eigen::Vector2d range = m.JointRange(id);
    joint_lower_[j] = joint_limited_[j] ? range[0] : -std::numeric_limits<double>::infinity();
    joint_upper_[j] = joint_limited_[j] ? range[1] : std::numeric_limits<double>::infinity();
  }
  tip_site_ = m.SiteId("tip");
  goal_mocap_ = m.MocapId(m.BodyId("goal"));
  MOEPS_REQUIRE(goal_mocap_ >= 0, "body 'goal'", "not mocap", "must be a mocap body");

  q0_ = Eigen::VectorXd::Zero(kJoints);
  qd0_ = Eigen::VectorXd::Zero(kJoints);
  if (options_.start_left) q0_[0] = kPi;

  if (options_.primitive == Reacher5Primitive::kProMP) {
    ProMPOptions po;
    po.num_joints = kJoints;
    po.basis_per_joint = options_.basis_per_joint;
    po.zero_start = true;
    po.duration = control_dt() * options_.steps;
    promp_ = std::make_unique<ProMP>(po);
    // Duration and delay are fixed, so the basis on the control grid is the same for every episode.
    promp_->TimeBasis(po.duration, po.delay, control_dt(), options_.steps + 1, &psi_, &dpsi_);
  } else {
    ProDMPOptions po;
    po.num_joints = kJoints;
    po.basis_per_joint = options_.basis_per_joint;
    po.alpha = options_.dmp_alpha;
    po.alpha_phase = 3.0;
    po.learn_goal = true;
    po.relative_goal = true;
    po.weight_scale = options_.dmp_weight_scale;
    po.goal_scale = options_.dmp_goal_scale;
    po.canonical_phase_basis = true;
    po.auto_scale_basis = true;
    po.duration = options_.dmp_duration;
    dmp_ = std::make_unique<ProDMP>(po);
    // Fixed timing and start: the trajectory is affine in theta, so it is the offset (theta = 0) plus the
    // responses to unit parameters, computed once.
    const int rows = options_.steps + 1, d = dmp_->num_parameters();
    Eigen::MatrixXd q, qd;
    auto stack = [rows](const Eigen::MatrixXd& m, Eigen::Ref<Eigen::VectorXd> v) {
      for (int k = 0; k < rows; ++k)
        for (int j = 0; j < kJoints; ++j) v(k * kJoints + j) = m(k, j);
    };
    Eigen::VectorXd theta = Eigen::VectorXd::Zero(d);
    dmp_->Trajectory(theta, q0_, qd0_, control_dt(), rows, &q, &qd);
    q_offset_.resize(rows * kJoints);
    qd_offset_.resize(rows * kJoints);
    stack(q, q_offset_);
    stack(qd, qd_offset_);
    q_basis_.resize(rows * kJoints, d);
    qd_basis_.resize(rows * kJoints, d);
    Eigen::VectorXd column(rows * kJoints);
    for (int p = 0; p < d; ++p) {
      theta.setZero();
      theta(p) = 1.0;
      dmp_->Trajectory(theta, q0_, qd0_, control_dt(), rows, &q, &qd);
      stack(q, column);
      q_basis_.col(p) = column - q_offset_;
      stack(qd, column);
      qd_basis_.col(p) = column - qd_offset_;
    }
  }

  PdOptions pd;
  pd.kp = Eigen::VectorXd::Constant(kJoints, options_.kp);
  pd.kd = Eigen::VectorXd::Constant(kJoints, options_.kd);
  pd.tau_lower.resize(kJoints);
  pd.tau_upper.resize(kJoints);
  for (int j = 0; j < kJoints; ++j) {
    const double a = motors_[j].gear * motors_[j].ctrl_lower, b = motors_[j].gear * motors_[j].ctrl_upper;
    pd.tau_lower[j] = std::min(a, b);
    pd.tau_upper[j] = std::max(a, b);
  }
  pd.gravity_compensation = options_.gravity_compensation;
  pd_ = std::make_unique<PdController>(pd);
}

void Reacher5::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                        const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) const {
  Reacher5Worker worker(*this);
  worker.Evaluate(contexts, theta, out);
}

std::unique_ptr<TaskWorker> Reacher5::MakeWorker() const { return std::make_unique<Reacher5Worker>(*this); }

double Reacher5::BareLoop(const Eigen::Ref<const Eigen::MatrixXd>& theta, double* checksum) const {
  MOEPS_REQUIRE(theta.cols() == parameter_dim(), "theta", ShapeString(theta.rows(), theta.cols()),
                "must have " + std::to_string(parameter_dim()) + " columns");
  RequireFinite("theta", theta);
  const Eigen::Index n = theta.rows();
  std::vector<Eigen::MatrixXd> qdes(n), qddes(n);
  for (Eigen::Index r = 0; r < n; ++r) DesiredTrajectory(theta.row(r).transpose(), &qdes[r], &qddes[r]);
  const mjModel* m = model_->raw();
  mjData* d = mj_makeData(m);
  const int T = options_.steps, skip = options_.frame_skip;
  const double kp = options_.kp, kd = options_.kd;
  int qa[kJoints], da[kJoints], act[kJoints];
  double gear[kJoints], lo[kJoints], hi[kJoints];
  for (int j = 0; j < kJoints; ++j) {
    qa[j] = motors_[j].qpos_adr;
    da[j] = motors_[j].dof_adr;
    act[j] = motors_[j].actuator;
    gear[j] = motors_[j].gear;
    lo[j] = motors_[j].ctrl_lower;
    hi[j] = motors_[j].ctrl_upper;
  }
  double sum = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (Eigen::Index e = 0; e < n; ++e) {
    const Eigen::MatrixXd& q = qdes[e];
    const Eigen::MatrixXd& qd = qddes[e];
    mj_resetData(m, d);
    for (int j = 0; j < kJoints; ++j) d->qpos[qa[j]] = q0_[j];
    for (int k = 0; k < T; ++k) {
      for (int j = 0; j < kJoints; ++j) {
        const double t =
            kp * (q(k + 1, j) - d->qpos[qa[j]]) + kd * (qd(k + 1, j) - d->qvel[da[j]]) + d->qfrc_bias[da[j]];
        double c = t / gear[j];
        c = c < lo[j] ? lo[j] : (c > hi[j] ? hi[j] : c);
        d->ctrl[act[j]] = c;
      }
      for (int s = 0; s < skip; ++s) mj_step(m, d);
    }
    sum += d->qpos[qa[kJoints - 1]];
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  mj_deleteData(d);
  if (checksum) *checksum = sum;
  return seconds;
}

}  // namespace moeps
