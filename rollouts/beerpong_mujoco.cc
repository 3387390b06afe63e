// The beer-pong task (rollouts/beerpong.h) on MuJoCo.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/common/check.h"
#include "moeps/models/linalg.h"
#include "moeps/rollouts/beerpong.h"
#include "moeps_config/mjcf_beerpong.h"

namespace moeps {

namespace {

const char* const kJointNames[Beerpong::kJoints] = {"base_yaw_joint",    "shoulder_pitch_joint", "shoulder_yaw_joint",
                                                    "elbow_pitch_joint", "wrist_yaw_joint",      "wrist_pitch_joint",
                                                    "palm_yaw_joint"};
constexpr double kCupHeight = 0.84;  // the cup body's z; the context sets x and y

int GeomId(const mjModel* m, const char* name) {
  const int id = mj_name2id(m, mjOBJ_GEOM, name);
  MOEPS_REQUIRE(id >= 0, "geom", name, "must exist in the beer-pong model");
  return id;
}

}  // namespace

// ------------------------------------------------------------------------------------------------ worker
class BeerpongWorker final : public TaskWorker {
 public:
  explicit BeerpongWorker(const Beerpong& task) : task_(task), env_(task.model_, EnvOptions(task)) {}

  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out) override {
    MOEPS_REQUIRE(out != nullptr, "out", "null", "must point to a TaskOutcome");
    task_.RequireBatch(contexts, theta);
    const Eigen::Index n = contexts.rows();
    out->Resize(n);
    for (Eigen::Index r = 0; r < n; ++r) {
      Episode e = Run(contexts.row(r).transpose(), theta.row(r).transpose(), nullptr);
      out->reward[r] = e.reward;
      out->distance[r] = e.distance;
      out->collision[r] = e.table_contact ? 1 : 0;
      out->context_valid[r] = task_.InContextBox(contexts.row(r).transpose()) ? 1 : 0;
      out->simulated[r] = e.simulated ? 1 : 0;
      out->unstable[r] = e.unstable ? 1 : 0;
      out->success[r] = e.success ? 1 : 0;
    }
  }

  struct Episode {
    double reward = 0.0, distance = 0.0;
    bool simulated = false, unstable = false, success = false, in_cup = false, touched = false, table_contact = false;
  };

