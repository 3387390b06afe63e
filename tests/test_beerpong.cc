// Tests of the beer-pong task (rollouts/beerpong.h): the trajectory's definition, every check before the
// simulation with its punishment, a throw into the cup scoring the in-cup reward recomputed from the episode's
// trace, the two not-in-cup cases, instability, the table-contact abort and its corrected variant, the success
// flag through Task::Success and the rollout engine, identical outcomes for 1 and 2 threads and any row order,
// and the preset's start distribution.
#define BOOST_TEST_MODULE beerpong
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/mixture.h"
#include "moeps/objectives/svsl/config.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/beerpong.h"
#include "moeps/rollouts/rollout_engine.h"
#include "moeps/rollouts/task.h"
#include "moeps_config/config.h"
#include "test_util.h"

using moeps::Beerpong;
using moeps::BeerpongOptions;
using moeps::TaskOutcome;
using moeps_test::MessageHas;

BOOST_AUTO_TEST_CASE(the_preset_starts_as_the_reference) {
  const moeps::SvslConfig c = moeps::SvslConfig::Preset("beerpong");
  BOOST_TEST(c.components == 70);
  BOOST_TEST(c.iterations_per_component == 750);
  BOOST_TEST(c.buffer_component == 256);
  BOOST_TEST(c.samples_component == 24);
  BOOST_TEST(c.samples_context == 12);
  BOOST_TEST(c.init_expert_mean_std == 0.0);
  BOOST_REQUIRE(c.init_expert_variances.size() == 15u);
  for (int j = 0; j < 14; ++j) BOOST_TEST(c.init_expert_variances[j] == ((j % 7) % 2 == 0 ? 0.25 : 5.0));
  BOOST_TEST(c.init_expert_variances[14] == 0.25);
  // The list round-trips through its text form, and a bad entry is named with its position.
  moeps::SvslConfig d;
  d.Set("init_expert_variances", c.Get("init_expert_variances"));
  BOOST_TEST(d.init_expert_variances == c.init_expert_variances);
  d.Set("init_expert_variances", "");
  BOOST_TEST(d.init_expert_variances.empty());
  BOOST_CHECK_EXCEPTION(d.Set("init_expert_variances", "1, x, 2"), std::invalid_argument,
                        MessageHas({"init_expert_variances[1]", "x"}));
  d.Set("init_expert_variances", "1, -2");
  std::string why;
  BOOST_TEST(!d.IsValid(&why));
  BOOST_TEST(why.find("init_expert_variances") != std::string::npos);
}

#if !MOEPS_HAVE_MUJOCO

BOOST_AUTO_TEST_CASE(without_mujoco_the_task_says_so) {
  BOOST_CHECK_EXCEPTION(Beerpong(), std::invalid_argument, MessageHas({"Beerpong", "no MuJoCo"}));
}

#else

#include "moeps_config/mjcf_beerpong.h"

namespace {

// A throw found by random search over theta at the cup position (0, -1.7): it lands in the cup.
Eigen::VectorXd InCupTheta() {
  Eigen::VectorXd t(15);
  t << -0.24519303383608076, 2.9711223594859573, -0.052086594248304981, -3.445876294297324, 0.33835198686611262,
      -1.4220046480756989, -1.0085120642545511, 0.35244490208075946, 0.088854275774470776, -0.99417131777115642,
      0.20673787578630839, 2.3946207178479679, -0.68225942223076264, -1.4794814845533162, 0.57;
  return t;
}
const Eigen::Vector2d kCup(0.0, -1.7);

// The sites the reward measures from: rim and floor centre, 0.1337 m behind the context point.
Eigen::Vector3d Rim(const Eigen::Vector2d& c) { return Eigen::Vector3d(c[0], c[1] - 0.1337, 0.95); }
Eigen::Vector3d Floor(const Eigen::Vector2d& c) { return Eigen::Vector3d(c[0], c[1] - 0.1337, 0.865); }

TaskOutcome EvaluateRow(const Beerpong& task, const Eigen::Vector2d& c, const Eigen::VectorXd& theta) {
  TaskOutcome o;
  task.Evaluate(c.transpose(), theta.transpose(), &o);
  return o;
}

}  // namespace

