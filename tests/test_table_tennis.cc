// Tests of the 4-D table-tennis task (rollouts/table_tennis.h): registration and preset, the desired
// trajectory against an independent evaluation of its formula, every penalty reached by a constructed context
// or theta (and their order), a strike given by theta that returns the ball onto the target, injected ball
// states that reach the reward cases (table first on either half, floor first), a hit only through the front
// blade "bat", the reference's first-contact defect on a constructed scene, the running-max reward recomputed
// from the episode's trace, identical outcomes for 1 and 2 threads and for any batch order, the success test;
// Replay against Evaluate row by row, the blade normal, the strike sides of constructed strikes.
#define BOOST_TEST_MODULE table_tennis
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/rollouts/mujoco_env.h"
#include "moeps/rollouts/task.h"
#include "moeps/rollouts/table_tennis.h"
#include "moeps/rollouts/table_tennis_fg.h"
#include "moeps_config/config.h"

#if !MOEPS_HAVE_MUJOCO

BOOST_AUTO_TEST_CASE(without_mujoco_the_task_throws) {
  BOOST_TEST(!moeps::MujocoAvailable());
  BOOST_CHECK_THROW(moeps::MakeTask("table-tennis-4d"), std::invalid_argument);
  BOOST_CHECK_THROW(moeps::MakeTask("table-tennis-5d"), std::invalid_argument);
}

#else

#include <mujoco/mujoco.h>

#include "moeps/objectives/svsl/config.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/rollout_engine.h"
#include "moeps_config/mjcf_table_tennis.h"

using moeps::TableTennis;
using moeps::TableTennisEpisode;
using moeps::TableTennisOptions;
using moeps::TaskOutcome;

namespace {

// A strike for the context (-0.7, 0, -0.7, 0): found offline by a cross-entropy search on this task's reward
// (48 samples per iteration, 78 iterations from mean 0 with T = 1), then refined by a short one (32 samples per
// iteration, 6 iterations, around the first strike) when the ball's torsional and rolling friction became the
// source's 0.1. The arm meets the ball on its way up after the bounce and sends it over the net onto the
// opponent's half, 0.05 m from the target.
const double kStrike[22] = {0.60333719668321129,  0.59551981728296355,  0.20333861112677645,   -0.95635928967555017,
                            -0.37962108268835837, 1.0542319035912295,   -0.26639222289919584,  -1.2081926472758695,
                            0.2204249803783711,   1.8499727850753784,   3.2704811177958089,    -0.77825747506909715,
                            -1.4385553535702211,  -0.42294948568292534, -0.29440810050619076,  -0.47922961664979413,
                            1.9171767334643635,   0.82388719334478056,  -0.025769074086207034, -1.2099810562179552,
                            -1.2560581611540833,  0.84160510301807612};
const Eigen::Vector4d kStrikeContext(-0.7, 0.0, -0.7, 0.0);

Eigen::VectorXd Strike() { return Eigen::Map<const Eigen::VectorXd>(kStrike, 22); }

// theta with zero weights (the arm holds q0) and duration T.
Eigen::VectorXd Hold(double T) {
  Eigen::VectorXd t = Eigen::VectorXd::Zero(22);
  t[21] = T;
  return t;
}

const TableTennis& Task() {
  static const TableTennis task;
  return task;
}

TaskOutcome EvaluateOne(const TableTennis& task, const Eigen::Vector4d& c, const Eigen::VectorXd& theta) {
  TaskOutcome out;
  task.Evaluate(c.transpose(), theta.transpose(), &out);
  return out;
}

// The racket's blade centre and front normal (its x axis) at the start posture, and a data to test contacts.
struct Racket {
  Eigen::Vector3d centre, normal;
};
Racket RacketAtStart(const mjModel* m) {
  mjData* d = mj_makeData(m);
  mj_resetDataKeyframe(m, d, 0);
  mj_forward(m, d);
  const int b = mj_name2id(m, mjOBJ_BODY, "racket");
  Racket r{Eigen::Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]),
           Eigen::Vector3d(d->xmat[9 * b], d->xmat[9 * b + 3], d->xmat[9 * b + 6])};
  mj_deleteData(d);
  return r;
}

// The contacts of the start posture with the ball at p (at rest): geom pairs in MuJoCo's list order.
std::vector<std::pair<int, int> > ContactsWithBallAt(const mjModel* m, const Eigen::Vector3d& p) {
  mjData* d = mj_makeData(m);
  mj_resetDataKeyframe(m, d, 0);
  for (int i = 0; i < 3; ++i) d->qpos[7 + i] = p[i];
  mj_forward(m, d);
  std::vector<std::pair<int, int> > list;
  for (int i = 0; i < d->ncon; ++i) list.emplace_back(d->contact[i].geom1, d->contact[i].geom2);
  mj_deleteData(d);
  return list;
}

bool HasPair(const std::vector<std::pair<int, int> >& list, int a, int b) {
  for (const auto& p : list)
    if ((p.first == a && p.second == b) || (p.first == b && p.second == a)) return true;
  return false;
}

int Geom(const TableTennis& task, const char* name) { return mj_name2id(task.model()->raw(), mjOBJ_GEOM, name); }

Eigen::MatrixXd HoldRows(int n) {
  Eigen::MatrixXd q(n, 7);
  for (int k = 0; k < n; ++k) q.row(k) = TableTennis::StartPosture().transpose();
  return q;
}

}  // namespace

