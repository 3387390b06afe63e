// The planar 5-link reacher in MuJoCo (SVSL App. C.4, Di-SkilL App. C.2; model rollouts/models/
// reacher5.xml, embedded into the library at build time).
//
// Episode (both variants): the arm starts at rest, straight to the right (qpos = 0, Di-SkilL) or straight to the
// left (qpos = (pi, 0, 0, 0, 0), SVSL; the base joint is unlimited). theta (d = 25) are the weights of a
// zero-start ProMP (rollouts/movement_primitives.h; 5 normalised Gaussians per joint, joint-major, duration =
// the episode, 200 control steps x 0.02 s = 4 s). Control step k = 0..199 applies the PD law with gravity
// compensation (rollouts/pd_control.h, Kp = 120 N m/rad, Kd = 15 N m s/rad per joint, torque limits +-200 N m
// = the motors' gear x ctrlrange) toward the desired state at the end of the step, t = (k + 1) 0.02 s, and
// holds its controls a_k = ctrl in [-1, 1]^5 for frame_skip = 2 MuJoCo steps of 0.01 s. After the step the tip
// p_k, the joint velocities qd_k and a_k enter the reward. The goal g = c (context = goal (x, y)) is only a
// point: it does not change the dynamics (the model's "goal" mocap marker is moved to it).
//
// Rewards (the return is the undiscounted sum over k; T = 200, |a|^2 = sum_i a_i^2, |qd|^2 = sum_i qd_i^2):
//   sparse (Di-SkilL App. C.2, "the sparse reward of Otto et al. 2023"):
//       R = sum_k -|a_k|^2  - 200 |p_{T-1} - g| - 10 |qd_{T-1}|^2                       (last step only)
//   eq15 (SVSL Eq. 15): R = sum_k ( -|p_k - g| - |a_k|^2 )
//   eq16 (SVSL Eq. 16): R = sum_k ( -|a_k|^2 - [k >= T - 10] |p_k - g| )
//   eq17 (SVSL Eq. 17): R = sum_k ( -|a_k|^2 - [k < T - 2] |qd_k|^2 - [k >= T - 2] (500 |p_k - g| + 1000 |qd_k|^2) )
//
// Contexts (m = 2): "reacher5-sparse" goals on the full disk |g| <= 0.5 (all four quadrants), context box its
// bounding square [-0.5, 0.5]^2; "reacher5-svsl*" goals on the right half-disk {x >= 0, |g| <= 0.5}, box
// [0, 0.5] x [-0.5, 0.5]. A context outside the disk (half-disk) is still simulated (the reward is defined for
// any goal) and then punished quadratically in its distance to the valid region (SVSL App. C.4.1:
//   R -= factor * dist(c, region)^2, factor 1000 for sparse/eq15/eq16, 50000 for eq17),
// and context_valid = 0. Note: Task::InContextBox() tests the bounding square only; InContextRegion() is the
// disk test that context_valid reports.
//
// Rejections and failures (reward replaced, the outside punishment still added):
//   invalid trajectory: some desired position of a limited joint (joint1..joint4, [-3, 3] rad) outside its range
//     at some sample -> not simulated (simulated = 0, not an environment sample), reward = -(invalid_punishment
//     + violation_slope * sum_j max_t violation_j), violation in rad;
//   unstable episode (MuJoCo warning, NaN/Inf, |qvel| > max_velocity, MuJoCo error; rollouts/mujoco_env.h):
//     the episode ends there, reward = -unstable_punishment, unstable = 1 (simulated = 1).
//   For both, distance = the start posture's tip distance to the goal (the arm is not simulated / its state is
//   unusable), so distance and reward are always finite.
// distance = |p_{T-1} - g|; success = distance <= 0.05; collision = 0 (the model has no contacts, as gym's).
//
// Registered names (rollouts/task.h MakeTask): "reacher5-sparse", "reacher5-svsl" (= Eq. 17, the sparsest
// reward of SVSL App. C.4 and the one its hyperparameter table lists last; see Reacher5SvslOptions),
// "reacher5-svsl-eq15", "reacher5-svsl-eq16".
//
// Differences to gym/fancy_gym's reacher worth knowing: we integrate with semi-implicit Euler instead of RK4
// (MuJoCo's Euler treats the joint damping implicitly; stable at this timestep), and there is no goal slide
// joint (the goal is a mocap marker), so qpos/qvel are the 5 arm joints only.
//
// Without MuJoCo (MOEPS_WITH_MUJOCO=OFF) MakeReacher5() and the constructor throw std::runtime_error.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "moeps/rollouts/movement_primitives.h"
#include "moeps/rollouts/mujoco_env.h"
#include "moeps/rollouts/pd_control.h"
#include "moeps/rollouts/task.h"

