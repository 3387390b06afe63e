// Tests of the simulation layer: the MuJoCo wrapper (rollouts/mujoco_env.h), PD tracking with gravity
// compensation (rollouts/pd_control.h) and the 5-link reacher tasks (rollouts/reacher5.h).
#define BOOST_TEST_MODULE mujoco
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <ostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "moeps/rollouts/mujoco_env.h"
#include "moeps/rollouts/pd_control.h"
#include "moeps/rollouts/reacher5.h"
#include "moeps/rollouts/task.h"
#include "moeps_config/config.h"
#include "test_util.h"

#if MOEPS_HAVE_MUJOCO
#include <mujoco/mujoco.h>

#include "moeps_config/mjcf_reacher5.h"
#endif

// Boost.Test prints compared values.
namespace moeps {
inline std::ostream& operator<<(std::ostream& os, SimStatus s) { return os << SimStatusName(s); }
inline std::ostream& operator<<(std::ostream& os, Reacher5Reward r) { return os << Reacher5RewardName(r); }
}  // namespace moeps

using moeps::MujocoEnv;
using moeps::MujocoModel;
using moeps::PdController;
using moeps::PdOptions;
using moeps::Reacher5;
using moeps::Reacher5Options;
using moeps::Reacher5Reward;
using moeps::SimStatus;
using moeps::TaskOutcome;
using moeps_test::MessageHas;

namespace {

const double kPi = std::acos(-1.0);

PdOptions Gains(int n, double kp, double kd, double limit) {
  PdOptions o;
  o.kp = Eigen::VectorXd::Constant(n, kp);
  o.kd = Eigen::VectorXd::Constant(n, kd);
  o.tau_lower = Eigen::VectorXd::Constant(n, -limit);
  o.tau_upper = Eigen::VectorXd::Constant(n, limit);
  return o;
}

}  // namespace

// ------------------------------------------------------------------------------------ PD law (no MuJoCo)
BOOST_AUTO_TEST_SUITE(pd_control)

