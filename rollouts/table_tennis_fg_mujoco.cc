// Di-SkilL's table tennis (rollouts/table_tennis_fg.h) on MuJoCo.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "moeps/common/check.h"
#include "moeps/rollouts/table_tennis_fg.h"
#include "moeps_config/mjcf_table_tennis.h"

namespace moeps {

std::unique_ptr<ProDMP> MakeTableTennisFgPrimitive();  // table_tennis_fg.cc

namespace {
constexpr int kJoints = 7;
constexpr int kBallQpos = 7;
constexpr double kGear[kJoints] = {150, 125, 40, 60, 5, 5, 2};
constexpr double kKp[kJoints] = {0.5, 2.0, 1.0, 2.0, 0.5, 2.0, 0.5};  // 0.5 (1, 4, 2, 4, 1, 4, 1)
constexpr double kKd[kJoints] = {0.05, 0.2, 0.1, 0.2, 0.05, 0.2, 0.05};
constexpr double kUnstableReward = -25.0;

int GeomId(const mjModel* m, const char* name) {
  const int id = mj_name2id(m, mjOBJ_GEOM, name);
  MOEPS_REQUIRE(id >= 0, std::string("geom '") + name + "'", "missing", "the table-tennis scene must have it");
  return id;
}

// The SVSL scene with its position servos replaced by fancy_gym's torque motors (and the keyframe's controls
// by zeros).
std::string MotorScene() {
  std::string text = mjcf::table_tennis;
  const std::size_t a = text.find("<actuator>"), b = text.find("</actuator>");
  MOEPS_REQUIRE(a != std::string::npos && b != std::string::npos, "table-tennis scene", "no <actuator> block",
                "the embedded scene must have one");
  const char* joints[kJoints] = {"base_yaw_joint",  "shoulder_pitch_joint", "shoulder_yaw_joint", "elbow_pitch_joint",
                                 "wrist_yaw_joint", "wrist_pitch_joint",    "palm_yaw_joint"};
  std::string motors = "<actuator>\n";
  for (int j = 0; j < kJoints; ++j)
    motors += std::string("    <motor name=\"") + joints[j] + "_motor\" joint=\"" + joints[j] + "\" gear=\"" +
              std::to_string(static_cast<int>(kGear[j])) + "\" ctrllimited=\"true\" ctrlrange=\"-1 1\"/>\n";
  text.replace(a, b - a, motors + "  ");
  const std::string servo_ctrl = "ctrl=\"0 0 0 1.5 0 0 1.5\"";
  const std::size_t c = text.find(servo_ctrl);
  MOEPS_REQUIRE(c != std::string::npos, "table-tennis scene keyframe", "no servo controls", "expected " + servo_ctrl);
  text.replace(c, servo_ctrl.size(), "ctrl=\"0 0 0 0 0 0 0\"");
  return text;
}
}  // namespace

class TableTennisFgWorker final : public TaskWorker {
 public:
  explicit TableTennisFgWorker(const TableTennisFg& task) : task_(task), env_(task.model_) {}

  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out) override {
    MOEPS_REQUIRE(out != nullptr, "out", "null", "must point to a TaskOutcome");
    task_.RequireBatch(contexts, theta);
    out->Resize(contexts.rows());
    for (Eigen::Index r = 0; r < contexts.rows(); ++r)
      Row(contexts.row(r).transpose(), theta.row(r).transpose(), out, r);
  }