namespace moeps {

enum class Reacher5Reward { kSparse, kEq15, kEq16, kEq17 };
// kProMP: the zero-start ProMP above (25 weights). kProDMP: Di-SkilL's primitive (ProDMP with 5 basis and a
// relative goal per joint, weights and goals scaled by 0.3 after auto-scaling, alpha 10, Gaussians on the
// canonical phase, fixed duration dmp_duration = 1.5 s while the episode runs its 4 s: theta = 25 weights
// (joint-major) then 5 goals, d = 30; rollouts/movement_primitives.h ProDMP).
enum class Reacher5Primitive { kProMP, kProDMP };
enum class Reacher5Goals { kFullDisk, kRightHalfDisk };

// "sparse", "eq15", "eq16", "eq17".
const char* Reacher5RewardName(Reacher5Reward r);

struct Reacher5Options {
  std::string name = "reacher5-sparse";  // what name() returns
  Reacher5Reward reward = Reacher5Reward::kSparse;
  Reacher5Goals goals = Reacher5Goals::kFullDisk;
  bool start_left = false;  // start straight to the left (SVSL) instead of to the right (Di-SkilL)
  double reach = 0.5;       // radius of the goal disk (the arm's total length)
  int steps = 200;          // control steps per episode (>= 10 for eq16)
  int frame_skip = 2;       // MuJoCo steps per control step
  int basis_per_joint = 5;  // ProMP weights per joint: parameter_dim = 5 * basis_per_joint
  double kp = 120.0;        // PD gains (N m/rad, N m s/rad), the same for every joint
  double kd = 15.0;
  double outside_factor = 1000.0;  // R -= outside_factor * dist(c, region)^2
  double invalid_punishment = 2000.0;
  double violation_slope = 100.0;
  double unstable_punishment = 2000.0;
  double max_velocity = 1e3;  // |qvel| bound of the instability test (rad/s)
  double success_distance = 0.05;
  Reacher5Primitive primitive = Reacher5Primitive::kProMP;
  double dmp_duration = 1.5, dmp_alpha = 10.0, dmp_weight_scale = 0.3, dmp_goal_scale = 0.3;  // kProDMP only
  bool gravity_compensation = true;  // the PD law adds MuJoCo's bias forces (off: a plain PD, as fancy_gym)
  // false: every trajectory is simulated (no joint-limit rejection before the simulation; the simulator's
  // joint limits still hold), as fancy_gym's reacher, which has no validity test.
  bool reject_invalid_trajectories = true;
  // true: only joint4 is limited ([-3, 3] rad), joints 0-3 turn freely (fancy_gym's 5-link model); the
  // embedded model's joint1..joint3 ranges are removed before loading.
  bool only_last_joint_limited = false;
  // true: the last step's distance and velocity terms (sparse reward) read the state before the last action
  // is simulated (after T - 1 actions), as fancy_gym computes a step's reward before simulating it; the
  // reported distance is that one too.
  bool final_terms_before_last_action = false;
  // MJCF text of the model; empty: the embedded rollouts/models/reacher5.xml. Another model must have the same
  // structure (5 hinge joints "joint0".."joint4" with one motor each, sites "tip", mocap body "goal"): tests
  // use this to inject instabilities (e.g. a huge timestep).
  std::string mjcf;

  bool IsValid(std::string* why) const;
};

// The registered variants.
Reacher5Options Reacher5SparseOptions();
// "reacher5-diskill": Di-SkilL's form of the sparse reacher (Di-SkilL App. C.2 and its fancy_gym environment):
// the sparse reward over the full disk, the ProDMP primitive (d = 30), a plain PD with Kp = 1, Kd = 0.1 on the
// normalised action (200 N m/rad and 20 N m s/rad through the motors' gear 200), no gravity compensation, no
// trajectory rejection, only joint4 limited, and the last step's terms read before its action.
Reacher5Options Reacher5DiskillOptions();
// reward: kEq15, kEq16 or kEq17 (the default, SVSL's sparsest and most telling comparison); sets the right
// half-disk, the start to the left, the outside factor (1000 or 50000) and the name ("reacher5-svsl" for Eq. 17,
// "reacher5-svsl-eq15/16" otherwise).
Reacher5Options Reacher5SvslOptions(Reacher5Reward reward = Reacher5Reward::kEq17);

class Reacher5 : public Task {
 public:
  // Loads the model (std::invalid_argument for invalid options or a model of the wrong structure;
  // std::runtime_error without MuJoCo).
  explicit Reacher5(Reacher5Options options = {});
  ~Reacher5() override;