BOOST_AUTO_TEST_CASE(the_trajectory_is_the_reference_promp) {
  const Beerpong task;
  Eigen::VectorXd theta = InCupTheta();
  for (double L : {0.1, 0.57, 1.3}) {  // N = 23, 117, 263
    theta[14] = L;
    Eigen::MatrixXd q, qd;
    task.DesiredTrajectory(theta, &q, &qd);
    const int n = static_cast<int>(L / 0.005 + 3.5);
    BOOST_REQUIRE(q.rows() == n);
    BOOST_TEST(Beerpong::TrajectoryLength(L) == n);
    // The definition restated: normalised Gaussians at -0.01, 0.33, 0.67, 1.01 (variance 0.01) on z = k / (n - 1),
    // the last two weighted by sqrt(0.02) theta[0..6] and theta[7..13].
    double worst = 0.0;
    for (int k = 0; k < n; ++k) {
      const double z = static_cast<double>(k) / (n - 1);
      double g[4], s = 0;
      const double centre[4] = {-0.01, 0.33, 0.67, 1.01};
      for (int i = 0; i < 4; ++i) s += g[i] = std::exp(-(z - centre[i]) * (z - centre[i]) / 0.02);
      for (int j = 0; j < 7; ++j) {
        const double want =
            Beerpong::StartPosture()[j] + std::sqrt(0.02) * (g[2] / s * theta[j] + g[3] / s * theta[7 + j]);
        worst = std::max(worst, std::abs(q(k, j) - want));
      }
    }
    BOOST_TEST(worst < 1e-13);
    // The velocities: the phase derivative divided by 3.5, the reference's constant. Checked against
    // fourth-order central differences in z where the grid resolves the basis (width 0.1): N >= 117.
    if (n < 100) continue;
    double worst_rate = 0.0, scale = 0.0;
    for (int k = 2; k + 2 < n; ++k)
      for (int j = 0; j < 7; ++j) {
        const double dz = (q(k - 2, j) - 8 * q(k - 1, j) + 8 * q(k + 1, j) - q(k + 2, j)) * (n - 1) / 12.0;
        worst_rate = std::max(worst_rate, std::abs(qd(k, j) * 3.5 - dz));
        scale = std::max(scale, std::abs(dz));
      }
    BOOST_TEST_CONTEXT("L = " << L) { BOOST_TEST(worst_rate < 1e-3 * scale); }
  }
  // The corrected variant divides by L instead: the same phase derivative, rescaled.
  BeerpongOptions co;
  co.corrected_velocity = true;
  const Beerpong corrected(co);
  Eigen::MatrixXd q1, qd1, q2, qd2;
  theta[14] = 0.57;
  task.DesiredTrajectory(theta, &q1, &qd1);
  corrected.DesiredTrajectory(theta, &q2, &qd2);
  BOOST_TEST((q1 - q2).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST((qd1 * 3.5 - qd2 * 0.57).cwiseAbs().maxCoeff() < 1e-12);
  // It starts at rest at the start posture (the weighted basis functions are e^-22 and less there).
  BOOST_TEST((q1.row(0).transpose() - Beerpong::StartPosture()).cwiseAbs().maxCoeff() < 1e-8);
  // A duration outside its range is refused by name.
  theta[14] = 2.0;
  BOOST_CHECK_EXCEPTION(task.DesiredTrajectory(theta, &q1, &qd1), std::invalid_argument,
                        MessageHas({"theta[14] (duration)", "2"}));
}

BOOST_AUTO_TEST_CASE(checks_before_simulation_in_their_order) {
  const Beerpong task;
  Eigen::VectorXd theta = InCupTheta();
  struct Case {
    const char* what;
    Eigen::Vector2d c;
    double duration;
    double weight_b1;  // theta[8]: row B of the shoulder pitch (its end position)
    double want;
  };
  const double d2 = 0.18 * 0.18 + 0.2 * 0.2;  // (0.5, -1.0) is 0.18 right of and 0.2 beyond the box
  const std::vector<Case> cases = {
      {"short", kCup, 0.05, theta[8], -30.0 - 10.0 * 0.05 * 0.05},
      {"long", kCup, 1.5, theta[8], -30.0 - 10.0 * 0.2 * 0.2},
      {"duration before context", Eigen::Vector2d(0.5, -1.0), 1.5, theta[8], -30.0 - 10.0 * 0.2 * 0.2},
      {"context", Eigen::Vector2d(0.5, -1.0), 0.57, theta[8], -30.0 - d2},
      {"context before joint limits", Eigen::Vector2d(0.5, -1.0), 0.57, 100.0, -30.0 - d2},
      {"joint limits", kCup, 0.57, 100.0, -30.0},  // shoulder pitch ends near 1.35 + 14 > 1.985
  };
  for (const Case& k : cases) {
    BOOST_TEST_CONTEXT(k.what) {
      Eigen::VectorXd t = theta;
      t[14] = k.duration;
      t[8] = k.weight_b1;
      const TaskOutcome o = EvaluateRow(task, k.c, t);
      BOOST_TEST(o.reward[0] == k.want, boost::test_tools::tolerance(1e-14));
      BOOST_TEST(o.simulated[0] == 0);  // not an environment sample
      BOOST_TEST(o.success[0] == 0);
      BOOST_TEST(o.context_valid[0] == (k.c == kCup ? 1 : 0));
      BOOST_TEST(std::isfinite(o.distance[0]));
    }
  }
}

BOOST_AUTO_TEST_CASE(a_throw_into_the_cup_scores_the_in_cup_reward) {
  const Beerpong task;
  const Eigen::VectorXd theta = InCupTheta();
  const TaskOutcome o = EvaluateRow(task, kCup, theta);
  BOOST_TEST(o.simulated[0] == 1);
  BOOST_TEST(o.unstable[0] == 0);
  BOOST_TEST(o.success[0] == 1);
  BOOST_TEST(task.Success(o)[0] == 1);
  BOOST_TEST(o.collision[0] == 0);
  const Beerpong::Trace tr = task.Replay(kCup, theta);
  BOOST_TEST(tr.in_cup);
  BOOST_TEST(tr.success);
  const int n = Beerpong::TrajectoryLength(theta[14]);
  BOOST_REQUIRE(static_cast<int>(tr.ball.size()) == n + 500);
  BOOST_REQUIRE(tr.torque_sq.size() == tr.ball.size());
  // The ball rests on the cup floor (centre one radius above it, inside the floor disk of radius 0.07).
  const Eigen::Vector3d last = tr.ball.back();
  const Eigen::Vector3d floor = Floor(kCup);
  BOOST_TEST(std::abs(last.z() - (0.865 + 0.025)) < 2e-3);
  BOOST_TEST(std::hypot(last.x() - floor.x(), last.y() + 0.132 - kCup.y()) < 0.07 - 0.025);
  // The reward recomputed from the trace: -(d_bot(T)^2 + 1.5e-4 mean_k |tau_k|^2).
  double tbar = 0;
  for (double t : tr.torque_sq) tbar += t;
  tbar /= static_cast<double>(tr.torque_sq.size());
  const double d_bot = (last - floor).norm();
  BOOST_TEST(o.reward[0] == -(d_bot * d_bot + 1.5e-4 * tbar), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(o.distance[0] == d_bot, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(tr.reward == o.reward[0]);
  // The carried phase: the ball follows the hand until step n, then flies.
  BOOST_TEST(tr.ball[n / 2].z() > 0.5);
}

BOOST_AUTO_TEST_CASE(the_ball_path_of_a_throw_is_read_from_its_contacts) {
  BOOST_TEST(Beerpong::BallPathName("") == "direct");
  BOOST_TEST(Beerpong::BallPathName("T") == "table");
  BOOST_TEST(Beerpong::BallPathName("TW") == "table-wall");
  const Beerpong task;
  const Eigen::VectorXd theta = InCupTheta();
  // The bounces seen in the ball's own track, independently of the contact list: after the release, before the
  // ball first comes within the cup's floor disk, a step where its vertical motion turns from falling to rising
  // with its centre near the table top (0.8125 m) plus its radius (up to 3 cm lower: the soft contact lets the
  // ball sink 1-2 cm into the table at a bounce), over the table's footprint.
  const int n = Beerpong::TrajectoryLength(theta[14]);
  auto table_bounces = [&](const Beerpong::Trace& tr, const Eigen::Vector2d& cup) {
    int bounces = 0;
    const Eigen::Vector3d f = Floor(cup);
    for (std::size_t k = static_cast<std::size_t>(n) + 2; k + 1 < tr.ball.size(); ++k) {
      const Eigen::Vector3d& b = tr.ball[k];
      if (std::hypot(b.x() - f.x(), b.y() - f.y()) < 0.08 && b.z() < 0.95) break;  // inside the cup
      const bool turns = tr.ball[k - 1].z() > b.z() && tr.ball[k + 1].z() > b.z();
      const bool at_top = b.z() > 0.8375 - 0.03 && b.z() < 0.8375 + 0.005 && std::abs(b.x()) < 0.4 && b.y() < -1.25;
      bounces += turns && at_top ? 1 : 0;
    }
    return bounces;
  };
  const Beerpong::Trace tr = task.Replay(kCup, theta);
  BOOST_REQUIRE(tr.success);
  int seen_bounces = 0;
  for (const Eigen::Vector2d& cup :
       {kCup, Eigen::Vector2d(0.1, -1.8), Eigen::Vector2d(-0.3, -1.3), Eigen::Vector2d(0.3, -2.1)}) {
    const Beerpong::Trace t = task.Replay(cup, theta);
    const int from_track = table_bounces(t, cup);
    BOOST_TEST_MESSAGE("cup (" << cup.transpose() << "): path '" << Beerpong::BallPathName(t.bounces)
                               << "', in the cup " << t.in_cup << ", table bounces from the track " << from_track);
    BOOST_TEST(static_cast<int>(std::count(t.bounces.begin(), t.bounces.end(), 'T')) == from_track);
    seen_bounces += from_track;
  }
  BOOST_TEST(seen_bounces >= 1);  // the comparison has met a bounce
  // A one-component library executing that throw: every draw succeeds, along that path.
  moeps::Mixture mix(2, 15);
  mix.Add(moeps::LinearGaussian(Eigen::MatrixXd::Zero(15, 2), theta, Eigen::MatrixXd::Identity(15, 15) * 1e-4),
          moeps::Gaussian(kCup, Eigen::Matrix2d::Identity()));
  Eigen::MatrixXd where(2, 2);
  where << kCup.x(), kCup.y(), 0.1, -1.8;
  const std::vector<moeps::BallPathsAtContext> paths = moeps::BeerpongBallPaths(mix, task, where, 7, 3);
  BOOST_REQUIRE(paths.size() == 2u);
  BOOST_TEST(paths[0].draws == 7);
  BOOST_TEST(paths[0].successes == 7);
  BOOST_TEST(paths[0].components == 1);
  BOOST_REQUIRE(paths[0].paths.size() == 1u);
  BOOST_TEST(paths[0].paths[0].first == Beerpong::BallPathName(tr.bounces));
  BOOST_TEST(paths[0].paths[0].second == 7);
  BOOST_TEST(paths[1].successes == 0);  // the same throw misses the moved cup
  BOOST_TEST(paths[1].paths.empty());
  BOOST_TEST(moeps::BallPathContexts(task).rows() == 12);
}

BOOST_AUTO_TEST_CASE(misses_with_and_without_a_touch) {
  const Beerpong task;
  // The same throw with the cup moved: the ball touches the cup or the table, but misses.
  const Eigen::Vector2d moved(0.1, -1.8);
  const Beerpong::Trace tr = task.Replay(moved, InCupTheta());
  BOOST_TEST(!tr.in_cup);
  BOOST_TEST(tr.touched);
  // No movement (zero weights): the ball is let go at the start posture and drops to the ground, touching
  // nothing that counts.
  Eigen::VectorXd still = Eigen::VectorXd::Zero(15);
  still[14] = 0.5;
  const Beerpong::Trace drop = task.Replay(kCup, still);
  BOOST_TEST(!drop.in_cup);
  BOOST_TEST(!drop.touched);
  double lowest = 1e300;  // it reaches the ground (and bounces: the ball's contact is stiff and weakly damped)
  for (const Eigen::Vector3d& b : drop.ball) lowest = std::min(lowest, b.z());
  BOOST_TEST(lowest < 0.035);
  for (const auto* t : {&tr, &drop}) {
    const Eigen::Vector2d c = t == &tr ? moved : kCup;
    double min_top = 1e300, tbar = 0;
    for (const Eigen::Vector3d& b : t->ball) min_top = std::min(min_top, (b - Rim(c)).squaredNorm());
    for (double s : t->torque_sq) tbar += s;
    tbar /= static_cast<double>(t->torque_sq.size());
    const double bot = (t->ball.back() - Floor(c)).squaredNorm();
    const double want = -(2.0 + (t->touched ? 0.0 : 2.0) + min_top + 0.5 * bot + 1e-4 * tbar);
    BOOST_TEST(t->reward == want, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(!t->success);
  }
  BOOST_TEST(EvaluateRow(task, moved, InCupTheta()).reward[0] == tr.reward);
}

BOOST_AUTO_TEST_CASE(an_unstable_episode_is_punished) {
  BeerpongOptions o;
  o.max_velocity = 1e-3;  // the arm's first uncontrolled step under gravity already exceeds it
  const Beerpong task(o);
  const TaskOutcome out = EvaluateRow(task, kCup, InCupTheta());
  BOOST_TEST(out.unstable[0] == 1);
  BOOST_TEST(out.simulated[0] == 1);
  BOOST_TEST(out.reward[0] == -30.0);
  BOOST_TEST(out.success[0] == 0);
  BOOST_TEST(std::isfinite(out.distance[0]));
}

BOOST_AUTO_TEST_CASE(a_link_touching_the_table_contact_box_aborts_unless_corrected) {
  // Our arm cannot reach the table, so the contact box is moved onto the arm's start posture for this test.
  std::string xml = moeps::mjcf::beerpong;
  const std::string from = "size=\"0.4 0.6 0.1\" pos=\"0 -1.85 0.7125\"";
  const auto at = xml.find(from);
  BOOST_REQUIRE(at != std::string::npos);
  xml.replace(at, from.size(), "size=\"0.2 0.2 0.05\" pos=\"0 -0.75 0.95\"");
  BeerpongOptions o;
  o.mjcf = xml;
  const Beerpong aborting(o);
  const TaskOutcome a = EvaluateRow(aborting, kCup, InCupTheta());
  BOOST_TEST(a.reward[0] == -500.0);
  BOOST_TEST(a.collision[0] == 1);
  BOOST_TEST(a.simulated[0] == 1);
  BOOST_TEST(a.success[0] == 0);
  o.table_contact_abort = false;
  const Beerpong running(o);
  const Beerpong::Trace tr = running.Replay(kCup, InCupTheta());
  BOOST_TEST(tr.table_contact);
  BOOST_TEST(tr.reward != -500.0);
  BOOST_TEST(static_cast<int>(tr.ball.size()) == Beerpong::TrajectoryLength(0.57) + 500);
  // On the unmodified model the same throw never touches it.
  BOOST_TEST(EvaluateRow(Beerpong(), kCup, InCupTheta()).collision[0] == 0);
}

BOOST_AUTO_TEST_CASE(threads_and_row_order_do_not_change_outcomes) {
  const Beerpong task;
  const int n = 8;
  Eigen::MatrixXd c(n, 2), th(n, 15);
  for (int i = 0; i < n; ++i) {
    c.row(i) = Eigen::Vector2d(-0.3 + 0.08 * i, -1.9 + 0.07 * i).transpose();
    th.row(i) = InCupTheta().transpose();
    th(i, 1) += 0.05 * i;
  }
  c.row(0) = kCup.transpose();
  th(5, 14) = 0.05;  // one row not simulated
  TaskOutcome one, two, reversed;
  moeps::RolloutEngine(task, 1).Evaluate(c, th, &one);
  moeps::RolloutEngine(task, 2).Evaluate(c, th, &two);
  moeps::RolloutEngine(task, 2).Evaluate(c.colwise().reverse(), th.colwise().reverse(), &reversed);
  BOOST_TEST(one.success[0] == 1);
  BOOST_TEST(one.simulated[5] == 0);
  for (int i = 0; i < n; ++i) {
    BOOST_TEST(one.reward[i] == two.reward[i]);
    BOOST_TEST(one.distance[i] == two.distance[i]);
    BOOST_TEST(one.success[i] == two.success[i]);
    BOOST_TEST(one.reward[i] == reversed.reward[n - 1 - i]);
    BOOST_TEST(one.success[i] == reversed.success[n - 1 - i]);
  }
}

BOOST_AUTO_TEST_CASE(the_task_is_registered_with_its_variant) {
  const auto t = moeps::MakeTask("beerpong");
  BOOST_TEST(t->context_dim() == 2);
  BOOST_TEST(t->parameter_dim() == 15);
  const auto v = moeps::MakeTask("beerpong-corrected");
  const auto* bp = dynamic_cast<const Beerpong*>(v.get());
  BOOST_REQUIRE(bp != nullptr);
  BOOST_TEST(bp->options().corrected_velocity);
  BOOST_TEST(!bp->options().table_contact_abort);
  BeerpongOptions bad;
  bad.duration_upper = 0.05;
  BOOST_CHECK_EXCEPTION(Beerpong{bad}, std::invalid_argument, MessageHas({"duration_upper", "0.05"}));
}

// A short SVSL run with the preset (one component, the reference's start: mean 0, so most durations start
// invalid) improves the test-free training reward, and only simulated rows count as environment samples.
BOOST_AUTO_TEST_CASE(a_short_training_improves_the_reward) {
  const Beerpong task;
  const std::unique_ptr<moeps::TaskWorker> worker = task.MakeWorker();
  moeps::SvslConfig config = moeps::SvslConfig::Preset("beerpong");
  config.components = 1;
  config.iterations_per_component = 35;
  config.prior_iterations = 0;
  moeps::SvslRunSettings run;
  run.seed = 2;
  long simulated = 0;
  moeps::SvslTrainer trainer(
      config, task.context_lower(), task.context_upper(), task.parameter_dim(),
      [&](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, moeps::SampleEvaluation* out) {
        TaskOutcome o;
        worker->Evaluate(c, th, &o);
        out->reward = o.reward;
        out->simulated = o.simulated;
        out->success = task.Success(o);
        out->in_region = o.context_valid;
        simulated += o.simulated.sum();
      },
      run);
  double first = 0, last = 0;
  while (!trainer.done()) {
    const moeps::IterationMetrics m = trainer.Step();
    if (m.iteration <= 5) first += m.mean_reward / 5.0;
    if (m.iteration > trainer.total_iterations() - 5) last += m.mean_reward / 5.0;
  }
  BOOST_TEST_MESSAGE("beerpong, 1 component, " << trainer.total_iterations() << " iterations: reward " << first
                                               << " (iterations 1-5) -> " << last << " (last 5); " << simulated
                                               << " rows simulated, " << trainer.env_samples()
                                               << " environment samples");
  // Measured (seed 2, 35 iterations, 6 s): -24.0 -> -11.9 (most of it the durations becoming valid; in the
  // cup needs far longer runs). Asserted: 40 % better.
  BOOST_TEST(last > first + 0.4 * std::abs(first));
  BOOST_TEST(trainer.env_samples() == simulated);
}

#endif  // MOEPS_HAVE_MUJOCO