BOOST_AUTO_TEST_CASE(law_and_clipping) {
  PdOptions o = Gains(3, 10.0, 2.0, 5.0);
  const PdController pd(o);
  Eigen::VectorXd q_des(3), qd_des(3), q(3), qd(3), bias(3), tau;
  q_des << 0.1, 1.0, -1.0;
  qd_des << 0.0, 0.0, 0.0;
  q << 0.0, 0.0, 0.0;
  qd << 0.5, 0.0, 0.0;
  bias << 0.3, 0.0, -0.5;
  pd.Torque(q_des, qd_des, q, qd, bias, &tau);
  BOOST_TEST(tau[0] == 10.0 * 0.1 + 2.0 * (-0.5) + 0.3, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(tau[1] == 5.0);   // 10 clipped to the upper limit
  BOOST_TEST(tau[2] == -5.0);  // -10.5 clipped to the lower limit
  o.gravity_compensation = false;
  const PdController no_comp(o);
  no_comp.Torque(q_des, qd_des, q, qd, bias, &tau);
  BOOST_TEST(tau[0] == 10.0 * 0.1 + 2.0 * (-0.5), boost::test_tools::tolerance(1e-15));
}

BOOST_AUTO_TEST_CASE(invalid_options_name_the_field) {
  PdOptions o = Gains(2, 1.0, 1.0, 1.0);
  o.kd.resize(3);
  BOOST_CHECK_EXCEPTION(PdController{o}, std::invalid_argument, (MessageHas{"kd.size()"}));
  o = Gains(2, 1.0, 1.0, 1.0);
  o.kp[1] = -1.0;
  BOOST_CHECK_EXCEPTION(PdController{o}, std::invalid_argument, (MessageHas{"kp(1)", ">= 0"}));
  o = Gains(2, 1.0, 1.0, 1.0);
  o.tau_lower[0] = 2.0;
  BOOST_CHECK_EXCEPTION(PdController{o}, std::invalid_argument, (MessageHas{"tau_lower(0)"}));
}

BOOST_AUTO_TEST_SUITE_END()

#if !MOEPS_HAVE_MUJOCO

BOOST_AUTO_TEST_CASE(without_mujoco_the_tasks_say_so) {
  BOOST_TEST(!moeps::MujocoAvailable());
  BOOST_CHECK_EXCEPTION(moeps::MakeTask("reacher5-sparse"), std::invalid_argument, (MessageHas{"has no MuJoCo"}));
}

#else

namespace {

// A 2-link arm in the vertical x-z plane (hinges about y, gravity -z): gravity pulls on it, unlike the planar
// reacher whose plane is horizontal. No damping, so only the controller holds it.
const char* kVerticalArm = R"(
<mujoco model="vertical2">
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <default><geom type="capsule" size="0.02" contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="l0">
      <joint name="j0" type="hinge" axis="0 1 0"/>
      <geom fromto="0 0 0 0.3 0 0"/>
      <body name="l1" pos="0.3 0 0">
        <joint name="j1" type="hinge" axis="0 1 0"/>
        <geom fromto="0 0 0 0.3 0 0"/>
        <site name="tip" pos="0.3 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j0" gear="10" ctrlrange="-10 10" ctrllimited="true"/>
    <motor joint="j1" gear="10" ctrlrange="-10 10" ctrllimited="true"/>
  </actuator>
</mujoco>)";

Eigen::MatrixXd Row(std::initializer_list<double> v) {
  Eigen::MatrixXd m(1, static_cast<Eigen::Index>(v.size()));
  int i = 0;
  for (double x : v) m(0, i++) = x;
  return m;
}

TaskOutcome EvaluateOne(const Reacher5& task, double gx, double gy, const Eigen::VectorXd& theta) {
  TaskOutcome out;
  task.Evaluate(Row({gx, gy}), theta.transpose(), &out);
  return out;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(mujoco_env)

BOOST_AUTO_TEST_CASE(models_load) {
  BOOST_TEST(moeps::MujocoAvailable());
  BOOST_TEST(moeps::MujocoVersion() == "2.2.2");
  const auto m = MujocoModel::FromString(moeps::mjcf::reacher5, "reacher5.xml");
  BOOST_TEST(m->nq() == 5);
  BOOST_TEST(m->nv() == 5);
  BOOST_TEST(m->nu() == 5);
  BOOST_TEST(m->nmocap() == 1);
  BOOST_TEST(m->timestep() == 0.01);
  BOOST_TEST(!m->JointLimited(m->JointId("joint0")));
  for (int j = 1; j < 5; ++j) {
    const int id = m->JointId("joint" + std::to_string(j));
    BOOST_TEST(m->JointLimited(id));
    BOOST_TEST(m->JointRange(id)[0] == -3.0);
    BOOST_TEST(m->JointRange(id)[1] == 3.0);
  }
  for (const auto& mo : m->JointMotors()) {
    BOOST_TEST(mo.gear == 200.0);
    BOOST_TEST(mo.ctrl_lower == -1.0);
    BOOST_TEST(mo.ctrl_upper == 1.0);
  }
  // Straight along +x at qpos0: the tip at (0.5, 0, 0).
  MujocoEnv env(m);
  const Eigen::Vector3d tip = env.SitePosition(m->SiteId("tip"));
  BOOST_TEST((tip - Eigen::Vector3d(0.5, 0, 0)).norm() < 1e-15);
  BOOST_TEST(env.ncon() == 0);

  // The same text from a file; the vertical test arm.
  const std::string path = "test_mujoco_reacher5.xml";
  {
    std::ofstream f(path);
    f << moeps::mjcf::reacher5;
  }
  const auto from_file = MujocoModel::FromFile(path);
  std::remove(path.c_str());
  BOOST_TEST(from_file->nq() == 5);
  BOOST_TEST(MujocoModel::FromString(kVerticalArm)->nq() == 2);
}

BOOST_AUTO_TEST_CASE(bad_models_throw_with_mujocos_message) {
  BOOST_CHECK_EXCEPTION(
      MujocoModel::FromString("<mujoco><worldbody><body><joint type=\"bogus\"/></body></worldbody></mujoco>"),
      std::invalid_argument, (MessageHas{"MuJoCo could not load", "bogus"}));
  BOOST_CHECK_EXCEPTION(MujocoModel::FromFile("/nonexistent/arm.xml"), std::invalid_argument,
                        (MessageHas{"/nonexistent/arm.xml"}));
  // An engine error during compilation (a 1-byte stack) is reported, not an exit of the process.
  BOOST_CHECK_EXCEPTION(
      MujocoModel::FromString(
          "<mujoco><size nstack=\"1\"/><worldbody><body><joint/><geom size=\"0.1\"/></body></worldbody></mujoco>"),
      std::invalid_argument, (MessageHas{"Stack overflow"}));
  const auto m = MujocoModel::FromString(kVerticalArm);
  BOOST_CHECK_EXCEPTION(m->JointId("nope"), std::invalid_argument, (MessageHas{"joint", "nope"}));
}

BOOST_AUTO_TEST_CASE(mujoco_errors_throw_instead_of_exiting) {
  const auto m = MujocoModel::FromString(kVerticalArm);  // installs the handlers
  BOOST_CHECK_EXCEPTION(mju_error("injected"), std::runtime_error, (MessageHas{"MuJoCo error", "injected"}));
  // The warning handler is quiet (no MUJOCO_LOG.TXT) and the env reports the warning through its counters.
  mju_warning("not to be printed");
}

// The planar reacher at rest with zero controls: its plane is horizontal, so nothing moves (bias = 0 at rest).
BOOST_AUTO_TEST_CASE(reacher_stable_at_rest) {
  const auto m = MujocoModel::FromString(moeps::mjcf::reacher5);
  MujocoEnv env(m);
  Eigen::VectorXd q0(5), v0 = Eigen::VectorXd::Zero(5);
  q0 << 0.4, -0.7, 1.1, 0.2, -2.5;
  env.SetState(q0, v0);
  for (int k = 0; k < 1000; ++k) BOOST_REQUIRE(env.Step(Eigen::VectorXd::Zero(5)) == SimStatus::kOk);
  BOOST_TEST((env.qpos() - q0).cwiseAbs().maxCoeff() < 1e-12);
  BOOST_TEST(env.qvel().cwiseAbs().maxCoeff() < 1e-12);
  BOOST_TEST(env.time() == 10.0, boost::test_tools::tolerance(1e-12));
}

// Gravity compensation alone (Kp = Kd = 0) holds the vertical arm for 1000 steps (2 s) within 1e-9 rad; without
// it the arm falls by more than 0.1 rad.
BOOST_AUTO_TEST_CASE(gravity_compensation_holds_a_vertical_arm) {
  const auto m = MujocoModel::FromString(kVerticalArm);
  const auto motors = m->JointMotors();
  Eigen::VectorXd q0(2), v0 = Eigen::VectorXd::Zero(2);
  q0 << 0.6, -0.9;
  for (bool comp : {true, false}) {
    PdOptions o = Gains(2, 0.0, 0.0, 100.0);
    o.gravity_compensation = comp;
    const PdController pd(o);
    MujocoEnv env(m);
    env.SetState(q0, v0);
    for (int k = 0; k < 1000; ++k) BOOST_REQUIRE(env.StepPd(pd, motors, q0, v0, 1) == SimStatus::kOk);
    const double drift = (env.qpos() - q0).cwiseAbs().maxCoeff();
    if (comp) BOOST_TEST(drift < 1e-9);
    else BOOST_TEST(drift > 0.1);
  }
}

// The reacher's PD law (Kp 120, Kd 15, +-200 N m) tracks q_des(t) = 0.5 (1 - cos(2 pi t / 4 s)) (from rest, up to
// 1 rad and back) on every joint within 0.02 rad over the 4 s episode (the lag of the unmodelled inertia and
// damping terms; measured 0.011 rad).
BOOST_AUTO_TEST_CASE(pd_tracks_a_smooth_reference) {
  const Reacher5 task;
  MujocoEnv env(task.model());
  const auto motors = task.model()->JointMotors();
  Eigen::VectorXd q_des(5), qd_des(5), ctrl;
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double t = (k + 1) * 0.02;
    q_des.setConstant(0.5 * (1.0 - std::cos(2 * kPi * t / 4.0)));
    qd_des.setConstant(0.5 * 2 * kPi / 4.0 * std::sin(2 * kPi * t / 4.0));
    BOOST_REQUIRE(env.StepPd(task.controller(), motors, q_des, qd_des, 2, &ctrl) == SimStatus::kOk);
    BOOST_REQUIRE(ctrl.cwiseAbs().maxCoeff() <= 1.0);
    worst = std::max(worst, (env.qpos() - q_des).cwiseAbs().maxCoeff());
  }
  BOOST_TEST_MESSAGE("reacher tracking error " << worst << " rad");
  BOOST_TEST(worst < 0.02);
  // On the vertical arm with gravity acting: 0.15 (1 - cos(pi t)), a 0.3 rad swing and back in 2 s, within
  // 0.005 rad (Kp 100, Kd 1; measured 0.0028 rad).
  const auto arm = MujocoModel::FromString(kVerticalArm);
  const PdController pd(Gains(2, 100.0, 1.0, 100.0));
  MujocoEnv env2(arm);
  Eigen::VectorXd q(2), qd(2);
  worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const double t = (k + 1) * 0.002;
    q.setConstant(0.15 * (1.0 - std::cos(kPi * t)));
    qd.setConstant(0.15 * kPi * std::sin(kPi * t));
    BOOST_REQUIRE(env2.StepPd(pd, arm->JointMotors(), q, qd, 1) == SimStatus::kOk);
    worst = std::max(worst, (env2.qpos() - q).cwiseAbs().maxCoeff());
  }
  BOOST_TEST_MESSAGE("vertical arm tracking error " << worst << " rad");
  BOOST_TEST(worst < 0.005);
}

