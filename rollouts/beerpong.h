// SVSL's beer pong (SVSL Sec. 4.2, App. C.2): a 7-DoF Barrett WAM on its pedestal throws a ball into a cup
// standing on a table. Model rollouts/models/beerpong.xml (our MJCF, embedded into the library at build time).
//
// Context c = (c_x, c_y), the cup's position on the table, valid box [-0.32, 0.32] x [-2.2, -1.2] (the cup body
// goes to (c_x, c_y, 0.84); its axis is 0.132 m behind that point, see the model's header).
//
// Parameters theta (d = 15) = [w (14), L]: L is the movement's duration in seconds; w holds two basis rows of
// seven joint weights (theta[0..6] = row A, theta[7..13] = row B, basis-major), each multiplied by sqrt(0.02).
// The trajectory is the reference's own ProMP on a phase z in [0, 1]: four normalised Gaussians
//   b_i(z) = g_i(z) / sum_j g_j(z),  g_i(z) = exp(-(z - c_i)^2 / (2 * 0.01)),  centres c = (-0.01, 0.33, 0.67, 1.01),
// with weight rows (0, 0, A, B): the first two basis functions carry nothing, so the movement starts at q_start
// and ends near q_start + sqrt(0.02) B. N = int(L / 0.005 + 3.5) points z_k = k / (N - 1), k = 0..N-1;
//   q_des(k) = q_start + sum_i b_i(z_k) W_i,   qd_des(k) = sum_i b_i'(z_k) W_i / D,
// where D = 3.5 in the reference code (a constant where the phase rate 1 / L belongs; REFERENCE DEFECT, kept by
// default since the paper's numbers came from it) and D = L with BeerpongOptions::corrected_velocity.
// q_start = (0, 1.35, 0, 1.18, 0, -0.786, -1.59).
//
// Episode (one physics step of 5 ms per control step). Reset: arm at q_start at rest, the ball in the model's
// start position, one uncontrolled physics step; the ball is put at the ball site with its velocity; the cup moves
// to the context; a second uncontrolled step. (The reference keeps the previous rollout's applied forces during
// these two steps, an artefact of reusing one simulator; we clear them, so an episode does not depend on which
// rollout ran before it in the same worker.) Then N + 500 control steps k = 0, 1, ...: the PD law with gravity and
// Coriolis compensation
//   tau = Kp (q_des(i) - q) + Kd (qd_des(i) - qd) + qfrc_bias,   i = min(k, N - 1),
//   Kp = (200, 300, 100, 100, 10, 10, 2.5), Kd = (3.5, 7.5, 2.5, 1.25, 0.15, 0.15, 0.025),
// written as applied generalised forces (no actuators, no torque limit: the reference defines limits but never
// applies them), with q, qd and qfrc_bias of the state the step starts from; after the trajectory ends the last
// desired position and velocity are kept. While k <= N the ball is carried: after each step its position and
// velocity are set to the ball site's (as of the step's start, the reference's timing); from step N + 1 on it
// flies.
//
// Checks, in this order (the first that applies gives the reward):
//   1. L < 0.1 or L > 1.3:                              R = -30 - 10 (L - bound)^2             (not simulated)
//   2. c outside the box:                               R = -30 - sum of squared violations  (not simulated)
//   3. some q_des(k) >= upper or <= lower joint limit:  R = -30                               (not simulated)
//   4. the simulation becomes unstable:                 R = -30 (unstable = 1)
//   5. a robot link touches "table_contact_geom":       the episode ends, R = -500 (REFERENCE DEFECT: a check meant
//      for robot self-collisions reads the table contact instead; kept by default, table_contact_abort = false
//      lets the episode run on). With our link shapes the arm cannot reach the table (the model's header), so
//      this case needs a modified model (BeerpongOptions::mjcf) to happen.
// Not-simulated rows are not environment samples (TaskOutcome::simulated = 0).
//
// Reward of an episode that ran to its end. Every step k (carried phase included) records the ball's distance
// to the rim site d_top(k) and to the cup-floor site d_bot(k), and the applied generalised forces tau_k (bias
// included); Tbar = mean_k |tau_k|^2. Flags over the whole episode: in_cup = the ball touched the cup floor
// "cup_base_table_contact"; touched = it touched a cup geom, "table_contact_geom" or the wall.
//   in_cup:      R = -(d_bot(T)^2 + 1.5e-4 Tbar)
//   otherwise:   R = -(2 + 2 [not touched] + min_k d_top(k)^2 + 0.5 d_bot(T)^2 + 1e-4 Tbar)
// (SVSL App. C.2 prints the in-cup case without its minus sign; the reference code has it.)
// Success = the ball touches the cup floor at the last step (TaskOutcome::success). distance = d_bot(T) (for
// rows that were not simulated or became unstable: the start posture's d_bot). collision = 1 if a robot link
// touched the table contact box.
//
// Contacts are read from MuJoCo's whole contact list after every step.
//
// Without MuJoCo (MOEPS_WITH_MUJOCO=OFF) the constructor throws std::invalid_argument.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/mixture.h"
#include "moeps/rollouts/mujoco_env.h"
#include "moeps/rollouts/task.h"

