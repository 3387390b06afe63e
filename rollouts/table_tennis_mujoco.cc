// The table-tennis task (rollouts/table_tennis.h) on MuJoCo.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "moeps/common/check.h"
#include "moeps/models/linalg.h"
#include "moeps/rollouts/table_tennis.h"
#include "moeps_config/mjcf_table_tennis.h"

namespace moeps {

namespace {
constexpr int kJoints = 7;
constexpr int kBallQpos = 7;  // qpos[7..9] / qvel[7..9]: the ball's slide joints (world x, y, z)

int GeomId(const mjModel* m, const char* name) {
  const int id = mj_name2id(m, mjOBJ_GEOM, name);
  MOEPS_REQUIRE(id >= 0, std::string("geom '") + name + "'", "missing", "the table-tennis scene must have it");
  return id;
}
}  // namespace

// ------------------------------------------------------------------------------------------------ worker
class TableTennisWorker final : public TaskWorker {
 public:
  explicit TableTennisWorker(const TableTennis& task) : task_(task), env_(task.model_) {}

  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out) override {
    MOEPS_REQUIRE(out != nullptr, "out", "null", "must point to a TaskOutcome");
    task_.RequireBatch(contexts, theta);
    const Eigen::Index n = contexts.rows();
    out->Resize(n);
    for (Eigen::Index r = 0; r < n; ++r) Row(contexts.row(r).transpose(), theta.row(r).transpose(), out, r);
  }

  TableTennisEpisode Simulate(const Eigen::Vector2d& target, const Eigen::Vector3d& ball_pos,
                              const Eigen::Vector3d& ball_vel, const Eigen::Ref<const Eigen::MatrixXd>& q_des,
                              Eigen::MatrixXd* trace) {
    const mjModel* m = task_.model_->raw();
    mjData* d = env_.raw_data();
    // Full reset to the start keyframe (arm at rest at q0, servos at q0, no applied forces, no warm start),
    // the ball placed, and a forward pass for the start state's qfrc_bias (the first step's compensation).
    TableTennisEpisode ep;
    env_.Reset();  // status kOk, warnings cleared
    try {
      mj_resetDataKeyframe(m, d, 0);
      for (int i = 0; i < 3; ++i) {
        d->qpos[kBallQpos + i] = ball_pos[i];
        d->qvel[kBallQpos + i] = ball_vel[i];
      }
      mj_forward(m, d);
    } catch (const std::runtime_error&) {
      ep.status = SimStatus::kError;
      ep.reward = -1.0;
      if (trace) trace->resize(0, 13);
      return ep;
    }

    const Eigen::Matrix<double, 7, 1>& lo = TableTennis::ClipLow();
    const Eigen::Matrix<double, 7, 1>& hi = TableTennis::ClipHigh();
    const bool first_only = task_.options_.first_contact_only;
    const double success_distance = task_.options_.success_distance;
    const int n = static_cast<int>(q_des.rows());
    if (trace) trace->resize(n, 13);
    double best = -1e7;  // the reference's starting value; the first step always raises it (r_k >= 0)
    double d_hit = 1000.0;
    bool decided = false, table_seen = false, floor_seen = false;
    for (int k = 0; k < n; ++k) {
      double q_now[kJoints];  // the arm's positions of the state this step measures
      for (int j = 0; j < kJoints; ++j) q_now[j] = d->qpos[j];
      for (int j = 0; j < kJoints; ++j) ctrl_[j] = std::min(std::max(q_des(k, j), lo[j]), hi[j]);
      // The bias MuJoCo holds now: the start state's at k = 0, the previous step's state's afterwards
      // (REFERENCE: its step loop writes qfrc_applied from this one-step-old bias before each mj_step).
      for (int j = 0; j < kJoints; ++j) d->qfrc_applied[j] = d->qfrc_bias[j];
      const SimStatus st = env_.Step(ctrl_, 1);
      if (st != SimStatus::kOk) {
        ep.status = st;
        ep.steps = k + 1;
        ep.reward = -1.0;
        ep.success = false;
        ep.table_first = ep.floor_first = false;
        ep.landing_distance = kTableTennisNoLanding;
        if (trace) trace->conservativeResize(k, 13);
        return ep;
      }
      // Everything below is of the state before this step's integration (mj_step's forward pass).
      const Eigen::Map<const Eigen::Vector3d> ball(d->xpos + 3 * task_.ball_body_);
      const Eigen::Map<const Eigen::Vector3d> paddle(d->site_xpos + 3 * task_.paddle_);
      if (trace) {
        for (int j = 0; j < kJoints; ++j) (*trace)(k, j) = q_now[j];
        trace->block<1, 3>(k, 7) = ball.transpose();
        trace->block<1, 3>(k, 10) = paddle.transpose();
      }

      if (!ep.hit && InContact(d, task_.bat_, first_only)) {
        ep.hit = true;
        ep.hit_step = k;
      }
      // d_hit: running minimum over all steps, unsquared (REFERENCE; the paper writes tanh of squared distances).
      d_hit = std::min(d_hit, (ball - paddle).norm());
      double r = (ep.hit ? 2.0 : 0.2) * (1.0 - std::tanh(d_hit));
      if (ep.hit) {
        const Eigen::Vector2d xy(ball.x(), ball.y());
        // d_virt matters only for the floor decision: kept up to it.
        if (!decided && ball.z() > 0.78 && ball.z() < 0.8)
          ep.virtual_distance = std::min(ep.virtual_distance, (xy - target).norm());
        table_seen = table_seen || InContact(d, task_.table_, first_only);
        floor_seen = floor_seen || InContact(d, task_.floor_, first_only);
        if (!decided) {
          if (table_seen) {
            decided = true;
            ep.table_first = true;
            ep.landing_step = k;
            ep.landing_xy = xy;
            ep.landing_distance = (xy - target).norm();
            r += 4.0 * (1.0 - std::tanh(ep.landing_distance)) + (xy.x() < 0.0 ? 1.0 : 0.0);
            ep.success = xy.x() < 0.0 && ep.landing_distance < success_distance;
          } else if (floor_seen) {
            decided = true;
            ep.floor_first = true;
            ep.landing_step = k;
            r += 1.0 - std::tanh(ep.virtual_distance);
          }
        }
      }
      best = std::max(best, r);
    }
    ep.steps = n;
    ep.reward = best;
    ep.hit_distance = d_hit;
    if (!ep.table_first) ep.landing_distance = kTableTennisNoLanding;
    return ep;
  }