BOOST_AUTO_TEST_CASE(registered_with_its_box_and_preset) {
  const auto task = moeps::MakeTask("table-tennis-4d");
  BOOST_TEST(task->name() == "table-tennis-4d");
  BOOST_TEST(task->context_dim() == 4);
  BOOST_TEST(task->parameter_dim() == 22);
  const Eigen::Vector4d lo(-1.2, -0.6, -1.2, -0.65), hi(-0.2, 0.6, -0.2, 0.65);
  BOOST_TEST((task->context_lower() - lo).norm() == 0.0);
  BOOST_TEST((task->context_upper() - hi).norm() == 0.0);
  bool listed = false;
  for (const std::string& n : moeps::TaskNames()) listed = listed || n == "table-tennis-4d";
  BOOST_TEST(listed);
  // Paper Table 1 and the reference's settings.
  const moeps::SvslConfig c = moeps::SvslConfig::Preset("table-tennis-4d");
  BOOST_TEST(c.components == 50);
  BOOST_TEST(c.iterations_per_component == 800);
  BOOST_TEST(c.finetune_every == 50);
  BOOST_TEST(c.alpha == 1e-5);
  BOOST_TEST(c.beta == 0.2);
  BOOST_TEST(c.beta_w == 0.2);
  BOOST_TEST(c.epsilon_component == 0.01);
  BOOST_TEST(c.epsilon_context == 0.01);
  BOOST_TEST(c.epsilon_prior == 0.5);
  BOOST_TEST(c.buffer_component == 567);
  BOOST_TEST(c.samples_component == 226);
  BOOST_TEST(c.samples_context == 8);
  BOOST_TEST(c.prior_component_samples == 567);  // the reference refills each component buffer for pi(o)
  BOOST_TEST(c.prior_entropy_gamma == 0.99);
  BOOST_CHECK_NO_THROW(c.Validate());
  // Bad options name the field.
  TableTennisOptions bad;
  bad.success_distance = -1;
  BOOST_CHECK_EXCEPTION(TableTennis{bad}, std::invalid_argument, [](const std::invalid_argument& e) {
    return std::string(e.what()).find("success_distance = -1") != std::string::npos;
  });
}