 private:
  // The ball's contacts of this step, in one pass over the whole contact list.
  struct BallContacts {
    bool racket = false, table = false, floor = false;
  };
  BallContacts Contacts(const mjData* d) const {
    BallContacts bc;
    const int ball = task_.ball_geom_;
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const int other = c.geom1 == ball ? c.geom2 : (c.geom2 == ball ? c.geom1 : -1);
      if (other < 0) continue;
      bc.racket = bc.racket || other == task_.bat_ || other == task_.bat_back_;
      bc.table = bc.table || other == task_.table_;
      bc.floor = bc.floor || other == task_.floor_;
    }
    return bc;
  }

  void Row(const Eigen::VectorXd& c, const Eigen::VectorXd& theta, TaskOutcome* out, Eigen::Index r) {
    out->collision[r] = 0;
    out->distance[r] = kTableTennisNoLanding;
    out->context_valid[r] = task_.ContextInRegion(c) ? 1 : 0;
    double punishment = 0.0;
    if (!task_.PreCheck(theta, &punishment, &q_des_, &qd_des_)) {
      out->reward[r] = punishment;
      out->simulated[r] = 0;
      return;
    }
    const mjModel* m = task_.model_->raw();
    mjData* d = env_.raw_data();
    env_.Reset();
    const Eigen::Vector3d p0 = task_.BallStart(c), v0 = task_.BallVelocity(c);
    const Eigen::Vector2d goal = task_.Goal(c);
    try {
      mj_resetDataKeyframe(m, d, 0);
      for (int i = 0; i < 3; ++i) {
        d->qpos[kBallQpos + i] = p0[i];
        d->qvel[kBallQpos + i] = v0[i];
      }
      mj_forward(m, d);
    } catch (const std::runtime_error&) {
      Unstable(out, r);
      return;
    }
    const int ball = task_.ball_geom_, bat = task_.bat_;
    bool hit = false, landed = false, on_table = false;
    double d_rb = 1e300, goal_min = 1e300;
    Eigen::Vector2d landing = Eigen::Vector2d::Zero();
    for (int k = 0; k < task_.options_.max_steps && !landed; ++k) {
      for (int j = 0; j < kJoints; ++j) {
        const double a = kKp[j] * (q_des_(k, j) - d->qpos[j]) + kKd[j] * (qd_des_(k, j) - d->qvel[j]);
        ctrl_[j] = std::clamp(a, -1.0, 1.0);
      }
      for (int s = 0; s < TableTennisFg::kFrameSkip && !landed; ++s) {
        if (env_.Step(ctrl_, 1) != SimStatus::kOk) {
          Unstable(out, r);
          return;
        }
        // The state this physics step's forward pass measured.
        const Eigen::Map<const Eigen::Vector3d> b(d->geom_xpos + 3 * ball), pb(d->geom_xpos + 3 * bat);
        d_rb = std::min(d_rb, (b - pb).norm());
        goal_min = std::min(goal_min, (b.head<2>() - goal).squaredNorm());
        const BallContacts bc = Contacts(d);
        if (bc.racket) hit = true;
        const bool floor_contact = bc.floor;
        const bool table_contact = hit && bc.table;
        if (floor_contact || table_contact) {
          landed = true;
          on_table = table_contact;
          landing = b.head<2>();
        }
      }
    }
    const double rb = 1.0 - std::tanh(d_rb * d_rb);
    double reward = 0.0;
    if (!hit) {
      reward = 0.2 * rb;
    } else if (!landed) {
      reward = 2.0 * rb + 1.0 - std::tanh(goal_min);
    } else {
      const double e = (landing - goal).squaredNorm();
      reward = 2.0 * rb + 4.0 * (1.0 - std::tanh(e)) + (landing.x() < 0.0 ? 1.0 : 0.0);
    }
    const bool table_landing = hit && landed && on_table;
    const double dist = (landing - goal).norm();
    out->reward[r] = reward;
    out->distance[r] = table_landing ? dist : kTableTennisNoLanding;
    out->success[r] = table_landing && landing.x() < 0.0 && dist < task_.options_.success_distance ? 1 : 0;
  }

  void Unstable(TaskOutcome* out, Eigen::Index r) {
    out->reward[r] = kUnstableReward;
    out->unstable[r] = 1;
  }

  const TableTennisFg& task_;
  MujocoEnv env_;
  Eigen::MatrixXd q_des_, qd_des_;
  Eigen::VectorXd ctrl_ = Eigen::VectorXd::Zero(kJoints);
};

TableTennisFg::TableTennisFg(TableTennisFgOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("TableTennisFgOptions: " + why);
  lower_.resize(context_dim());
  upper_.resize(context_dim());
  if (options_.five_d) {
    lower_ << -1.0, -0.65, 1.5, -1.0, -0.65;
    upper_ << -0.2, 0.65, 4.0, -0.2, 0.65;
  } else {
    lower_ << -1.0, -0.65, -1.0, -0.65;
    upper_ << -0.2, 0.65, -0.2, 0.65;
  }
  dmp_ = MakeTableTennisFgPrimitive();
  model_ = MujocoModel::FromString(MotorScene(), "table_tennis_motors.xml");
  const mjModel* m = model_->raw();
  MOEPS_REQUIRE(std::fabs(m->opt.timestep - kTimestep) < 1e-15, "scene timestep", m->opt.timestep, "must be 0.002 s");
  MOEPS_REQUIRE(m->nu == kJoints, "scene nu", m->nu, "must be 7 (one motor per arm joint)");
  for (int a = 0; a < kJoints; ++a)
    MOEPS_REQUIRE(m->actuator_trnid[2 * a] >= 0 && m->jnt_qposadr[m->actuator_trnid[2 * a]] == a,
                  "motor " + std::to_string(a), "misplaced", "must drive arm hinge qpos[" + std::to_string(a) + "]");
  ball_geom_ = GeomId(m, "ball_geom");
  bat_ = GeomId(m, "bat");
  bat_back_ = GeomId(m, "bat_back");
  table_ = GeomId(m, "table");
  floor_ = GeomId(m, "floor");
}

void TableTennisFg::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                             const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) const {
  TableTennisFgWorker worker(*this);
  worker.Evaluate(contexts, theta, out);
}

std::unique_ptr<TaskWorker> TableTennisFg::MakeWorker() const { return std::make_unique<TableTennisFgWorker>(*this); }

}  // namespace moeps