 private:
  // A contact between the ball and geom g in the current contact list: the whole list, or (REFERENCE QUIRK,
  // first_contact_only) only its first entry, as the reference's test, which returns after entry 0.
  bool InContact(const mjData* d, int g, bool first_only) const {
    const int n = first_only ? std::min(d->ncon, 1) : d->ncon;
    const int ball = task_.ball_geom_;
    for (int i = 0; i < n; ++i) {
      const mjContact& c = d->contact[i];
      if ((c.geom1 == ball && c.geom2 == g) || (c.geom1 == g && c.geom2 == ball)) return true;
    }
    return false;
  }

  void Row(const Eigen::VectorXd& c, const Eigen::VectorXd& theta, TaskOutcome* out, Eigen::Index r) {
    out->collision[r] = 0;
    out->distance[r] = kTableTennisNoLanding;
    // Checks 1-3 (TableTennis::PreCheck): a failing row gets its punishment and is not simulated.
    double punishment = 0.0;
    const TableTennisCheck check = task_.PreCheck(c, theta, &punishment, &q_des_);
    out->context_valid[r] = check == TableTennisCheck::kContext ? 0 : 1;
    if (check != TableTennisCheck::kPassed) {
      out->reward[r] = punishment;
      out->simulated[r] = 0;
      return;
    }
    // 4. The episode (reward -1 if it became unstable).
    const TableTennisEpisode ep =
        Simulate(Eigen::Vector2d(c[0], c[1]), TableTennis::BallStart(c), TableTennis::BallVelocity(), q_des_, nullptr);
    out->reward[r] = ep.reward;
    out->unstable[r] = ep.status == SimStatus::kOk ? 0 : 1;
    out->distance[r] = ep.status == SimStatus::kOk && ep.table_first ? ep.landing_distance : kTableTennisNoLanding;
    out->success[r] = ep.status == SimStatus::kOk && ep.success ? 1 : 0;
  }