// The desired trajectory against the formula evaluated independently here: three normalised Gaussians on time
// (centres 0, T/2, T, sigma = T/2), the sigmoid blend, q0, then the 2 s constant deceleration to rest.
BOOST_AUTO_TEST_CASE(desired_trajectory_follows_the_formula) {
  const TableTennis& task = Task();
  Eigen::VectorXd theta = Strike();
  const double T = 0.7;
  theta[21] = T;
  Eigen::MatrixXd q;
  task.DesiredTrajectory(theta, &q);
  BOOST_TEST(TableTennis::HitSteps(T) == 350);
  BOOST_TEST(TableTennis::DecelerationSteps(T) == 1000);
  BOOST_REQUIRE(q.rows() == 1350);
  BOOST_REQUIRE(q.cols() == 7);
  const double q0[7] = {0, 0, 0, 1.5, 0, 0, 1.5};
  double worst = 0;
  for (int k = 0; k < 350; ++k) {
    const double t = 0.002 * k, sig = T / 2;
    double b[3], sum = 0;
    for (int i = 0; i < 3; ++i) sum += b[i] = std::exp(-0.5 * std::pow((t - i * T / 2) / sig, 2));
    const double s = 1.0 / (1.0 + std::exp(-(12 * t / T - 6)));
    for (int j = 0; j < 7; ++j) {
      double off = 0;
      for (int i = 0; i < 3; ++i) off += b[i] / sum * theta[3 * j + i];
      worst = std::max(worst, std::fabs(q(k, j) - (q0[j] + s * off)));
    }
  }
  BOOST_TEST_MESSAGE("hit part: largest difference to the independent formula " << worst << " rad");
  BOOST_TEST(worst < 1e-6);  // the sigmoid is single precision, as the reference's
  // Deceleration: continuous, starts with the hit part's end velocity, ends at rest.
  for (int j = 0; j < 7; ++j) {
    const double v = (q(349, j) - q(348, j)) / 0.002;
    BOOST_TEST(q(350, j) == q(349, j));
    BOOST_TEST((q(351, j) - q(350, j)) / 0.002 == v * (1 - 0.002 / 4), boost::test_tools::tolerance(1e-9));
    BOOST_TEST(q(1349, j) == q(349, j) + v * 1.998 - v * 1.998 * 1.998 / 4, boost::test_tools::tolerance(1e-9));
    // The last step's velocity: v (1 - (1.998 + 1.996) / 4), 0.15 % of v (rest at tau = 2 s).
    BOOST_TEST((q(1349, j) - q(1348, j)) / 0.002 == v * (1 - (1.998 + 1.996) / 4), boost::test_tools::tolerance(1e-6));
  }
  BOOST_CHECK_THROW(task.DesiredTrajectory(Hold(0.05), &q), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(trajectory_penalty_means_over_violating_entries) {
  Eigen::MatrixXd q = HoldRows(4);
  BOOST_TEST(Task().TrajectoryPenalty(q) == 0.0);
  q(0, 0) = 2.6 + 0.3;   // above by 0.3
  q(1, 3) = 3.1 + 0.1;   // above by 0.1
  q(2, 6) = -2.2 - 0.4;  // below by 0.4
  BOOST_TEST(Task().TrajectoryPenalty(q) == (0.3 + 0.1) / 2 + 0.4, boost::test_tools::tolerance(1e-12));
}

// Every penalty, each by a constructed context or theta, in the order of the checks.
BOOST_AUTO_TEST_CASE(every_penalty_in_order) {
  const TableTennis& task = Task();
  const Eigen::Vector4d inside(-0.7, 0.0, -0.7, 0.0);
  // 1. Context outside: L1 by default, the paper's squared distance as an option; before the duration check.
  const Eigen::Vector4d outside(0.3, 0.0, -0.7, -0.85);  // x_des 0.5 above, y_inc 0.2 below
  TaskOutcome o = EvaluateOne(task, outside, Hold(0.01));
  BOOST_TEST(o.reward[0] == -20 * (0.5 + 0.2), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(o.context_valid[0] == 0);
  BOOST_TEST(o.simulated[0] == 0);
  BOOST_TEST(o.distance[0] == moeps::kTableTennisNoLanding);
  TableTennisOptions paper;
  paper.context_penalty = moeps::TableTennisContextPenalty::kPaperSquared;
  o = EvaluateOne(TableTennis(paper), outside, Hold(1.0));
  BOOST_TEST(o.reward[0] == -20 * (0.25 + 0.04), boost::test_tools::tolerance(1e-12));
  // The box's faces are inside.
  o = EvaluateOne(task, Eigen::Vector4d(-0.2, 0.6, -1.2, -0.65), Hold(-1.0));
  BOOST_TEST(o.context_valid[0] == 1);
  // 2. Duration outside [0.1, 5]: -3 |T - bound| - 1, before the trajectory check.
  Eigen::VectorXd wild = Strike() * 100.0;
  wild[21] = 0.05;
  o = EvaluateOne(task, inside, wild);
  BOOST_TEST(o.reward[0] == -3 * 0.05 - 1, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(o.simulated[0] == 0);
  BOOST_TEST(o.context_valid[0] == 1);
  wild[21] = 6.0;
  BOOST_TEST(EvaluateOne(task, inside, wild).reward[0] == -3 * 1.0 - 1, boost::test_tools::tolerance(1e-12));
  // 3. Desired positions outside the clip bounds: minus the mean excesses, not simulated.
  wild[21] = 1.0;
  Eigen::MatrixXd q;
  task.DesiredTrajectory(wild, &q);
  const double pen = task.TrajectoryPenalty(q);
  BOOST_TEST(pen > 1.0);
  o = EvaluateOne(task, inside, wild);
  BOOST_TEST(o.reward[0] == -pen);
  BOOST_TEST(o.simulated[0] == 0);
  BOOST_TEST(o.unstable[0] == 0);
  // 4. Simulator failure: servos far too stiff for the 2 ms Euler step blow the arm up; R = -1, simulated.
  TableTennisOptions stiff;
  stiff.mjcf = moeps::mjcf::table_tennis;
  for (size_t at = stiff.mjcf.find("kp=\""); at != std::string::npos; at = stiff.mjcf.find("kp=\"", at + 1))
    stiff.mjcf.replace(at + 4, stiff.mjcf.find('"', at + 4) - (at + 4), "1e9");
  o = EvaluateOne(TableTennis(stiff), inside, Strike());
  BOOST_TEST(o.reward[0] == -1.0);
  BOOST_TEST(o.unstable[0] == 1);
  BOOST_TEST(o.simulated[0] == 1);
  BOOST_TEST(o.distance[0] == moeps::kTableTennisNoLanding);
  BOOST_TEST(TableTennis(stiff).Success(o)[0] == 0);
}

// The strike found for kStrikeContext returns the ball over the net onto the target (Di-SkilL's success).
BOOST_AUTO_TEST_CASE(a_strike_returns_the_ball_onto_the_target) {
  const TableTennis& task = Task();
  const TaskOutcome o = EvaluateOne(task, kStrikeContext, Strike());
  Eigen::MatrixXd q, trace;
  task.DesiredTrajectory(Strike(), &q);
  const TableTennisEpisode ep = task.Simulate(kStrikeContext.head<2>(), TableTennis::BallStart(kStrikeContext),
                                              TableTennis::BallVelocity(), q, &trace);
  BOOST_TEST_MESSAGE("strike: reward " << o.reward[0] << ", hit at step " << ep.hit_step << " (d_hit "
                                       << ep.hit_distance << "), lands at " << ep.landing_xy.transpose() << " at step "
                                       << ep.landing_step << ", " << o.distance[0] << " m from the target; " << ep.steps
                                       << " steps");
  BOOST_TEST(o.simulated[0] == 1);
  BOOST_TEST(o.unstable[0] == 0);
  BOOST_TEST(ep.hit);
  BOOST_TEST(ep.table_first);
  BOOST_TEST(ep.landing_xy.x() < 0.0);
  BOOST_TEST(o.reward[0] == ep.reward);
  BOOST_TEST(o.reward[0] > 6.0);
  BOOST_TEST(o.reward[0] <= 7.0);
  BOOST_TEST(o.distance[0] == ep.landing_distance);
  BOOST_TEST(o.distance[0] < 0.2);
  BOOST_TEST(ep.success);
  BOOST_TEST(task.Success(o)[0] == 1);
  BOOST_TEST(ep.steps == TableTennis::HitSteps(Strike()[21]) + TableTennis::DecelerationSteps(Strike()[21]));
  // The ball crossed the net from the robot's half after the hit.
  BOOST_TEST(trace(ep.hit_step, 7) > 0.0);
  // The reward recomputed from the trace: max over the steps of the stage reward (running min d_hit), plus the
  // landing terms at the landing step.
  double d_hit = 1000, best = -1e9;
  const Eigen::Vector2d target = kStrikeContext.head<2>();
  for (int k = 0; k < trace.rows(); ++k) {
    d_hit = std::min(d_hit, (trace.block<1, 3>(k, 7) - trace.block<1, 3>(k, 10)).norm());
    double r = (k >= ep.hit_step ? 2.0 : 0.2) * (1 - std::tanh(d_hit));
    if (k == ep.landing_step) {
      const Eigen::Vector2d xy = trace.block<1, 2>(k, 7).transpose();
      BOOST_TEST((xy - ep.landing_xy).norm() == 0.0);
      r += 4 * (1 - std::tanh((xy - target).norm())) + (xy.x() < 0 ? 1 : 0);
    }
    best = std::max(best, r);
  }
  BOOST_TEST(ep.hit_distance == d_hit);
  BOOST_TEST(ep.reward == best, boost::test_tools::tolerance(1e-12));
  // Another target: the same landing, scored for it; no success 0.5 m away.
  const Eigen::Vector4d far(kStrikeContext[0] - 0.5, kStrikeContext[1], kStrikeContext[2], kStrikeContext[3]);
  const TaskOutcome of = EvaluateOne(task, far, Strike());
  BOOST_TEST(of.distance[0] == (ep.landing_xy - far.head<2>()).norm(), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(task.Success(of)[0] == 0);
}

// Replay (the checks, then the episode with its trace) gives every row the reward, success, distance and
// simulated flag Evaluate() gives it; a simulated row's trace has one row per step.
BOOST_AUTO_TEST_CASE(replay_matches_evaluate_row_by_row) {
  const TableTennis& task = Task();
  const int n = 6;
  Eigen::MatrixXd c(n, 4), th(n, 22);
  for (int r = 0; r < n; ++r) {
    c.row(r) = kStrikeContext.transpose();
    th.row(r) = Strike().transpose();
  }
  th.row(1) = Hold(0.5).transpose();  // no hit
  c(2, 0) = 0.5;                      // context outside the box
  th(3, 21) = 7.0;                    // duration outside
  th.row(4) *= 100;                   // bounds violated
  th(4, 21) = 1.0;
  c(5, 3) = 0.05;  // the strike at a nearby serve
  TaskOutcome ref;
  task.Evaluate(c, th, &ref);
  const moeps::TableTennisCheck expected[n] = {
      moeps::TableTennisCheck::kPassed,   moeps::TableTennisCheck::kPassed,           moeps::TableTennisCheck::kContext,
      moeps::TableTennisCheck::kDuration, moeps::TableTennisCheck::kTrajectoryBounds, moeps::TableTennisCheck::kPassed};
  for (int r = 0; r < n; ++r) {
    BOOST_TEST_CONTEXT("row " << r) {
      const moeps::TableTennisReplay rp = task.Replay(c.row(r).transpose(), th.row(r).transpose());
      BOOST_TEST(static_cast<int>(rp.check) == static_cast<int>(expected[r]));
      BOOST_TEST(rp.reward == ref.reward[r]);
      BOOST_TEST(rp.success == (ref.success[r] == 1));
      BOOST_TEST(rp.distance == ref.distance[r]);
      BOOST_TEST(rp.simulated() == (ref.simulated[r] == 1));
      BOOST_TEST(rp.unstable == (ref.unstable[r] == 1));
      if (rp.simulated()) {
        const double T = th(r, 21);
        BOOST_TEST(rp.episode.steps == TableTennis::HitSteps(T) + TableTennis::DecelerationSteps(T));
        BOOST_TEST(rp.trace.rows() == rp.episode.steps);
        BOOST_TEST(rp.trace.cols() == 13);
        // The first traced state is the start: the arm at q0, the ball at its serve position.
        BOOST_TEST((rp.trace.row(0).head<7>().transpose() - TableTennis::StartPosture()).norm() == 0.0);
        BOOST_TEST((rp.trace.row(0).segment<3>(7).transpose() - TableTennis::BallStart(c.row(r).transpose())).norm() ==
                   0.0);
        BOOST_TEST((rp.strike_side != moeps::StrikeSide::kNone) == rp.episode.hit);
      } else {
        BOOST_TEST(rp.trace.rows() == 0);
        BOOST_TEST(rp.episode.steps == 0);
        BOOST_TEST(!rp.episode.hit);
        BOOST_TEST(static_cast<int>(rp.strike_side) == static_cast<int>(moeps::StrikeSide::kNone));
      }
      // PreCheck alone: the same check and punishment.
      double punishment = 1.0;
      BOOST_TEST(static_cast<int>(task.PreCheck(c.row(r).transpose(), th.row(r).transpose(), &punishment)) ==
                 static_cast<int>(expected[r]));
      if (!rp.simulated()) BOOST_TEST(punishment == ref.reward[r]);
      else BOOST_TEST(punishment == 0.0);
    }
  }
  // The strike's replay is the strike's episode: the same landing as Simulate() gives.
  const moeps::TableTennisReplay rp = task.Replay(kStrikeContext, Strike());
  Eigen::MatrixXd q;
  task.DesiredTrajectory(Strike(), &q);
  const TableTennisEpisode ep =
      task.Simulate(kStrikeContext.head<2>(), TableTennis::BallStart(kStrikeContext), TableTennis::BallVelocity(), q);
  BOOST_TEST(rp.episode.hit_step == ep.hit_step);
  BOOST_TEST(rp.episode.landing_step == ep.landing_step);
  BOOST_TEST((rp.episode.landing_xy - ep.landing_xy).norm() == 0.0);
  BOOST_TEST(rp.success);
}

// The blade normal is the racket body's x axis: at the start posture the one MuJoCo's own forward pass gives.
BOOST_AUTO_TEST_CASE(blade_normal_at_the_start_posture) {
  const TableTennis& task = Task();
  const Racket rk = RacketAtStart(task.model()->raw());
  const Eigen::Vector3d n = task.BladeNormal(TableTennis::StartPosture());
  BOOST_TEST((n - rk.normal).norm() < 1e-12);
  BOOST_TEST(n.norm() == 1.0, boost::test_tools::tolerance(1e-12));
  // The state's qpos puts the arm and the ball where asked.
  const Eigen::VectorXd qpos = task.StateQpos(TableTennis::StartPosture(), Eigen::Vector3d(0.1, 0.2, 1.3));
  BOOST_TEST(qpos.size() == task.model()->raw()->nq);
  BOOST_TEST(qpos[3] == 1.5);
  BOOST_TEST(qpos[7] == 0.1);
  BOOST_TEST(qpos[9] == 1.3);
}

// Strike sides of constructed strikes: a ball flying at 2 m/s onto the (red) front face of the racket held at
// its start posture is a backhand; one flying onto the (green) back face from behind is a forehand (it sinks
// into the soft contact and touches "bat" too, so it is a hit), each with the ball about its radius plus the
// blade's half-thickness off the blade at the hit step.
BOOST_AUTO_TEST_CASE(strike_sides_of_constructed_strikes) {
  const TableTennis& task = Task();
  const Racket rk = RacketAtStart(task.model()->raw());
  const Eigen::MatrixXd hold = HoldRows(200);
  const double gap = 0.004;
  struct Case {
    const char* name;
    Eigen::Vector3d pos, vel;
    moeps::StrikeSide side;
  };
  const Case cases[2] = {
      {"front", rk.centre + (0.005 + 0.025 + gap) * rk.normal, -2.0 * rk.normal, moeps::StrikeSide::kBackhand},
      {"back", rk.centre - (0.0051 + 0.025 + gap) * rk.normal, 2.0 * rk.normal, moeps::StrikeSide::kForehand}};
  for (const Case& k : cases) {
    BOOST_TEST_CONTEXT(k.name) {
      Eigen::MatrixXd trace;
      const TableTennisEpisode ep = task.Simulate(Eigen::Vector2d(-0.7, 0), k.pos, k.vel, hold, &trace);
      BOOST_REQUIRE(ep.hit);
      BOOST_TEST(ep.hit_step > 0);  // it flew the gap first
      double s = 0;
      const moeps::StrikeSide side = task.ClassifyStrike(trace, ep.hit_step, &s);
      BOOST_TEST_MESSAGE(k.name << ": hit at step " << ep.hit_step << ", s = " << s << " m, "
                                << moeps::StrikeSideName(side));
      BOOST_TEST(static_cast<int>(side) == static_cast<int>(k.side));
      BOOST_TEST(std::fabs(s) > 0.02);
      BOOST_TEST(std::fabs(s) < 0.031);
    }
  }
  // No hit: no side.
  const Eigen::MatrixXd trace = Eigen::MatrixXd::Zero(3, 13);
  BOOST_TEST(static_cast<int>(task.ClassifyStrike(trace, -1)) == static_cast<int>(moeps::StrikeSide::kNone));
  BOOST_CHECK_THROW(task.ClassifyStrike(trace, 3), std::invalid_argument);
  BOOST_CHECK_THROW(task.ClassifyStrike(Eigen::MatrixXd::Zero(3, 12), 0), std::invalid_argument);
  BOOST_TEST(std::string(moeps::StrikeSideName(moeps::StrikeSide::kBackhand)) == "backhand");
}

// The strike of kStrike: its side as the definition gives it from the trace, recomputed here with MuJoCo's own
// forward kinematics of the traced arm positions at the hit step.
BOOST_AUTO_TEST_CASE(strike_side_of_the_found_strike) {
  const TableTennis& task = Task();
  const moeps::TableTennisReplay rp = task.Replay(kStrikeContext, Strike());
  BOOST_REQUIRE(rp.episode.hit);
  const mjModel* m = task.model()->raw();
  mjData* d = mj_makeData(m);
  mj_resetDataKeyframe(m, d, 0);
  for (int j = 0; j < 7; ++j) d->qpos[j] = rp.trace(rp.episode.hit_step, j);
  mj_forward(m, d);
  const int b = mj_name2id(m, mjOBJ_BODY, "racket");
  const Eigen::Vector3d n(d->xmat[9 * b], d->xmat[9 * b + 3], d->xmat[9 * b + 6]);
  const Eigen::Vector3d centre(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
  mj_deleteData(d);
  const Eigen::Vector3d ball = rp.trace.row(rp.episode.hit_step).segment<3>(7).transpose();
  const Eigen::Vector3d paddle = rp.trace.row(rp.episode.hit_step).segment<3>(10).transpose();
  BOOST_TEST((centre - paddle).norm() < 1e-9);  // the paddle site is the racket's origin
  const double s = (ball - paddle).dot(n);
  BOOST_TEST_MESSAGE("found strike: hit at step " << rp.episode.hit_step << ", s = " << s << " m, "
                                                  << moeps::StrikeSideName(rp.strike_side));
  BOOST_TEST(rp.strike_offset == s, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(static_cast<int>(rp.strike_side) ==
             static_cast<int>(s >= 0 ? moeps::StrikeSide::kBackhand : moeps::StrikeSide::kForehand));
  BOOST_TEST(std::fabs(s) > 0.01);  // a face, not the rim
  // Measured: the (green) back face meets the ball (s = -0.030 m), a forehand.
  BOOST_TEST(static_cast<int>(rp.strike_side) == static_cast<int>(moeps::StrikeSide::kForehand));
}

// No hit: the arm holds still; the ball bounces off a link (not the racket): reward 0.2 (1 - tanh d_hit), no
// landing distance.
BOOST_AUTO_TEST_CASE(no_hit_scores_only_the_closest_approach) {
  const TableTennis& task = Task();
  const TaskOutcome o = EvaluateOne(task, kStrikeContext, Hold(0.5));
  Eigen::MatrixXd q, trace;
  task.DesiredTrajectory(Hold(0.5), &q);
  const TableTennisEpisode ep = task.Simulate(kStrikeContext.head<2>(), TableTennis::BallStart(kStrikeContext),
                                              TableTennis::BallVelocity(), q, &trace);
  BOOST_TEST(!ep.hit);
  BOOST_TEST(o.simulated[0] == 1);
  BOOST_TEST(o.reward[0] == 0.2 * (1 - std::tanh(ep.hit_distance)), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(o.distance[0] == moeps::kTableTennisNoLanding);
  BOOST_TEST(task.Success(o)[0] == 0);
  // The served ball first bounces on the robot's half near x_inc + 1.39 (before any hit: not a landing).
  int bounce = -1;
  for (int k = 1; k + 1 < trace.rows() && bounce < 0; ++k)
    if (trace(k, 9) < trace(k - 1, 9) && trace(k, 9) <= trace(k + 1, 9)) bounce = k;
  BOOST_REQUIRE(bounce > 0);
  BOOST_TEST_MESSAGE("served ball bounces at x " << trace(bounce, 7) << " after " << bounce * 0.002 << " s");
  BOOST_TEST(std::fabs(trace(bounce, 7) - (kStrikeContext[2] + 1.39)) < 0.02);
}

// Injected ball states at the start posture: a ball touching the front blade is hit in the first step; sent
// away over the net it lands on the table first (landing terms); dropped from the blade it falls past the
// table's end to the floor first (the virtual-distance term).
BOOST_AUTO_TEST_CASE(injected_balls_reach_the_table_and_floor_cases) {
  const TableTennis& task = Task();
  const Racket rk = RacketAtStart(task.model()->raw());
  const Eigen::Vector3d front = rk.centre + (0.005 + 0.025 - 5e-5) * rk.normal;
  const Eigen::MatrixXd hold = HoldRows(1500);
  // Over the net: find the landing point with one target, then score targets 0.1 m and 0.3 m from it.
  const Eigen::Vector3d v(-4.0, 0.5, 2.0);
  const TableTennisEpisode probe = task.Simulate(Eigen::Vector2d(-0.7, 0), front, v, hold);
  BOOST_REQUIRE(probe.hit);
  BOOST_TEST(probe.hit_step == 0);
  BOOST_REQUIRE(probe.table_first);
  BOOST_TEST_MESSAGE("injected return lands at " << probe.landing_xy.transpose());
  BOOST_TEST(probe.landing_xy.x() < 0.0);
  for (double off : {0.1, 0.3}) {
    const Eigen::Vector2d target = probe.landing_xy + Eigen::Vector2d(0.0, off);
    const TableTennisEpisode ep = task.Simulate(target, front, v, hold);
    BOOST_TEST(ep.landing_distance == off, boost::test_tools::tolerance(1e-9));
    BOOST_TEST(ep.success == (off < 0.2));
    BOOST_TEST(ep.reward == 2 * (1 - std::tanh(ep.hit_distance)) + 4 * (1 - std::tanh(ep.landing_distance)) + 1,
               boost::test_tools::tolerance(1e-9));
  }
  // Pushed gently off the blade it lands on the robot's own half: the landing terms without the +1, no success.
  const TableTennisEpisode own = task.Simulate(Eigen::Vector2d(-0.7, 0), front, Eigen::Vector3d(-1.0, 0.5, 0.0), hold);
  BOOST_REQUIRE(own.table_first);
  BOOST_TEST_MESSAGE("injected short ball lands at " << own.landing_xy.transpose());
  BOOST_TEST(own.landing_xy.x() > 0.0);
  BOOST_TEST(!own.success);
  BOOST_TEST(own.reward == 2 * (1 - std::tanh(own.hit_distance)) + 4 * (1 - std::tanh(own.landing_distance)),
             boost::test_tools::tolerance(1e-9));
  // Dropped: the floor first; reward 2 (1 - tanh d_hit) + 1 - tanh d_virt, d_virt from the fall through the
  // band 0.78 < z < 0.8 above x = 1.5.
  const Eigen::Vector2d target(-0.7, 0.0);
  Eigen::MatrixXd trace;
  const TableTennisEpisode ep = task.Simulate(target, front, Eigen::Vector3d::Zero(), hold, &trace);
  BOOST_REQUIRE(ep.hit);
  BOOST_TEST(ep.floor_first);
  BOOST_TEST(!ep.table_first);
  BOOST_TEST(!ep.success);
  double d_virt = 100;
  for (int k = 0; k <= ep.landing_step; ++k)
    if (trace(k, 9) > 0.78 && trace(k, 9) < 0.8)
      d_virt = std::min(d_virt, (trace.block<1, 2>(k, 7).transpose() - target).norm());
  BOOST_TEST(d_virt < 100);
  BOOST_TEST(ep.virtual_distance == d_virt);
  // The running max keeps the landing step's reward: d_hit then is the final one (the ball only falls away).
  BOOST_TEST(ep.reward == 2 * (1 - std::tanh(ep.hit_distance)) + 1 - std::tanh(d_virt),
             boost::test_tools::tolerance(1e-9));
}

// Only the front blade "bat" counts: a ball resting against the back face touches "bat_back" alone and is no
// hit; the same ball against the front face is a hit at once.
BOOST_AUTO_TEST_CASE(a_hit_only_through_bat_not_bat_back) {
  const TableTennis& task = Task();
  const mjModel* m = task.model()->raw();
  const Racket rk = RacketAtStart(m);
  const int ball = Geom(task, "ball_geom"), bat = Geom(task, "bat"), back = Geom(task, "bat_back");
  const Eigen::Vector3d at_back = rk.centre - (0.0051 + 0.025 - 5e-5) * rk.normal;
  const Eigen::Vector3d at_front = rk.centre + (0.005 + 0.025 - 5e-5) * rk.normal;
  const auto back_contacts = ContactsWithBallAt(m, at_back);
  BOOST_REQUIRE(HasPair(back_contacts, ball, back));
  BOOST_REQUIRE(!HasPair(back_contacts, ball, bat));
  const Eigen::MatrixXd hold = HoldRows(300);
  const TableTennisEpisode from_back = task.Simulate(Eigen::Vector2d(-0.7, 0), at_back, Eigen::Vector3d::Zero(), hold);
  BOOST_TEST(!from_back.hit);
  const TableTennisEpisode from_front =
      task.Simulate(Eigen::Vector2d(-0.7, 0), at_front, Eigen::Vector3d::Zero(), hold);
  BOOST_TEST(from_front.hit);
  BOOST_TEST(from_front.hit_step == 0);
}

// The reference's defect: its contact test reads only the first entry of MuJoCo's list. A static post of the
// world touching the ball while it touches the front blade is listed first (the world body's pairs come
// first), so first_contact_only misses the hit that the full scan sees.
BOOST_AUTO_TEST_CASE(first_contact_only_misses_a_hit_listed_second) {
  const Racket rk = RacketAtStart(Task().model()->raw());
  const Eigen::Vector3d at_front = rk.centre + (0.005 + 0.025 - 5e-5) * rk.normal;
  const Eigen::Vector3d post = at_front + (0.025 + 0.01 - 5e-5) * rk.normal;
  TableTennisOptions scan, first;
  scan.mjcf = moeps::mjcf::table_tennis;
  const std::string anchor = "<geom name=\"floor\"";
  const size_t at = scan.mjcf.find(anchor);
  BOOST_REQUIRE(at != std::string::npos);
  char geom[256];
  std::snprintf(geom, sizeof geom, "<geom name=\"post\" type=\"sphere\" size=\"0.01\" pos=\"%.9f %.9f %.9f\"/>\n    ",
                post.x(), post.y(), post.z());
  scan.mjcf.insert(at, geom);
  first.mjcf = scan.mjcf;
  first.first_contact_only = true;
  const TableTennis with_scan(scan), with_first(first);
  const mjModel* m = with_scan.model()->raw();
  const auto list = ContactsWithBallAt(m, at_front);
  const int ball = Geom(with_scan, "ball_geom"), bat = Geom(with_scan, "bat"), pst = Geom(with_scan, "post");
  BOOST_REQUIRE(list.size() >= 2);
  BOOST_REQUIRE(HasPair(list, ball, bat));
  BOOST_REQUIRE(HasPair({list[0]}, ball, pst));
  const Eigen::MatrixXd hold = HoldRows(5);
  const TableTennisEpisode a = with_scan.Simulate(Eigen::Vector2d(-0.7, 0), at_front, Eigen::Vector3d::Zero(), hold);
  const TableTennisEpisode b = with_first.Simulate(Eigen::Vector2d(-0.7, 0), at_front, Eigen::Vector3d::Zero(), hold);
  BOOST_TEST(a.hit_step == 0);
  BOOST_TEST(b.hit_step != 0);
  BOOST_TEST(a.reward != b.reward);
  // Without a second contact both read the same (the strike: one contact at a time).
  TableTennisOptions strike_first;
  strike_first.first_contact_only = true;
  const TaskOutcome s1 = EvaluateOne(Task(), kStrikeContext, Strike());
  const TaskOutcome s2 = EvaluateOne(TableTennis(strike_first), kStrikeContext, Strike());
  BOOST_TEST(s1.reward[0] == s2.reward[0]);
}

// A batch of every kind of row: identical outcomes from the task, from engines with 1 and 2 threads, and in
// reversed order.
BOOST_AUTO_TEST_CASE(identical_for_threads_and_batch_order) {
  const TableTennis& task = Task();
  const int n = 8;
  Eigen::MatrixXd c(n, 4), th(n, 22);
  for (int r = 0; r < n; ++r) {
    c.row(r) = kStrikeContext.transpose();
    th.row(r) = Strike().transpose();
  }
  c(1, 3) = 0.05;                     // the strike at a nearby context
  th.row(2) = Hold(0.5).transpose();  // no hit
  c(3, 0) = 0.5;                      // context outside
  th(4, 21) = -1;                     // duration outside
  th.row(5) *= 100;                   // bounds violated
  th(5, 21) = 1.0;
  th.row(6) = (Strike() * 0.5).transpose();  // another motion
  th(6, 21) = 0.9;
  c(7, 2) = -0.4;  // the strike for another serve
  TaskOutcome ref;
  task.Evaluate(c, th, &ref);
  BOOST_TEST(ref.simulated.sum() == 5);
  for (int threads : {1, 2}) {
    moeps::RolloutEngine engine(task, threads);
    TaskOutcome o;
    engine.Evaluate(c, th, &o);
    BOOST_TEST_CONTEXT("threads " << threads) {
      for (int r = 0; r < n; ++r) {
        BOOST_TEST(o.reward[r] == ref.reward[r]);
        BOOST_TEST(o.distance[r] == ref.distance[r]);
        BOOST_TEST(o.simulated[r] == ref.simulated[r]);
        BOOST_TEST(o.unstable[r] == ref.unstable[r]);
        BOOST_TEST(o.context_valid[r] == ref.context_valid[r]);
      }
    }
  }
  const Eigen::MatrixXd c_rev = c.colwise().reverse(), th_rev = th.colwise().reverse();
  TaskOutcome rev;
  const auto worker = task.MakeWorker();
  worker->Evaluate(c_rev, th_rev, &rev);
  for (int r = 0; r < n; ++r) {
    BOOST_TEST(rev.reward[n - 1 - r] == ref.reward[r]);
    BOOST_TEST(rev.distance[n - 1 - r] == ref.distance[r]);
  }
}

// Success is the episode's own test, carried in TaskOutcome::success: it agrees with the episode's landing, and
// Success() refuses an outcome without it.
BOOST_AUTO_TEST_CASE(success_is_the_episodes_landing_test) {
  const TableTennis& task = Task();
  Eigen::MatrixXd c(3, 4), th(3, 22);
  c.row(0) = kStrikeContext.transpose();  // success
  c.row(1) = kStrikeContext.transpose();
  c(1, 0) -= 0.5;  // the same landing 0.5 m short of this target: no success
  c.row(2) = kStrikeContext.transpose();
  for (int r = 0; r < 3; ++r) th.row(r) = Strike().transpose();
  th.row(2) = Hold(0.5).transpose();  // no hit
  TaskOutcome o;
  task.Evaluate(c, th, &o);
  const Eigen::VectorXi s = task.Success(o);
  BOOST_TEST(s[0] == 1);
  BOOST_TEST(s[1] == 0);
  BOOST_TEST(s[2] == 0);
  BOOST_TEST((s.array() == o.success.array()).all());
  BOOST_TEST((s.array() == (o.distance.array() < 0.2).cast<int>()).all());
  BOOST_TEST(task.SuccessDescription().find("0.2 m") != std::string::npos);
  TaskOutcome none;
  none.reward.setZero(3);
  BOOST_CHECK_THROW(task.Success(none), std::invalid_argument);
}

// The benchmark floor simulates the same number of steps as the task's episodes and refuses invalid durations.
BOOST_AUTO_TEST_CASE(bare_loop_runs_the_episodes_steps) {
  const TableTennis& task = Task();
  Eigen::MatrixXd c(2, 4), th(2, 22);
  c.row(0) = kStrikeContext.transpose();
  c.row(1) = kStrikeContext.transpose();
  th.row(0) = Strike().transpose();
  th.row(1) = Hold(0.3).transpose();
  long steps = 0;
  double checksum = 0;
  const double seconds = task.BareLoop(c, th, &checksum, &steps);
  BOOST_TEST(seconds > 0);
  BOOST_TEST(std::isfinite(checksum));
  BOOST_TEST(steps == TableTennis::HitSteps(Strike()[21]) + TableTennis::DecelerationSteps(Strike()[21]) + 150 + 1000);
  th(1, 21) = 0.05;
  BOOST_CHECK_THROW(task.BareLoop(c, th), std::invalid_argument);
}

// A short SVSL run with the preset (one component, the reference's initialisation) improves the fresh samples'
// reward, and the trainer counts only the simulated rows as environment samples.
BOOST_AUTO_TEST_CASE(short_training_improves_the_reward) {
  const TableTennis& task = Task();
  const std::unique_ptr<moeps::TaskWorker> worker = task.MakeWorker();
  long simulated = 0, rows = 0;
  moeps::SvslConfig config = moeps::SvslConfig::Preset("table-tennis-4d");
  config.components = 1;
  config.iterations_per_component = 20;
  config.prior_iterations = 0;
  moeps::SvslRunSettings run;
  run.seed = 1;
  moeps::SvslTrainer trainer(
      config, task.context_lower(), task.context_upper(), task.parameter_dim(),
      [&](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, moeps::SampleEvaluation* out) {
        TaskOutcome o;
        worker->Evaluate(c, th, &o);
        out->reward = o.reward;
        out->simulated = o.simulated;
        out->success = task.Success(o);
        simulated += o.simulated.sum();
        rows += o.reward.size();
      },
      run);
  double first = 0, last = 0;
  long sim_first = 0, sim_last = 0;
  while (!trainer.done()) {
    const long before = simulated;
    const moeps::IterationMetrics m = trainer.Step();
    if (m.iteration <= 3) {
      first += m.mean_reward / 3.0;
      sim_first += simulated - before;
    }
    if (m.iteration > trainer.total_iterations() - 3) {
      last += m.mean_reward / 3.0;
      sim_last += simulated - before;
    }
  }
  BOOST_TEST_MESSAGE("table-tennis-4d, 1 component, " << trainer.total_iterations() << " iterations: reward " << first
                                                      << " (iterations 1-3) -> " << last << " (last 3); "
                                                      << "simulated rows " << sim_first << " -> " << sim_last << "; "
                                                      << simulated << " of " << rows << " rows simulated");
  // Measured (seed 1, 20 iterations, 4 s): -14.5 -> -1.7, simulated rows 13 -> 122 per 3 iterations: the
  // punished share falls as the context distribution moves into the box and the durations become valid (the
  // task reward proper needs far longer runs). Asserted: 25 % better and more rows simulated at the end.
  BOOST_TEST(last > first + 0.25 * std::abs(first));
  BOOST_TEST(sim_last > sim_first);
  BOOST_TEST(trainer.rejected_total() == 0);
  BOOST_TEST(trainer.env_samples() == simulated);
}

// ---------------------------------------------------------------------- Di-SkilL's variant (fancy_gym)

BOOST_AUTO_TEST_CASE(fg_variant_shapes_region_and_checks) {
  const auto t4 = moeps::MakeTask("table-tennis-4d-fg");
  const auto t5 = moeps::MakeTask("table-tennis-5d");
  BOOST_TEST(t4->context_dim() == 4);
  BOOST_TEST(t5->context_dim() == 5);
  BOOST_TEST(t4->parameter_dim() == 23);
  BOOST_TEST(t5->parameter_dim() == 23);
  BOOST_TEST(t5->context_lower()[2] == 1.5);
  BOOST_TEST(t5->context_upper()[2] == 4.0);
  // The serve rules (ball first): at v_x = 2.5 a serve from x_b = -0.2 lands beyond the table.
  BOOST_TEST(t4->ContextInRegion(Eigen::Vector4d(-0.5, 0.0, -0.5, 0.0)));
  BOOST_TEST(!t4->ContextInRegion(Eigen::Vector4d(-0.2, 0.0, -0.5, 0.0)));
  BOOST_TEST(t4->ContextInRegion(Eigen::Vector4d(-0.21, 0.0, -0.5, 0.0)));
  BOOST_TEST(!t4->ContextInRegion(Eigen::Vector4d(-0.5, 0.62, -0.5, 0.0)));  // |y_b| > 0.6, inside the box
  Eigen::VectorXd c5(5);
  c5 << -0.3, 0.0, 4.0, -0.5, 0.0;  // fast from near the net: too long
  BOOST_TEST(!t5->ContextInRegion(c5));
  c5 << -1.0, 0.0, 1.5, -0.5, 0.0;  // slow from far back: into the net
  BOOST_TEST(!t5->ContextInRegion(c5));
  c5 << -0.8, 0.0, 2.0, -0.5, 0.0;
  BOOST_TEST(t5->ContextInRegion(c5));
  moeps::Rng rng(3);
  const Eigen::MatrixXd cs = moeps::SampleTaskContexts(*t5, 500, rng);
  for (Eigen::Index i = 0; i < cs.rows(); ++i) BOOST_TEST(t5->ContextInRegion(cs.row(i).transpose()));
  // Invalid timing: not simulated, punished by 3 x the excesses (the weights are 0: no joint term).
  const auto& fg = dynamic_cast<const moeps::TableTennisFg&>(*t4);
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(23);
  theta(0) = 0.4;
  theta(1) = 0.7;
  double punishment = 0;
  Eigen::MatrixXd q, qd;
  BOOST_TEST(!fg.PreCheck(theta, &punishment, &q, &qd));
  BOOST_TEST(punishment == -(3 * 0.16 + 3 * 0.1), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(q.rows() == 350);
  // Zero weights: the arm holds its start (the ProDMP's goal is the start posture).
  theta(0) = 1.0;
  theta(1) = 0.2;
  BOOST_TEST(fg.PreCheck(theta, &punishment, &q, &qd));
  for (Eigen::Index k = 0; k < q.rows(); ++k)
    BOOST_TEST((q.row(k).transpose() - moeps::TableTennis::StartPosture()).cwiseAbs().maxCoeff() < 1e-12);
  // A huge weight drives a joint past its bound: punished by the mean excess.
  theta(2 + 3 * 3 + 1) = 50.0;  // joint 3's middle weight
  BOOST_TEST(!fg.PreCheck(theta, &punishment, &q, &qd));
  BOOST_TEST(punishment < 0.0);
  BOOST_TEST(punishment > -50.0);
}

BOOST_AUTO_TEST_CASE(fg_variant_episodes) {
  const auto task = moeps::MakeTask("table-tennis-4d-fg");
  Eigen::MatrixXd c(3, 4), th = Eigen::MatrixXd::Zero(3, 23);
  c << -0.5, 0.0, -0.5, 0.0, -0.6, 0.3, -0.4, -0.3, -0.5, 0.0, -0.5, 0.0;
  th.col(0).setConstant(1.0);
  th.col(1).setConstant(0.2);
  th(2, 0) = 0.1;  // invalid duration
  moeps::TaskOutcome out;
  task->Evaluate(c, th, &out);
  // An arm at rest misses the ball: 0.2 (1 - tanh d^2), no success, no landing distance.
  for (int r = 0; r < 2; ++r) {
    BOOST_TEST(out.simulated(r) == 1);
    BOOST_TEST(out.unstable(r) == 0);
    BOOST_TEST(out.reward(r) > 0.0);
    BOOST_TEST(out.reward(r) <= 0.2);
    BOOST_TEST(out.success(r) == 0);
    BOOST_TEST(out.distance(r) == moeps::kTableTennisNoLanding);
  }
  BOOST_TEST(out.simulated(2) == 0);
  BOOST_TEST(out.reward(2) == -3 * 0.46, boost::test_tools::tolerance(1e-12));
  // Deterministic and independent of the batch.
  moeps::TaskOutcome one;
  task->Evaluate(c.topRows(1), th.topRows(1), &one);
  BOOST_TEST(one.reward(0) == out.reward(0));
  BOOST_TEST(out.reward(2 - 2) == out.reward(0));
}

#endif  // MOEPS_HAVE_MUJOCO