  Episode Run(const Eigen::Vector2d& c, const Eigen::VectorXd& theta, Beerpong::Trace* trace) {
    const Beerpong& t = task_;
    const BeerpongOptions& o = t.options_;
    const mjModel* m = t.model_->raw();
    mjData* d = env_.raw_data();
    Episode e;

    // Start state: arm at q_start at rest, the ball where the model puts it, no applied forces, the cup at c.
    env_.Reset();
    const Eigen::Matrix<double, 7, 1>& q0 = Beerpong::StartPosture();
    for (int j = 0; j < Beerpong::kJoints; ++j) d->qpos[t.qpos_adr_[j]] = q0[j];
    env_.SetMocapPosition(t.cup_mocap_, Eigen::Vector3d(c[0], c[1], kCupHeight));
    mj_kinematics(m, d);
    e.distance = Distance(d, t.floor_site_);  // what rows that are not simulated or go unstable report

    double punishment = 0.0;
    if (!t.PassesPreChecks(c, theta, &punishment, nullptr, &q_des_, &qd_des_)) {
      e.reward = punishment;
      return e;
    }
    e.simulated = true;
    const int n = static_cast<int>(q_des_.rows());
    const int steps = n + o.flight_steps;

    // Two uncontrolled steps: the first from q_start, then the ball goes to the ball site and the cup to its
    // context (already placed above: a mocap body moves the cup for the contacts of the next step only).
    const Eigen::VectorXd no_ctrl(0);
    SimStatus st = env_.Step(no_ctrl, 1);
    if (st == SimStatus::kOk) {
      CarryBall(m, d);
      st = env_.Step(no_ctrl, 1);
    }
    if (st != SimStatus::kOk) return Unstable(e);

    double tau_sq_sum = 0.0, min_top_sq = std::numeric_limits<double>::infinity();
    bool floor_now = false;
    if (trace) {
      *trace = Beerpong::Trace();
      trace->time.reserve(steps);
      trace->q.reserve(steps);
      trace->ball.reserve(steps);
    }
    bool was_on_table = false, was_on_wall = false;  // for Trace::bounces
    int k = 0;
    for (; k < steps; ++k) {
      const int i = std::min(k, n - 1);
      double tau_sq = 0.0;
      st = env_.StepControlled([&](mjData* dd) {
        for (int j = 0; j < Beerpong::kJoints; ++j) {
          const int qa = t.qpos_adr_[j], da = t.dof_adr_[j];
          const double tau = Beerpong::Kp()[j] * (q_des_(i, j) - dd->qpos[qa]) +
                             Beerpong::Kd()[j] * (qd_des_(i, j) - dd->qvel[da]) + dd->qfrc_bias[da];
          if (!std::isfinite(tau)) return false;
          dd->qfrc_applied[da] = tau;
          tau_sq += tau * tau;
        }
        return true;
      });
      if (st != SimStatus::kOk) return Unstable(e);
      tau_sq_sum += tau_sq;
      if (k <= n) CarryBall(m, d);
      // The contacts and poses of the state this step started from (the reference reads them after its step).
      floor_now = false;
      bool table_contact = false, on_table = false, on_wall = false;
      for (int ci = 0; ci < d->ncon; ++ci) {
        const int g1 = d->contact[ci].geom1, g2 = d->contact[ci].geom2;
        if (g1 == t.ball_geom_ || g2 == t.ball_geom_) {
          const int other = g1 == t.ball_geom_ ? g2 : g1;
          if (other == t.cup_floor_geom_) floor_now = true;
          if (t.is_cup_geom_[other] || other == t.table_contact_geom_ || other == t.wall_geom_) e.touched = true;
          on_table = on_table || other == t.table_contact_geom_ || other == t.table_geom_;
          on_wall = on_wall || other == t.wall_geom_;
        }
        if ((g1 == t.table_contact_geom_ && t.is_robot_geom_[g2]) ||
            (g2 == t.table_contact_geom_ && t.is_robot_geom_[g1]))
          table_contact = true;
      }
      if (trace && k > n && !e.in_cup && !floor_now) {
        // The path in flight: a contact that was not there at the previous step is a new bounce.
        if (on_table && !was_on_table) trace->bounces += 'T';
        if (on_wall && !was_on_wall) trace->bounces += 'W';
        was_on_table = on_table;
        was_on_wall = on_wall;
      }
      e.in_cup = e.in_cup || floor_now;
      const double top = Distance(d, t.rim_site_);
      min_top_sq = std::min(min_top_sq, top * top);
      e.distance = Distance(d, t.floor_site_);
      if (trace) {
        trace->time.push_back(d->time);
        Eigen::Matrix<double, 7, 1> q;
        for (int j = 0; j < Beerpong::kJoints; ++j) q[j] = d->qpos[t.qpos_adr_[j]];
        trace->q.push_back(q);
        trace->ball.push_back(BallPosition(d));
        trace->torque_sq.push_back(tau_sq);
      }
      if (table_contact) {
        e.table_contact = true;
        if (o.table_contact_abort) {
          e.reward = -o.table_contact_punishment;
          Finish(e, trace);
          return e;
        }
      }
    }
    const double tbar = tau_sq_sum / steps;
    const double bot_sq = e.distance * e.distance;
    if (e.in_cup) e.reward = -(bot_sq + 1.5e-4 * tbar);
    else e.reward = -(2.0 + (e.touched ? 0.0 : 2.0) + min_top_sq + 0.5 * bot_sq + 1e-4 * tbar);
    e.success = floor_now;
    if (!std::isfinite(e.reward)) return Unstable(e);  // cannot happen with the velocity bound; never let it through
    Finish(e, trace);
    return e;
  }

 private:
  static MujocoEnvOptions EnvOptions(const Beerpong& task) {
    MujocoEnvOptions o;
    o.max_velocity = task.options_.max_velocity;
    return o;
  }

  Episode& Unstable(Episode& e) {
    e.unstable = true;
    e.success = false;
    e.reward = -task_.options_.invalid_punishment;
    return e;
  }

  static void Finish(const Episode& e, Beerpong::Trace* trace) {
    if (!trace) return;
    trace->in_cup = e.in_cup;
    trace->touched = e.touched;
    trace->success = e.success;
    trace->table_contact = e.table_contact;
    trace->unstable = e.unstable;
    trace->reward = e.reward;
  }

  Eigen::Vector3d BallPosition(const mjData* d) const {
    const int a = task_.ball_qpos_;
    return Eigen::Vector3d(d->qpos[a], d->qpos[a + 1], d->qpos[a + 2]);
  }