  const TableTennis& task_;
  MujocoEnv env_;
  Eigen::MatrixXd q_des_;
  Eigen::VectorXd ctrl_ = Eigen::VectorXd::Zero(kJoints);
};

// --------------------------------------------------------------------------------------------------- task
TableTennis::TableTennis(TableTennisOptions options) : options_(std::move(options)), lower_(4), upper_(4) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("TableTennisOptions: " + why);
  lower_ << -1.2, -0.6, -1.2, -0.65;
  upper_ << -0.2, 0.6, -0.2, 0.65;
  model_ = options_.mjcf.empty() ? MujocoModel::FromString(mjcf::table_tennis, "table_tennis.xml")
                                 : MujocoModel::FromString(options_.mjcf, "table_tennis_custom.xml");
  const mjModel* m = model_->raw();
  MOEPS_REQUIRE(std::fabs(m->opt.timestep - 0.002) < 1e-15, "scene timestep", m->opt.timestep, "must be 0.002 s");
  MOEPS_REQUIRE(m->nu == kJoints, "scene nu", m->nu, "must be 7 (one position servo per arm joint)");
  MOEPS_REQUIRE(m->nq >= 10 && m->nv >= 10, "scene nq", m->nq, "must hold 7 arm joints and the ball's 3 slides");
  MOEPS_REQUIRE(m->nkey >= 1, "scene keyframes", m->nkey, "keyframe 0 must be the start");
  for (int a = 0; a < kJoints; ++a) {
    const int j = m->actuator_trnid[2 * a];
    MOEPS_REQUIRE(m->actuator_trntype[a] == mjTRN_JOINT && j >= 0 && m->jnt_type[j] == mjJNT_HINGE &&
                      m->jnt_qposadr[j] == a && m->jnt_dofadr[j] == a,
                  "actuator " + std::to_string(a), "misplaced", "must drive arm hinge qpos[" + std::to_string(a) + "]");
  }
  const char* slides[3] = {"ball_x", "ball_y", "ball_z"};
  for (int i = 0; i < 3; ++i) {
    const int j = model_->JointId(slides[i]);
    MOEPS_REQUIRE(
        m->jnt_type[j] == mjJNT_SLIDE && m->jnt_qposadr[j] == kBallQpos + i && m->jnt_dofadr[j] == kBallQpos + i,
        std::string("joint ") + slides[i], "misplaced",
        "must be the slide at qpos[" + std::to_string(kBallQpos + i) + "]");
  }
  for (int j = 0; j < kJoints; ++j)
    MOEPS_REQUIRE(m->key_qpos[j] == StartPosture()[j], "keyframe 0 qpos[" + std::to_string(j) + "]", m->key_qpos[j],
                  "must be the start posture (0, 0, 0, 1.5, 0, 0, 1.5)");
  ball_geom_ = GeomId(m, "ball_geom");
  bat_ = GeomId(m, "bat");
  bat_back_ = GeomId(m, "bat_back");
  table_ = GeomId(m, "table");
  floor_ = GeomId(m, "floor");
  ball_body_ = m->geom_bodyid[ball_geom_];
  paddle_ = model_->SiteId("paddle_center");
  racket_ = m->geom_bodyid[bat_];
}

Eigen::Vector3d TableTennis::BladeNormal(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  MOEPS_REQUIRE(q.size() == kJoints, "q.size()", q.size(), "must be 7 (the arm's joints)");
  RequireFinite("q", q);
  const mjModel* m = model_->raw();
  // A scratch mjData of its own (released also when MuJoCo's error handler throws).
  const std::unique_ptr<mjData, void (*)(mjData*)> data(mj_makeData(m), mj_deleteData);
  mjData* d = data.get();
  MOEPS_REQUIRE(d != nullptr, "mj_makeData", "null", "MuJoCo could not allocate its data");
  mj_resetDataKeyframe(m, d, 0);
  for (int j = 0; j < kJoints; ++j) d->qpos[j] = q[j];
  mj_kinematics(m, d);
  // Column 0 of the body's rotation matrix (row-major 3 x 3): its x axis in the world frame.
  return Eigen::Vector3d(d->xmat[9 * racket_], d->xmat[9 * racket_ + 3], d->xmat[9 * racket_ + 6]);
}

