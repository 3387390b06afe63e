// Di-SkilL's table tennis (Di-SkilL App. C.1.1-C.1.2, the fancy_gym variant of the task): the hanging 7-DoF
// WAM of rollouts/table_tennis.h, driven by torque motors through a plain PD law, returns a served ball to a
// goal on the opponent's half (x < 0).
//
// Scene: rollouts/models/table_tennis.xml with its seven position servos replaced by motors (ctrl in [-1, 1],
// gears 150, 125, 40, 60, 5, 5, 2 N m), no gravity compensation; timestep 0.002 s, frame skip 4 (control step
// dt = 0.008 s), at most 350 control steps (2.8 s).
//
// Context, BALL FIRST: "table-tennis-4d-fg" c = (x_b, y_b, x_g, y_g), "table-tennis-5d" c = (x_b, y_b, v_x, x_g,
// y_g). Box: x_b in [-1, -0.2], y_b in [-0.65, 0.65], v_x in [1.5, 4], x_g in [-1, -0.2], y_g in [-0.65, 0.65].
// The ball starts at (x_b, y_b, 1.85) (fancy_gym's slide joint at 1.75 plus its body offset 0.1) with velocity
// (v_x, 0, 0.5) (v_x = 2.5 in 4-D). p(c): goals uniform; serves uniform in the box, rejected unless valid
// (ContextInRegion): with g = 9.81, h = 1.85 - 0.77 = 1.08 the height above the table and v_z = 0.5,
//   t_net  = v_z / g + sqrt(v_z^2 / g^2 + 2 (h - 0.1) / g),  x_b + v_x t_net  >= 0.05  (the ball clears the net),
//   t_land = v_z / g + sqrt(v_z^2 / g^2 + 2 h / g),          x_b + v_x t_land <= 1.1   (it lands on the table),
//   |y_b| <= 0.6.
//
// theta (d = 23), fancy_gym's layout: (tau, delay, joint 0's 3 weights, joint 1's, ..., joint 6's). The
// trajectory is Di-SkilL's ProDMP (rollouts/movement_primitives.h): 3 basis functions per joint on the canonical
// phase (alpha 25, alpha_phase 3, width factor 3), auto-scaled and scaled by 0.7, no goal parameter (the goal is
// the start posture), learned duration tau in [0.56, 1.5] s and start delay in [0.05, 0.6] s, starting at the
// arm's rest state (q0 = (0, 0, 0, 1.5, 0, 0, 1.5), zero velocity); desired states at t = dt, 2 dt, .., 350 dt.
// Control step k: a = clip(Kp (q_des - q) + Kd (qd_des - qd), -1, 1), Kp = 0.5 (1, 4, 2, 4, 1, 4, 1),
// Kd = 0.5 (0.1, 0.4, 0.2, 0.4, 0.1, 0.4, 0.1), held for 4 physics steps.
//
// Invalid parameters (not simulated, simulated = 0): tau or delay outside its range, or a desired position
// (tau and delay clipped to their ranges) outside TableTennis::ClipLow/ClipHigh anywhere: R = -(3 tau_excess +
// 3 delay_excess + mean over all 350 x 7 entries of max(q - high, 0) + the same of max(low - q, 0)).
//
// Episode, per physics step (contacts and positions of the state the step's forward pass computed): hit =
// the ball touches "bat" or "bat_back" (any entry of the contact list). Before the hit a ball-floor contact
// ends the episode (a landing). After the hit the first contact with the floor or the table ends it (a
// landing; on the table at x < 0 it may succeed). d_rb = min over the steps of |ball - bat| (geom centres).
// Reward (the episode's one non-zero step reward):
//   no hit: 0.2 (1 - tanh d_rb^2);
//   hit, no landing before the end: 2 (1 - tanh d_rb^2) + 1 - tanh(min over the steps of |ball_xy - goal|^2);
//   hit and landed (table or floor): 2 (1 - tanh d_rb^2) + 4 (1 - tanh |landing_xy - goal|^2) + [landing x < 0];
//   simulation failure (a MuJoCo warning, NaN/Inf, |qvel| > 1e3, a MuJoCo error): -25, unstable = 1.
// Success: the first post-hit contact is the table, at x < 0, and |landing_xy - goal| < 0.2.
// distance = |landing_xy - goal| for a table landing after the hit, else kTableTennisNoLanding.
//
// Differences to the reference environment: our own MJCF of the robot and scene (rollouts/models/
// table_tennis.xml), every episode from a full reset, the whole contact list scanned.
//
// Without MuJoCo the constructor throws std::invalid_argument ("has no MuJoCo").
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "moeps/rollouts/movement_primitives.h"
#include "moeps/rollouts/mujoco_env.h"
#include "moeps/rollouts/table_tennis.h"
#include "moeps/rollouts/task.h"