namespace moeps {

struct BeerpongOptions {
  std::string name = "beerpong";
  // The reference's defects, reproduced by default (see the header above).
  bool corrected_velocity = false;  // qd_des divided by L instead of 3.5
  bool table_contact_abort = true;  // a link touching the table contact box ends the episode with -500
  double duration_lower = 0.1, duration_upper = 1.3;  // valid L (s)
  double weight_scale = 0.1414213562373095;           // sqrt(0.02)
  int flight_steps = 500;                             // steps after the trajectory's N
  double invalid_punishment = 30.0;                   // the -30 of checks 1-4
  double duration_slope = 10.0;                       // -10 (L - bound)^2
  double table_contact_punishment = 500.0;
  double max_velocity = 1e3;  // |qvel| bound of the instability test (rad/s, m/s)
  // MJCF text of the model; empty: the embedded rollouts/models/beerpong.xml. Another model must have the same
  // names (the seven WAM joints, ball_x/y/z, ball_site, mocap body "cup", the cup geoms, sites and
  // "table_contact_geom", "wall"); tests use it to make the table reachable or the simulation unstable.
  std::string mjcf;

  bool IsValid(std::string* why) const;
};

class Beerpong : public Task {
 public:
  static constexpr int kJoints = 7;

  explicit Beerpong(BeerpongOptions options = {});
  ~Beerpong() override;

  std::string name() const override { return options_.name; }
  int context_dim() const override { return 2; }
  int parameter_dim() const override { return 2 * kJoints + 1; }
  const Eigen::VectorXd& context_lower() const override { return lower_; }
  const Eigen::VectorXd& context_upper() const override { return upper_; }
  // Not a distance test: success is the ball on the cup floor at the last step. This value (the ball's radius
  // plus 1 mm) is only what distance = d_bot(T) reads for a ball lying on the floor's centre.
  double success_distance() const override { return 0.026; }
  // The last step's contact flag (TaskOutcome::success).
  Eigen::VectorXi Success(const TaskOutcome& outcome) const override;
  std::string SuccessDescription() const override { return "ball on the cup floor at the last step"; }
  const BeerpongOptions& options() const { return options_; }

  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out) const override;
  std::unique_ptr<TaskWorker> MakeWorker() const override;
  bool deterministic() const override { return true; }  // MuJoCo episodes without noise

  // The desired trajectory of theta (N x 7 positions and velocities; N from theta's L). theta must have a
  // duration in [duration_lower, duration_upper] (std::invalid_argument otherwise).
  void DesiredTrajectory(const Eigen::Ref<const Eigen::VectorXd>& theta, Eigen::MatrixXd* q, Eigen::MatrixXd* qd) const;
  // N of a duration L.
  static int TrajectoryLength(double duration);
  // Checks 1-3 for one row: true if it is to be simulated; otherwise *punishment is its reward and *reason
  // names the check ("duration", "context", "joint-limits"). Check 3 builds the desired trajectory: q and qd,
  // if given, receive it (whenever the duration and the context passed), so a caller need not build it again.
  bool PassesPreChecks(const Eigen::Ref<const Eigen::VectorXd>& context, const Eigen::Ref<const Eigen::VectorXd>& theta,
                       double* punishment, std::string* reason = nullptr, Eigen::MatrixXd* q = nullptr,
                       Eigen::MatrixXd* qd = nullptr) const;