  // Distance from the ball (its joint positions: world coordinates) to a site, as of the last kinematics pass.
  double Distance(const mjData* d, int site) const {
    const double* s = d->site_xpos + 3 * site;
    const int a = task_.ball_qpos_;
    const double dx = d->qpos[a] - s[0], dy = d->qpos[a + 1] - s[1], dz = d->qpos[a + 2] - s[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  }

  // The ball goes to the ball site with the site's linear velocity (both as of the last kinematics/velocity pass).
  void CarryBall(const mjModel* m, mjData* d) const {
    mjtNum v[6];
    mj_objectVelocity(m, d, mjOBJ_SITE, task_.ball_site_, v, 0);  // world frame: (angular, linear)
    const double* s = d->site_xpos + 3 * task_.ball_site_;
    for (int i = 0; i < 3; ++i) {
      d->qpos[task_.ball_qpos_ + i] = s[i];
      d->qvel[task_.ball_dof_ + i] = v[3 + i];
    }
  }

  const Beerpong& task_;
  MujocoEnv env_;
  Eigen::MatrixXd q_des_, qd_des_;
};

// --------------------------------------------------------------------------------------------------- task
Beerpong::Beerpong(BeerpongOptions options) : options_(std::move(options)), lower_(2), upper_(2) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("BeerpongOptions: " + why);
  lower_ << -0.32, -2.2;
  upper_ << 0.32, -1.2;
  model_ = options_.mjcf.empty() ? MujocoModel::FromString(mjcf::beerpong, "beerpong.xml")
                                 : MujocoModel::FromString(options_.mjcf, "beerpong_custom.xml");
  const mjModel* m = model_->raw();
  MOEPS_REQUIRE(m->opt.timestep == 0.005, "model timestep", m->opt.timestep,
                "must be 0.005 s (the trajectory has one point per 5 ms step)");
  qpos_adr_.resize(kJoints);
  dof_adr_.resize(kJoints);
  joint_lower_.resize(kJoints);
  joint_upper_.resize(kJoints);
  for (int j = 0; j < kJoints; ++j) {
    const int id = model_->JointId(kJointNames[j]);
    MOEPS_REQUIRE(m->jnt_type[id] == mjJNT_HINGE && model_->JointLimited(id), kJointNames[j], "joint",
                  "must be a limited hinge");
    qpos_adr_[j] = m->jnt_qposadr[id];
    dof_adr_[j] = m->jnt_dofadr[id];
    const Eigen::Vector2d range = model_->JointRange(id);
    joint_lower_[j] = range[0];
    joint_upper_[j] = range[1];
  }
  const int bx = model_->JointId("ball_x"), by = model_->JointId("ball_y"), bz = model_->JointId("ball_z");
  ball_qpos_ = m->jnt_qposadr[bx];
  ball_dof_ = m->jnt_dofadr[bx];
  MOEPS_REQUIRE(m->jnt_qposadr[by] == ball_qpos_ + 1 && m->jnt_qposadr[bz] == ball_qpos_ + 2, "ball joints", "order",
                "ball_x, ball_y, ball_z must be consecutive");
  // qpos[ball_qpos_ + i] must be the ball's world coordinate i: slide joints along x, y, z of a body in the
  // world frame whose reference positions equal the body's position.
  const int ball_body = m->jnt_bodyid[bx];
  MOEPS_REQUIRE(m->body_parentid[ball_body] == 0, "ball body", "parent", "must be a child of the world body");
  int axis = 0;
  for (int b : {bx, by, bz}) {
    const double* a = m->jnt_axis + 3 * b;
    const bool unit = a[axis] == 1.0 && a[(axis + 1) % 3] == 0.0 && a[(axis + 2) % 3] == 0.0;
    MOEPS_REQUIRE(
        m->jnt_type[b] == mjJNT_SLIDE && m->jnt_bodyid[b] == ball_body && unit &&
            m->qpos0[m->jnt_qposadr[b]] == m->body_pos[3 * ball_body + axis],
        "ball joint", b,
        "must slide along world axis " + std::to_string(axis) + " with its ref equal to the ball body's position");
    ++axis;
  }
  ball_site_ = model_->SiteId("ball_site");
  rim_site_ = model_->SiteId("cup_goal_table");
  floor_site_ = model_->SiteId("cup_goal_final_table");
  const int cup_body = model_->BodyId("cup");
  cup_mocap_ = model_->MocapId(cup_body);
  MOEPS_REQUIRE(cup_mocap_ >= 0, "body 'cup'", "not mocap", "must be a mocap body");
  ball_geom_ = GeomId(m, "ball_geom");
  cup_floor_geom_ = GeomId(m, "cup_base_table_contact");
  table_contact_geom_ = GeomId(m, "table_contact_geom");
  table_geom_ = mj_name2id(m, mjOBJ_GEOM, "table");  // optional (-1 if absent)
  wall_geom_ = GeomId(m, "wall");
  const int robot_root = model_->BodyId("base_link");
  is_cup_geom_.assign(m->ngeom, 0);
  is_robot_geom_.assign(m->ngeom, 0);
  for (int g = 0; g < m->ngeom; ++g) {
    const int body = m->geom_bodyid[g];
    is_cup_geom_[g] = body == cup_body;
    is_robot_geom_[g] = m->body_rootid[body] == robot_root;
  }
}