BOOST_AUTO_TEST_CASE(instabilities_are_reported_not_propagated) {
  const auto m = MujocoModel::FromString(moeps::mjcf::reacher5);
  MujocoEnv env(m);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(5);
  // |qvel| = 1e300: MuJoCo's own bad-number test warns (and would silently reset the state).
  env.SetState(zero, Eigen::VectorXd::Constant(5, 1e300));
  BOOST_TEST(env.Step(zero) == SimStatus::kWarning);
  BOOST_TEST(env.status() == SimStatus::kWarning);
  BOOST_TEST(env.Step(zero) == SimStatus::kWarning);  // sticky until reset: nothing is stepped
  BOOST_TEST(env.instabilities() == 1);
  env.Reset();
  BOOST_TEST(env.Step(zero) == SimStatus::kOk);
  // NaN in qpos.
  Eigen::VectorXd q = zero;
  q[2] = std::numeric_limits<double>::quiet_NaN();
  env.SetState(q, zero);
  BOOST_TEST(env.Step(zero) == SimStatus::kWarning);
  // Non-finite controls are refused before stepping.
  env.Reset();
  BOOST_TEST(env.Step(Eigen::VectorXd::Constant(5, std::numeric_limits<double>::infinity())) == SimStatus::kNonFinite);
  // A velocity beyond the bound (finite, below MuJoCo's 1e10).
  moeps::MujocoEnvOptions o;
  o.max_velocity = 50.0;
  MujocoEnv bounded(m, o);
  bounded.SetState(zero, Eigen::VectorXd::Constant(5, 60.0));
  BOOST_TEST(bounded.Step(zero) == SimStatus::kVelocityBound);
  BOOST_TEST(std::string(moeps::SimStatusName(SimStatus::kVelocityBound)) == "velocity-bound");
  BOOST_CHECK_EXCEPTION(env.Step(Eigen::VectorXd::Zero(3)), std::invalid_argument, (MessageHas{"ctrl.size()"}));
}