  static const Eigen::Matrix<double, 7, 1>& StartPosture();
  static const Eigen::Matrix<double, 7, 1>& Kp();
  static const Eigen::Matrix<double, 7, 1>& Kd();
  const Eigen::VectorXd& joint_lower() const { return joint_lower_; }
  const Eigen::VectorXd& joint_upper() const { return joint_upper_; }
  const std::shared_ptr<const MujocoModel>& model() const { return model_; }

  // One episode's time series (for pictures and `moeps replay`): per control step the time, the joint
  // positions, the ball's position, and the flags. Rows that fail checks 1-3 give empty series.
  struct Trace {
    std::vector<double> time;
    std::vector<Eigen::Matrix<double, 7, 1>> q;
    std::vector<Eigen::Vector3d> ball;
    std::vector<double> torque_sq;  // |tau_k|^2 of the applied generalised forces (bias included)
    bool in_cup = false, touched = false, success = false, table_contact = false, unstable = false;
    double reward = 0.0;
    // The ball's path once released (from control step N + 1 on) until it first touches the cup floor: the
    // onsets of its contacts with the table ('T': "table_contact_geom" or the table below it) and the wall ('W'),
    // in order. Empty for a direct throw. Touches of the cup's staves and rim are not part of the path.
    std::string bounces;
  };
  // A path's name for reports: "direct", or the bounces spelt out ("table", "table-wall", "table-table", ...).
  static std::string BallPathName(const std::string& bounces);
  Trace Replay(const Eigen::Ref<const Eigen::VectorXd>& context, const Eigen::Ref<const Eigen::VectorXd>& theta) const;
  // The model's qpos (nq) of a trace step: the arm at q, the ball at ball. For pictures (render/offscreen.h).
  Eigen::VectorXd StateQpos(const Eigen::Matrix<double, 7, 1>& q, const Eigen::Vector3d& ball) const;
  // The cup body's position for a context (the model's only mocap body).
  static Eigen::Vector3d CupPosition(const Eigen::Vector2d& context) { return {context[0], context[1], 0.84}; }

  // The benchmark floor: one episode per row as a bare MuJoCo loop on the same model (the same PD law inline,
  // the same ball carrying, no checks, no contact scan, no rewards). Returns the wall-clock seconds.
  double BareLoop(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                  double* checksum = nullptr) const;

 private:
  friend class BeerpongWorker;
  BeerpongOptions options_;
  Eigen::VectorXd lower_, upper_, joint_lower_, joint_upper_;
  std::shared_ptr<const MujocoModel> model_;
  // Ids in the model.
  std::vector<int> qpos_adr_, dof_adr_;
  int ball_qpos_ = -1, ball_dof_ = -1, ball_site_ = -1, cup_mocap_ = -1, rim_site_ = -1, floor_site_ = -1;
  int ball_geom_ = -1, cup_floor_geom_ = -1, table_contact_geom_ = -1, table_geom_ = -1, wall_geom_ = -1;
  std::vector<char> is_cup_geom_, is_robot_geom_;
};

std::unique_ptr<Task> MakeBeerpong(const BeerpongOptions& options = {});

// The distinct ball paths of a skill library at some cup positions (SVSL App. C.2.1's comparison): per context,
// `draws` components drawn from the gating pi(o|c) (one stream fixed by the seed), each executing its mean; the
// successful draws grouped by their ball path (Beerpong::Trace::bounces). Each distinct component is simulated
// once per context (the episode is deterministic) and counts for every draw that picked it.
struct BallPathsAtContext {
  Eigen::Vector2d context = Eigen::Vector2d::Zero();
  int draws = 0, successes = 0;
  int components = 0;  // distinct components drawn
  // (path name, successful draws), most frequent first, ties by name.
  std::vector<std::pair<std::string, int>> paths;
};
std::vector<BallPathsAtContext> BeerpongBallPaths(const Mixture& model, const Beerpong& task,
                                                  const Eigen::Ref<const Eigen::MatrixXd>& contexts, int draws,
                                                  std::uint64_t seed);
// The twelve cup positions of that comparison: the centres of a 4 x 3 partition of the context box.
Eigen::MatrixXd BallPathContexts(const Beerpong& task);

}  // namespace moeps
