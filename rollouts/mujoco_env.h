// A small wrapper over MuJoCo 2.2 (docs/formulas.md Sec. 8): one immutable model shared by all workers, one
// simulation state (mjData) per worker, and steps that report instabilities instead of propagating them.
//
//   auto model = MujocoModel::FromString(moeps::mjcf::reacher5);   // or MujocoModel::FromFile("arm.xml")
//   MujocoEnv env(model);                                           // one per thread
//   env.Reset();
//   SimStatus s = env.Step(ctrl, /*substeps=*/2);                   // kOk, or why the state is unusable
//
// MuJoCo's process-wide handlers are installed once (thread-safe, on the first load): mju_user_error throws
// std::runtime_error (instead of exiting the process), mju_user_warning only counts (MuJoCo's default writes
// MUJOCO_LOG.TXT and prints). Steps catch MuJoCo errors and report SimStatus::kError. Loads are serialised by a
// mutex; MuJoCo 2.2's model compiler temporarily replaces the process-wide handlers while it runs, so load
// models before starting parallel rollouts (the tasks load theirs in their constructors).
//
// Instability detection after every substep (Step, StepPd):
//   kWarning         a MuJoCo warning counter of mjData increased (bad qpos/qvel/qacc, singular inertia, full
//                    contact/constraint buffers). MuJoCo resets the state on bad numbers, so without this check a
//                    diverged episode would silently restart from the model's qpos0;
//   kNonFinite       qpos, qvel or qacc holds a NaN/Inf (or the controls given were not finite: nothing is
//                    stepped then);
//   kVelocityBound   some |qvel| > MujocoEnvOptions::max_velocity (divergence before MuJoCo's own 1e10 test);
//   kError           MuJoCo raised an error (mju_error) during the step.
// After a non-kOk status the state is unusable until Reset() or SetState(); further steps return the same
// status without simulating. status() keeps it; instabilities() counts them over the env's life.
//
// Without MuJoCo (MOEPS_WITH_MUJOCO=OFF) every function here but MujocoAvailable() throws std::runtime_error.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/rollouts/pd_control.h"

// MuJoCo's own types (mjModel, mjData), only named here: code that uses raw_model()/raw_data() includes
// <mujoco/mujoco.h> itself (and lives in a *_mujoco.cc file).
struct mjModel_;
struct mjData_;

namespace moeps {

// True if this build of moeps has MuJoCo.
bool MujocoAvailable();
// "2.2.2" (the library's mj_version()); throws without MuJoCo.
std::string MujocoVersion();

enum class SimStatus { kOk = 0, kNonFinite, kWarning, kVelocityBound, kError };
// "ok", "non-finite", "warning", "velocity-bound", "error".
const char* SimStatusName(SimStatus status);

// A loaded model. Immutable after loading; share it between threads with std::shared_ptr.
class MujocoModel {
 public:
  // An actuator that drives one joint directly (a motor): the joint's position/velocity addresses, the gear and
  // the control range (the torque limits are gear * ctrl range).
  struct JointMotor {
    int actuator = -1, joint = -1, qpos_adr = -1, dof_adr = -1;
    double gear = 1.0, ctrl_lower = 0.0, ctrl_upper = 0.0;
    bool ctrl_limited = false;
  };

  // Loads MJCF text through an in-memory VFS (file name `name`; the model may not include other files).
  // Throws std::invalid_argument with MuJoCo's parser message for a bad model.
  static std::shared_ptr<const MujocoModel> FromString(const std::string& xml, const std::string& name = "model.xml");
  // Loads an MJCF (or MJB) file. Throws std::invalid_argument naming the file and MuJoCo's message.
  static std::shared_ptr<const MujocoModel> FromFile(const std::string& path);
  ~MujocoModel();
  MujocoModel(const MujocoModel&) = delete;
  MujocoModel& operator=(const MujocoModel&) = delete;

  int nq() const;
  int nv() const;
  int nu() const;
  int nsite() const;
  int nmocap() const;
  double timestep() const;
  // Ids by name; std::invalid_argument naming the kind and the name if there is none.
  int JointId(const std::string& name) const;
  int SiteId(const std::string& name) const;
  int BodyId(const std::string& name) const;
  // The joint's limits (limited = false: the range is meaningless) and qpos address.
  bool JointLimited(int joint) const;
  Eigen::Vector2d JointRange(int joint) const;
  // The mocap index of a body, -1 if it is not a mocap body.
  int MocapId(int body) const;
  // Every actuator as a joint motor, in actuator order. Throws std::invalid_argument if some actuator is not
  // a plain motor on a hinge or slide joint (no dynamics, fixed gain, no bias): the PD mapping needs that.
  std::vector<JointMotor> JointMotors() const;

  const mjModel_* raw() const;