Beerpong::~Beerpong() = default;

Eigen::VectorXd Beerpong::StateQpos(const Eigen::Matrix<double, 7, 1>& q, const Eigen::Vector3d& ball) const {
  const mjModel* m = model_->raw();
  Eigen::VectorXd qpos = Eigen::Map<const Eigen::VectorXd>(m->qpos0, m->nq);
  for (int j = 0; j < kJoints; ++j) qpos[qpos_adr_[j]] = q[j];
  for (int i = 0; i < 3; ++i) qpos[ball_qpos_ + i] = ball[i];
  return qpos;
}

void Beerpong::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                        const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) const {
  BeerpongWorker worker(*this);
  worker.Evaluate(contexts, theta, out);
}

std::unique_ptr<TaskWorker> Beerpong::MakeWorker() const { return std::make_unique<BeerpongWorker>(*this); }

Beerpong::Trace Beerpong::Replay(const Eigen::Ref<const Eigen::VectorXd>& context,
                                 const Eigen::Ref<const Eigen::VectorXd>& theta) const {
  RequireBatch(context.transpose(), theta.transpose());
  BeerpongWorker worker(*this);
  Trace trace;
  const BeerpongWorker::Episode e = worker.Run(context, theta, &trace);
  trace.reward = e.reward;
  trace.unstable = e.unstable;
  return trace;
}

double Beerpong::BareLoop(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                          const Eigen::Ref<const Eigen::MatrixXd>& theta, double* checksum) const {
  RequireBatch(contexts, theta);
  const Eigen::Index rows = theta.rows();
  std::vector<Eigen::MatrixXd> qs(rows), qds(rows);
  for (Eigen::Index r = 0; r < rows; ++r) DesiredTrajectory(theta.row(r).transpose(), &qs[r], &qds[r]);
  const mjModel* m = model_->raw();
  mjData* d = mj_makeData(m);
  const Eigen::Matrix<double, 7, 1>& q0 = StartPosture();
  const Eigen::Matrix<double, 7, 1>& kp = Kp();
  const Eigen::Matrix<double, 7, 1>& kd = Kd();
  double sum = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  auto carry = [&] {
    mjtNum v[6];
    mj_objectVelocity(m, d, mjOBJ_SITE, ball_site_, v, 0);
    for (int i = 0; i < 3; ++i) {
      d->qpos[ball_qpos_ + i] = d->site_xpos[3 * ball_site_ + i];
      d->qvel[ball_dof_ + i] = v[3 + i];
    }
  };
  for (Eigen::Index r = 0; r < rows; ++r) {
    const Eigen::MatrixXd& q = qs[r];
    const Eigen::MatrixXd& qd = qds[r];
    const int n = static_cast<int>(q.rows());
    mj_resetData(m, d);
    for (int j = 0; j < kJoints; ++j) d->qpos[qpos_adr_[j]] = q0[j];
    d->mocap_pos[3 * cup_mocap_] = contexts(r, 0);
    d->mocap_pos[3 * cup_mocap_ + 1] = contexts(r, 1);
    d->mocap_pos[3 * cup_mocap_ + 2] = kCupHeight;
    mj_step(m, d);
    carry();
    mj_step(m, d);
    for (int k = 0; k < n + options_.flight_steps; ++k) {
      const int i = std::min(k, n - 1);
      mj_step1(m, d);
      for (int j = 0; j < kJoints; ++j) {
        const int qa = qpos_adr_[j], da = dof_adr_[j];
        d->qfrc_applied[da] = kp[j] * (q(i, j) - d->qpos[qa]) + kd[j] * (qd(i, j) - d->qvel[da]) + d->qfrc_bias[da];
      }
      mj_step2(m, d);
      if (k <= n) carry();
    }
    sum += d->qpos[ball_qpos_ + 2];
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  mj_deleteData(d);
  if (checksum) *checksum = sum;
  return seconds;
}

}  // namespace moeps