  std::string name() const override { return options_.name; }
  int context_dim() const override { return 2; }
  int parameter_dim() const override;
  const Eigen::VectorXd& context_lower() const override { return lower_; }
  const Eigen::VectorXd& context_upper() const override { return upper_; }
  double success_distance() const override { return options_.success_distance; }
  const Reacher5Options& options() const { return options_; }

  // contexts N x 2, theta N x 25, finite (std::invalid_argument naming the field otherwise). Builds a
  // temporary worker (one mjData); for many calls use MakeWorker() once per thread.
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out) const override;
  // A worker with its own mjData and buffers. Results do not depend on the worker or the row order.
  std::unique_ptr<TaskWorker> MakeWorker() const override;
  bool deterministic() const override { return true; }  // MuJoCo episodes without noise

  // The goal region (disk or right half-disk of radius reach) and the Euclidean distance to it (0 inside).
  bool InContextRegion(const Eigen::Ref<const Eigen::VectorXd>& c) const;
  bool ContextInRegion(const Eigen::Ref<const Eigen::VectorXd>& c) const override { return InContextRegion(c); }
  double DistanceToRegion(double x, double y) const;

  // The desired trajectory of theta: (steps + 1) x 5 positions and velocities at t = k * 0.02 s, k = 0..steps.
  void DesiredTrajectory(const Eigen::Ref<const Eigen::VectorXd>& theta, Eigen::MatrixXd* q, Eigen::MatrixXd* qd) const;
  // True if every desired position of a limited joint lies in its range; *violation = sum_j max_t violation_j.
  bool TrajectoryValid(const Eigen::Ref<const Eigen::MatrixXd>& q, double* violation) const;

  const Eigen::VectorXd& start_qpos() const { return q0_; }
  double control_dt() const { return control_dt_; }  // timestep x frame_skip (0.02 s)
  const std::shared_ptr<const MujocoModel>& model() const { return model_; }
  const MovementPrimitive& primitive() const;
  const PdController& controller() const { return *pd_; }
  int tip_site() const { return tip_site_; }

  // The benchmark floor (bench/rollouts.cc): one episode per row of theta (N x 25), of the same length as
  // Evaluate's, as a bare MuJoCo loop on the same model: mj_resetData, qpos = start, then per control step the
  // same PD law written inline on MuJoCo's arrays (with the bias forces of the last mj_step instead of a fresh
  // mj_step1) and frame_skip mj_step calls. No instability checks, no rewards, no validity test; the desired
  // trajectories are computed before the timed loop. Returns the loop's wall-clock seconds; *checksum (if
  // given) sums the final states so that the work is not optimised away.
  double BareLoop(const Eigen::Ref<const Eigen::MatrixXd>& theta, double* checksum = nullptr) const;

 private:
  friend class Reacher5Worker;
  Reacher5Options options_;
  Eigen::VectorXd lower_, upper_, q0_, qd0_;
  Eigen::VectorXd joint_lower_, joint_upper_;
  Eigen::VectorXi joint_limited_;
  std::shared_ptr<const MujocoModel> model_;
  std::unique_ptr<ProMP> promp_;
  Eigen::MatrixXd psi_, dpsi_;  // promp_'s TimeBasis on the control grid (steps + 1 rows)
  // kProDMP: with fixed timing and start the trajectory is affine in theta; q = q_offset + q_basis theta and
  // likewise qd, as (steps + 1) * 5 vectors (row-major over steps), computed once from unit parameter vectors.
  std::unique_ptr<ProDMP> dmp_;
  Eigen::VectorXd q_offset_, qd_offset_;
  Eigen::MatrixXd q_basis_, qd_basis_;
  std::unique_ptr<PdController> pd_;
  std::vector<MujocoModel::JointMotor> motors_;
  int tip_site_ = -1, goal_mocap_ = -1;
  double control_dt_ = 0.0;
};

// The task as a Task pointer (what the registry uses).
std::unique_ptr<Task> MakeReacher5(const Reacher5Options& options);

}  // namespace moeps