 private:
  MujocoModel();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct MujocoEnvOptions {
  // |qvel| beyond this (any entry) is a divergence (SimStatus::kVelocityBound). > 0.
  double max_velocity = 1e3;
};

// One contact of the current state.
struct MujocoContact {
  int geom1 = -1, geom2 = -1;
  double dist = 0.0;  // penetration < 0
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
};

// The simulation state of one worker. Not thread-safe itself; one per thread.
class MujocoEnv {
 public:
  explicit MujocoEnv(std::shared_ptr<const MujocoModel> model, MujocoEnvOptions options = {});
  ~MujocoEnv();
  MujocoEnv(const MujocoEnv&) = delete;
  MujocoEnv& operator=(const MujocoEnv&) = delete;

  const MujocoModel& model() const { return *model_; }

  // mj_resetData + mj_forward: the model's qpos0, zero velocity, controls and warnings; status() = kOk.
  void Reset();
  // Sets qpos (nq) and qvel (nv), then mj_forward; status() = kOk (the next step checks the new state).
  // std::invalid_argument for wrong sizes. Non-finite values are accepted (to test the detection).
  void SetState(const Eigen::Ref<const Eigen::VectorXd>& qpos, const Eigen::Ref<const Eigen::VectorXd>& qvel);
  // Moves a mocap body (e.g. a goal marker), no forward pass needed for dynamics.
  void SetMocapPosition(int mocap, const Eigen::Vector3d& pos);

  // Holds ctrl (nu entries; MuJoCo clips to ctrlrange) for `substeps` mj_step calls. Checks after each one.
  SimStatus Step(const Eigen::Ref<const Eigen::VectorXd>& ctrl, int substeps = 1);

  // PD tracking with gravity compensation (rollouts/pd_control.h) over the joint motors `motors` (one entry
  // per controller joint, as returned by MujocoModel::JointMotors): the controls are computed from the current
  // state's qpos, qvel and bias forces qfrc_bias (mj_step1, so they are fresh), mapped to ctrl = tau / gear,
  // clipped to the control range, and held for `substeps` steps (mj_step2, then mj_step). The applied controls
  // are written to *ctrl (motors.size()) if not null.
  SimStatus StepPd(const PdController& pd, const std::vector<MujocoModel::JointMotor>& motors,
                   const Eigen::Ref<const Eigen::VectorXd>& q_des, const Eigen::Ref<const Eigen::VectorXd>& qd_des,
                   int substeps, Eigen::VectorXd* ctrl = nullptr);

  // One physics step around a caller's control law: mj_step1 (positions, velocities, contacts and bias forces
  // qfrc_bias of the current state), then control(raw_data()) writes ctrl, qfrc_applied or xfrc_applied from
  // them, then mj_step2; checked like Step(). control returning false (its forces were not finite) ends the
  // step with kNonFinite before integrating. After the step the poses and contacts MuJoCo holds are those of
  // the state the step started from.
  SimStatus StepControlled(const std::function<bool(mjData_*)>& control);
  // Recomputes positions (site/body poses) of the current state (mj_kinematics): after Step/StepPd the poses
  // MuJoCo holds are those before the last integration.
  void UpdateKinematics();

  Eigen::Map<const Eigen::VectorXd> qpos() const;
  Eigen::Map<const Eigen::VectorXd> qvel() const;
  Eigen::Map<const Eigen::VectorXd> qacc() const;
  Eigen::Map<const Eigen::VectorXd> qfrc_bias() const;
  Eigen::Map<const Eigen::VectorXd> ctrl() const;
  // World position of a site as of the last forward pass / UpdateKinematics().
  Eigen::Vector3d SitePosition(int site) const;
  double time() const;
  int ncon() const;
  MujocoContact contact(int i) const;
  // Sum over MuJoCo's warning counters of this mjData (reset by Reset()).
  int WarningCount() const;

  SimStatus status() const { return status_; }
  // Non-kOk statuses over the env's life (not reset by Reset()).
  long instabilities() const { return instabilities_; }
  // The message of the last MuJoCo error caught in a step (empty if none).
  const std::string& last_error() const { return last_error_; }

  mjData_* raw_data() { return data_; }
  const mjData_* raw_data() const { return data_; }

 private:
  SimStatus Check(int warnings_before);
  SimStatus Fail(SimStatus s);
  // `steps` mj_step calls, each followed by Check().
  SimStatus Substeps(int steps, int warnings_before);
  // Runs f; a MuJoCo error (thrown by our handler) ends the episode with kError instead of propagating. A template
  // (defined in the one file that calls it), not a std::function: StepPd's closure is too large for the function's
  // small buffer and cost a heap allocation on every control step.
  template <class F>
  SimStatus Guarded(F&& f);

  std::shared_ptr<const MujocoModel> model_;
  MujocoEnvOptions options_;
  mjData_* data_ = nullptr;
  SimStatus status_ = SimStatus::kOk;
  long instabilities_ = 0;
  std::string last_error_;
  Eigen::VectorXd tau_;  // StepPd's torque buffer
};

}  // namespace moeps