namespace moeps {

struct TableTennisFgOptions {
  std::string name = "table-tennis-4d-fg";
  bool five_d = false;  // the 5-D context (serve speed v_x third)
  int max_steps = 350;  // control steps
  double success_distance = 0.2;
  bool IsValid(std::string* why) const;
};

class TableTennisFg : public Task {
 public:
  static constexpr double kTimestep = 0.002;
  static constexpr int kFrameSkip = 4;
  static constexpr double kControlDt = kTimestep * kFrameSkip;

  explicit TableTennisFg(TableTennisFgOptions options = {});
  ~TableTennisFg() override;

  std::string name() const override { return options_.name; }
  int context_dim() const override { return options_.five_d ? 5 : 4; }
  int parameter_dim() const override { return 23; }
  const Eigen::VectorXd& context_lower() const override { return lower_; }
  const Eigen::VectorXd& context_upper() const override { return upper_; }
  double success_distance() const override { return options_.success_distance; }
  Eigen::VectorXi Success(const TaskOutcome& outcome) const override;
  std::string SuccessDescription() const override;
  bool ContextInRegion(const Eigen::Ref<const Eigen::VectorXd>& c) const override;
  const TableTennisFgOptions& options() const { return options_; }

  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out) const override;
  std::unique_ptr<TaskWorker> MakeWorker() const override;
  bool deterministic() const override { return true; }

  // The ball's start and the goal of a context.
  Eigen::Vector3d BallStart(const Eigen::Ref<const Eigen::VectorXd>& c) const;
  Eigen::Vector3d BallVelocity(const Eigen::Ref<const Eigen::VectorXd>& c) const;
  Eigen::Vector2d Goal(const Eigen::Ref<const Eigen::VectorXd>& c) const;
  // The desired trajectory (max_steps x 7 positions and velocities at t = dt .. max_steps dt) of theta with
  // tau and delay clipped to their ranges.
  void DesiredTrajectory(const Eigen::Ref<const Eigen::VectorXd>& theta, Eigen::MatrixXd* q, Eigen::MatrixXd* qd) const;
  // The validity test: true if theta may be simulated (then q, qd hold its trajectory); else *punishment
  // receives its reward. q and qd are filled either way.
  bool PreCheck(const Eigen::Ref<const Eigen::VectorXd>& theta, double* punishment, Eigen::MatrixXd* q,
                Eigen::MatrixXd* qd) const;
  const ProDMP& primitive() const { return *dmp_; }
  const std::shared_ptr<const MujocoModel>& model() const { return model_; }

 private:
  friend class TableTennisFgWorker;
  TableTennisFgOptions options_;
  Eigen::VectorXd lower_, upper_;
  std::unique_ptr<ProDMP> dmp_;
  std::shared_ptr<const MujocoModel> model_;
  int ball_geom_ = -1, bat_ = -1, bat_back_ = -1, table_ = -1, floor_ = -1;
};

}  // namespace moeps