BOOST_AUTO_TEST_SUITE_END()

// ------------------------------------------------------------------------------------------ reacher tasks
BOOST_AUTO_TEST_SUITE(reacher5)

BOOST_AUTO_TEST_CASE(registry_and_shapes) {
  for (const char* name : {"reacher5-sparse", "reacher5-svsl", "reacher5-svsl-eq15", "reacher5-svsl-eq16"}) {
    const auto task = moeps::MakeTask(name);
    BOOST_TEST(task->name() == name);
    BOOST_TEST(task->context_dim() == 2);
    BOOST_TEST(task->parameter_dim() == 25);
    BOOST_TEST(task->success_distance() == 0.05);
  }
  const auto sparse = moeps::MakeTask("reacher5-sparse");
  BOOST_TEST(sparse->context_lower()[0] == -0.5);
  BOOST_TEST(sparse->context_upper()[1] == 0.5);
  const auto svsl = moeps::MakeTask("reacher5-svsl");
  BOOST_TEST(svsl->context_lower()[0] == 0.0);
  BOOST_TEST(svsl->context_lower()[1] == -0.5);
  BOOST_TEST(dynamic_cast<const Reacher5&>(*svsl).options().reward == Reacher5Reward::kEq17);
  BOOST_TEST(dynamic_cast<const Reacher5&>(*svsl).options().outside_factor == 50000.0);
  BOOST_TEST(dynamic_cast<const Reacher5&>(*svsl).start_qpos()[0] == kPi);
}