Eigen::VectorXd TableTennis::StateQpos(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Vector3d& ball) const {
  MOEPS_REQUIRE(q.size() == kJoints, "q.size()", q.size(), "must be 7 (the arm's joints)");
  const mjModel* m = model_->raw();
  Eigen::VectorXd qpos = Eigen::Map<const Eigen::VectorXd>(m->key_qpos, m->nq);
  for (int j = 0; j < kJoints; ++j) qpos[j] = q[j];
  for (int i = 0; i < 3; ++i) qpos[kBallQpos + i] = ball[i];  // the slides' qpos are the world coordinates
  return qpos;
}

void TableTennis::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                           const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) const {
  TableTennisWorker worker(*this);
  worker.Evaluate(contexts, theta, out);
}

std::unique_ptr<TaskWorker> TableTennis::MakeWorker() const { return std::make_unique<TableTennisWorker>(*this); }

TableTennisEpisode TableTennis::Simulate(const Eigen::Vector2d& target, const Eigen::Vector3d& ball_pos,
                                         const Eigen::Vector3d& ball_vel,
                                         const Eigen::Ref<const Eigen::MatrixXd>& q_des, Eigen::MatrixXd* trace) const {
  MOEPS_REQUIRE(q_des.cols() == kJoints && q_des.rows() >= 1, "q_des", ShapeString(q_des.rows(), q_des.cols()),
                "must have 7 columns and at least one row");
  RequireFinite("q_des", q_des);
  MOEPS_REQUIRE(target.allFinite() && ball_pos.allFinite() && ball_vel.allFinite(), "target/ball state", "non-finite",
                "must be finite");
  TableTennisWorker worker(*this);
  return worker.Simulate(target, ball_pos, ball_vel, q_des, trace);
}

double TableTennis::BareLoop(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                             const Eigen::Ref<const Eigen::MatrixXd>& theta, double* checksum, long* steps) const {
  RequireBatch(contexts, theta);
  const Eigen::Index n = theta.rows();
  std::vector<Eigen::MatrixXd> qdes(n);
  for (Eigen::Index r = 0; r < n; ++r) DesiredTrajectory(theta.row(r).transpose(), &qdes[r]);
  const mjModel* m = model_->raw();
  mjData* d = mj_makeData(m);
  const Eigen::Vector3d v = BallVelocity();
  const Eigen::Matrix<double, 7, 1>& lo = ClipLow();
  const Eigen::Matrix<double, 7, 1>& hi = ClipHigh();
  long total = 0;
  double sum = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (Eigen::Index e = 0; e < n; ++e) {
    const Eigen::MatrixXd& q = qdes[e];
    const Eigen::Vector3d p = BallStart(contexts.row(e).transpose());
    mj_resetDataKeyframe(m, d, 0);
    for (int i = 0; i < 3; ++i) {
      d->qpos[kBallQpos + i] = p[i];
      d->qvel[kBallQpos + i] = v[i];
    }
    mj_forward(m, d);
    for (Eigen::Index k = 0; k < q.rows(); ++k) {
      for (int j = 0; j < kJoints; ++j) {
        const double x = q(k, j);
        d->ctrl[j] = x < lo[j] ? lo[j] : (x > hi[j] ? hi[j] : x);
        d->qfrc_applied[j] = d->qfrc_bias[j];
      }
      mj_step(m, d);
    }
    total += q.rows();
    sum += d->qpos[kBallQpos] + d->qpos[kBallQpos + 1] + d->qpos[kBallQpos + 2];
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  mj_deleteData(d);
  if (steps) *steps = total;
  if (checksum) *checksum = sum;
  return seconds;
}

}  // namespace moeps