// Di-SkilL's form of the sparse reacher (Reacher5DiskillOptions).
BOOST_AUTO_TEST_CASE(diskill_form) {
  const auto task = moeps::MakeTask("reacher5-diskill");
  const auto& r = dynamic_cast<const Reacher5&>(*task);
  BOOST_TEST(task->parameter_dim() == 30);
  BOOST_TEST(task->context_dim() == 2);
  // Only joint4 is limited in this model.
  const moeps::MujocoModel& m = *r.model();
  for (int j = 0; j < 5; ++j) BOOST_TEST(m.JointLimited(m.JointId("joint" + std::to_string(j))) == (j == 4));
  // The precomputed affine trajectory is the ProDMP's own.
  moeps::Rng draw(3);
  Eigen::VectorXd theta(30);
  for (Eigen::Index i = 0; i < 30; ++i) theta(i) = draw.Normal();
  Eigen::MatrixXd q, qd, q2, qd2;
  r.DesiredTrajectory(theta, &q, &qd);
  r.primitive().Trajectory(theta, r.start_qpos(), Eigen::VectorXd::Zero(5), r.control_dt(), 201, &q2, &qd2);
  BOOST_TEST((q - q2).cwiseAbs().maxCoeff() < 1e-12);
  BOOST_TEST((qd - qd2).cwiseAbs().maxCoeff() < 1e-11);
  // No trajectory is rejected: a huge theta is simulated (the joint limit is the simulator's).
  Eigen::MatrixXd c(2, 2), th(2, 30);
  c << 0.2, 0.1, -0.3, -0.2;
  th.row(0) = theta.transpose();
  th.row(1) = Eigen::RowVectorXd::Constant(30, 40.0);
  moeps::TaskOutcome out;
  task->Evaluate(c, th, &out);
  BOOST_TEST(out.simulated.sum() == 2);
  BOOST_TEST(out.reward.allFinite());
  // At rest (theta = 0) the arm stays straight along +x: the return is the last step's distance term alone.
  th.setZero();
  task->Evaluate(c, th, &out);
  const double d0 = std::hypot(0.5 - 0.2, 0.1);  // tip at (0.5, 0) (five links of 0.1)
  BOOST_TEST(out.reward(0) == -200.0 * d0, boost::test_tools::tolerance(1e-3));
  // The task's p(c): uniform on the disk.
  moeps::Rng rng(5);
  const Eigen::MatrixXd cs = moeps::SampleTaskContexts(*task, 4000, rng);
  int outside = 0, third_quadrant = 0;
  for (Eigen::Index i = 0; i < cs.rows(); ++i) {
    outside += cs.row(i).norm() > 0.5;
    third_quadrant += cs(i, 0) < 0 && cs(i, 1) < 0;
  }
  BOOST_TEST(outside == 0);
  BOOST_TEST(std::abs(third_quadrant / 4000.0 - 0.25) < 0.03);
}

BOOST_AUTO_TEST_CASE(goal_region) {
  const Reacher5 disk;
  const Reacher5 half(moeps::Reacher5SvslOptions());
  BOOST_TEST(disk.InContextRegion(Eigen::Vector2d(-0.3, -0.3)));  // third quadrant
  BOOST_TEST(!disk.InContextRegion(Eigen::Vector2d(0.4, 0.4)));   // in the square, outside the disk
  BOOST_TEST(disk.InContextBox(Eigen::Vector2d(0.4, 0.4)));       // the base class tests the square only
  BOOST_TEST(disk.DistanceToRegion(0.6, 0.0) == 0.1, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(!half.InContextRegion(Eigen::Vector2d(-0.1, 0.0)));
  BOOST_TEST(half.DistanceToRegion(-0.1, 0.2) == 0.1, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(half.DistanceToRegion(-0.1, 0.6) == std::sqrt(0.02), boost::test_tools::tolerance(1e-15));
  BOOST_TEST(half.DistanceToRegion(0.3, 0.4) == 0.0);
}

// theta = 0: the desired trajectory is the start posture, the PD output is the bias force (0 at rest), so every
// control is exactly 0 and the arm stays put. The rewards reduce to their distance terms, computed here by hand.
BOOST_AUTO_TEST_CASE(rewards_by_hand_for_a_resting_arm) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(25);
  const double gx = 0.2, gy = -0.3;
  {
    const Reacher5 task;  // sparse: the tip rests at (0.5, 0)
    const double d = std::hypot(0.5 - gx, gy);
    const TaskOutcome o = EvaluateOne(task, gx, gy, zero);
    BOOST_TEST(o.reward[0] == -200.0 * d, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(o.distance[0] == d, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(o.simulated[0] == 1);
    BOOST_TEST(o.unstable[0] == 0);
    BOOST_TEST(o.context_valid[0] == 1);
    // Outside the disk: the same episode minus 1000 * dist^2.
    const TaskOutcome out = EvaluateOne(task, 0.6, 0.0, zero);
    BOOST_TEST(out.reward[0] == -200.0 * 0.1 - 1000.0 * 0.01, boost::test_tools::tolerance(1e-9));
    BOOST_TEST(out.context_valid[0] == 0);
    BOOST_TEST(out.simulated[0] == 1);
  }
  const double d_left = std::hypot(-0.5 - gx, gy);  // SVSL: the tip rests at (-0.5, 0)
  const double expected[3] = {-200.0 * d_left, -10.0 * d_left, -2.0 * 500.0 * d_left};
  const Reacher5Reward eqs[3] = {Reacher5Reward::kEq15, Reacher5Reward::kEq16, Reacher5Reward::kEq17};
  for (int i = 0; i < 3; ++i) {
    const Reacher5 task(moeps::Reacher5SvslOptions(eqs[i]));
    const TaskOutcome o = EvaluateOne(task, gx, gy, zero);
    BOOST_TEST(o.reward[0] == expected[i], boost::test_tools::tolerance(1e-9));
    BOOST_TEST(o.distance[0] == d_left, boost::test_tools::tolerance(1e-9));
  }
}

// A moving arm: the task's sparse return equals the one rebuilt here step by step from the same env calls
// (sum of -|a_k|^2, then -200 |p - g| - 10 |qd|^2 after the last step).
BOOST_AUTO_TEST_CASE(sparse_return_rebuilt_step_by_step) {
  const Reacher5 task;
  Eigen::VectorXd theta(25);
  for (int i = 0; i < 25; ++i) theta[i] = 0.4 * std::sin(1.3 * i);
  const double gx = -0.1, gy = 0.35;
  const TaskOutcome o = EvaluateOne(task, gx, gy, theta);
  Eigen::MatrixXd q, qd;
  task.DesiredTrajectory(theta, &q, &qd);
  BOOST_TEST(q.rows() == 201);
  BOOST_TEST((q.row(0).transpose() - task.start_qpos()).norm() < 1e-15);  // zero start
  MujocoEnv env(task.model());
  const auto motors = task.model()->JointMotors();
  double R = 0.0;
  Eigen::VectorXd a;
  for (int k = 0; k < 200; ++k) {
    BOOST_REQUIRE(env.StepPd(task.controller(), motors, q.row(k + 1).transpose(), qd.row(k + 1).transpose(), 2, &a) ==
                  SimStatus::kOk);
    R -= a.squaredNorm();
  }
  env.UpdateKinematics();
  const Eigen::Vector3d tip = env.SitePosition(task.tip_site());
  const double d = std::hypot(tip.x() - gx, tip.y() - gy);
  R -= 200.0 * d + 10.0 * env.qvel().squaredNorm();
  BOOST_TEST(o.reward[0] == R, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(o.distance[0] == d, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(R < -1e-3);  // the arm moved and paid for it
  BOOST_TEST(std::abs(o.reward[0] + 200.0 * std::hypot(0.5 - gx, gy)) > 1e-3);
}

BOOST_AUTO_TEST_CASE(invalid_trajectory_is_punished_without_simulation) {
  const Reacher5 task;
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(25);
  theta.segment(5, 5).setConstant(4.0);  // joint1's weights: its desired angle ends near 4 rad > 3
  Eigen::MatrixXd q, qd;
  task.DesiredTrajectory(theta, &q, &qd);
  const double violation = q.col(1).maxCoeff() - 3.0;
  BOOST_REQUIRE(violation > 0.5);
  double v = 0.0;
  BOOST_TEST(!task.TrajectoryValid(q, &v));
  BOOST_TEST(v == violation, boost::test_tools::tolerance(1e-15));
  const TaskOutcome o = EvaluateOne(task, 0.1, 0.1, theta);
  BOOST_TEST(o.simulated[0] == 0);
  BOOST_TEST(o.unstable[0] == 0);
  BOOST_TEST(o.reward[0] == -(2000.0 + 100.0 * violation), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(o.distance[0] == std::hypot(0.4, 0.1), boost::test_tools::tolerance(1e-12));  // the start posture
  // The base joint is unlimited: a huge base rotation is valid.
  theta.setZero();
  theta.segment(0, 5).setConstant(10.0);
  task.DesiredTrajectory(theta, &q, &qd);
  BOOST_TEST(task.TrajectoryValid(q, &v));
}

BOOST_AUTO_TEST_CASE(injected_instability_ends_the_episode_with_the_punishment) {
  Eigen::VectorXd theta(25);
  for (int i = 0; i < 25; ++i) theta[i] = 0.3 * std::cos(0.7 * i);
  // (a) A velocity bound every motion exceeds.
  Reacher5Options o;
  o.max_velocity = 1e-3;
  const Reacher5 slow(o);
  TaskOutcome out = EvaluateOne(slow, 0.2, 0.2, theta);
  BOOST_TEST(out.unstable[0] == 1);
  BOOST_TEST(out.simulated[0] == 1);
  BOOST_TEST(out.reward[0] == -2000.0);
  BOOST_TEST(std::isfinite(out.distance[0]));
  // (b) A model that diverges: a 1 s timestep and 1e12 N m motors make the PD loop blow up (NaN/Inf or MuJoCo's
  // bad-number warning).
  std::string xml = moeps::mjcf::reacher5;
  const std::string ts = "timestep=\"0.01\"";
  xml.replace(xml.find(ts), ts.size(), "timestep=\"1\"");
  const std::string gear = "gear=\"200\"";
  xml.replace(xml.find(gear), gear.size(), "gear=\"1e12\"");
  Reacher5Options big;
  big.mjcf = xml;
  big.kp = 1e6;
  big.max_velocity = 1e300;  // leave it to NaN/Inf and MuJoCo's own tests
  const Reacher5 diverging(big);
  theta *= 5.0 / 3.0;
  out = EvaluateOne(diverging, 0.2, 0.2, theta);
  BOOST_TEST(out.unstable[0] == 1);
  BOOST_TEST(std::isfinite(out.reward[0]));
  BOOST_TEST(out.reward[0] == -2000.0);
  // (c) The same outside the region: punishment plus the outside term, still finite.
  out = EvaluateOne(slow, 0.0, 0.7, theta);
  BOOST_TEST(out.reward[0] == -2000.0 - 1000.0 * 0.2 * 0.2, boost::test_tools::tolerance(1e-12));
}

// Identical results from two workers, a temporary worker (Task::Evaluate) and a reversed row order.
BOOST_AUTO_TEST_CASE(results_do_not_depend_on_worker_or_row_order) {
  const auto task = moeps::MakeTask("reacher5-sparse");
  const int n = 12;
  Eigen::MatrixXd c(n, 2), th(n, 25);
  for (int r = 0; r < n; ++r) {
    const double a = 2 * kPi * r / n;
    c(r, 0) = 0.4 * std::cos(a);
    c(r, 1) = 0.4 * std::sin(a);
    for (int i = 0; i < 25; ++i) th(r, i) = 0.5 * std::sin(0.37 * (r + 1) * (i + 1));
  }
  th.row(3).segment(10, 5).setConstant(5.0);  // one invalid row in the mix
  TaskOutcome a, b, e, rev;
  auto w1 = task->MakeWorker();
  auto w2 = task->MakeWorker();
  w1->Evaluate(c, th, &a);
  w2->Evaluate(c.bottomRows(6), th.bottomRows(6), &b);  // w2 first sees other rows
  w2->Evaluate(c, th, &b);
  task->Evaluate(c, th, &e);
  w1->Evaluate(c.colwise().reverse(), th.colwise().reverse(), &rev);
  BOOST_TEST(a.simulated[3] == 0);
  for (int r = 0; r < n; ++r) {
    BOOST_TEST(a.reward[r] == b.reward[r]);
    BOOST_TEST(a.reward[r] == e.reward[r]);
    BOOST_TEST(a.reward[r] == rev.reward[n - 1 - r]);
    BOOST_TEST(a.distance[r] == rev.distance[n - 1 - r]);
    BOOST_TEST(std::isfinite(a.reward[r]));
  }
}

BOOST_AUTO_TEST_CASE(bad_input_names_the_field) {
  const Reacher5 task;
  TaskOutcome o;
  BOOST_CHECK_EXCEPTION(task.Evaluate(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(2, 24), &o),
                        std::invalid_argument, (MessageHas{"theta", "25 columns"}));
  Eigen::MatrixXd th = Eigen::MatrixXd::Zero(1, 25);
  th(0, 7) = std::numeric_limits<double>::quiet_NaN();
  BOOST_CHECK_EXCEPTION(task.Evaluate(Eigen::MatrixXd::Zero(1, 2), th, &o), std::invalid_argument,
                        (MessageHas{"theta(0, 7)", "finite"}));
  Reacher5Options bad;
  bad.frame_skip = 0;
  BOOST_CHECK_EXCEPTION(Reacher5{bad}, std::invalid_argument, (MessageHas{"frame_skip"}));
}

BOOST_AUTO_TEST_SUITE_END()

#endif  // MOEPS_HAVE_MUJOCO
