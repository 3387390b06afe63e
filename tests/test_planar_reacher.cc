// Tests of the planar reacher task (docs/formulas.md Sec. 6) and the task registry (rollouts/task.h).
#define BOOST_TEST_MODULE planar_reacher
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/task.h"
#include "test_util.h"

using moeps::PlanarReacher;
using moeps::PlanarReacherOptions;
using moeps::TaskOutcome;
using moeps_test::MessageHas;
using Box = PlanarReacher::Box;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const double kPi = std::acos(-1.0);

Eigen::Matrix<double, 1, 10> Theta(std::initializer_list<double> head) {
  Eigen::Matrix<double, 1, 10> t = Eigen::Matrix<double, 1, 10>::Zero();
  int i = 0;
  for (double v : head) t[i++] = v;
  return t;
}

// Up four links, then right six: (0,0) -> (0,4) -> (6,4). Clear of every box (box 3 ends at y = 3.5).
Eigen::Matrix<double, 1, 10> UpThenRight() {
  Eigen::Matrix<double, 1, 10> t = Eigen::Matrix<double, 1, 10>::Zero();
  t[0] = kPi / 2;
  t[4] = -kPi / 2;
  return t;
}

TaskOutcome EvaluateOne(const PlanarReacher& task, const Eigen::Matrix<double, 1, 10>& theta, double cx, double cy) {
  Eigen::MatrixXd c(1, 2);
  c << cx, cy;
  Eigen::MatrixXd t = theta;
  TaskOutcome out;
  task.Evaluate(c, t, &out);
  return out;
}

// An independent segment-box test: endpoints inside, or the segment crosses one of the four edges
// (orientation tests with collinear overlap).
double Cross(double ax, double ay, double bx, double by, double cx, double cy) {
  return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}
bool OnSegment(double ax, double ay, double bx, double by, double px, double py) {
  return std::min(ax, bx) <= px && px <= std::max(ax, bx) && std::min(ay, by) <= py && py <= std::max(ay, by);
}
bool SegmentsMeet(double ax, double ay, double bx, double by, double cx, double cy, double dx, double dy) {
  const double d1 = Cross(cx, cy, dx, dy, ax, ay), d2 = Cross(cx, cy, dx, dy, bx, by);
  const double d3 = Cross(ax, ay, bx, by, cx, cy), d4 = Cross(ax, ay, bx, by, dx, dy);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  if (d1 == 0 && OnSegment(cx, cy, dx, dy, ax, ay)) return true;
  if (d2 == 0 && OnSegment(cx, cy, dx, dy, bx, by)) return true;
  if (d3 == 0 && OnSegment(ax, ay, bx, by, cx, cy)) return true;
  if (d4 == 0 && OnSegment(ax, ay, bx, by, dx, dy)) return true;
  return false;
}
bool ReferenceSegmentBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Box& r) {
  auto inside = [&](const Eigen::Vector2d& p) {
    return r.x0 <= p.x() && p.x() <= r.x1 && r.y0 <= p.y() && p.y() <= r.y1;
  };
  if (inside(a) || inside(b)) return true;
  const double xs[4][4] = {
      {r.x0, r.y0, r.x1, r.y0}, {r.x1, r.y0, r.x1, r.y1}, {r.x1, r.y1, r.x0, r.y1}, {r.x0, r.y1, r.x0, r.y0}};
  for (const auto& e : xs)
    if (SegmentsMeet(a.x(), a.y(), b.x(), b.y(), e[0], e[1], e[2], e[3])) return true;
  return false;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(registry)

BOOST_AUTO_TEST_CASE(make_task_by_name) {
  const std::vector<std::string> names = moeps::TaskNames();
  BOOST_TEST((std::find(names.begin(), names.end(), "planar-reacher") != names.end()));
  std::unique_ptr<moeps::Task> task = moeps::MakeTask("planar-reacher");
  BOOST_REQUIRE(task);
  BOOST_TEST(task->name() == "planar-reacher");
  BOOST_TEST(task->context_dim() == 2);
  BOOST_TEST(task->parameter_dim() == 10);
  BOOST_TEST(task->success_distance() == 0.1);
  BOOST_TEST(task->context_lower()[0] == 4.5);
  BOOST_TEST(task->context_lower()[1] == -6.0);
  BOOST_TEST(task->context_upper()[0] == 7.0);
  BOOST_TEST(task->context_upper()[1] == 6.0);
}

BOOST_AUTO_TEST_CASE(unknown_name_lists_known) {
  BOOST_CHECK_EXCEPTION(moeps::MakeTask("beer-pong-9000"), std::invalid_argument,
                        (MessageHas{"beer-pong-9000", "planar-reacher"}));
}

BOOST_AUTO_TEST_CASE(context_box) {
  PlanarReacher task;
  BOOST_TEST(task.InContextBox(Eigen::Vector2d(4.5, -6.0)));
  BOOST_TEST(task.InContextBox(Eigen::Vector2d(7.0, 6.0)));
  BOOST_TEST(task.InContextBox(Eigen::Vector2d(5.0, 0.0)));
  BOOST_TEST(!task.InContextBox(Eigen::Vector2d(4.4999, 0.0)));
  BOOST_TEST(!task.InContextBox(Eigen::Vector2d(5.0, 6.0001)));
  BOOST_TEST(!task.InContextBox(Eigen::Vector2d(kNan, 0.0)));
  BOOST_CHECK_EXCEPTION(task.InContextBox(Eigen::Vector3d(5, 0, 0)), std::invalid_argument,
                        (MessageHas{"context.size() = 3"}));
}

BOOST_AUTO_TEST_CASE(outcome_resize) {
  TaskOutcome o;
  o.Resize(7);
  BOOST_TEST(o.reward.size() == 7);
  BOOST_TEST(o.distance.size() == 7);
  BOOST_TEST(o.collision.size() == 7);
  BOOST_TEST(o.context_valid.size() == 7);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(planar_reacher)

BOOST_AUTO_TEST_CASE(obstacles_as_in_the_paper) {
  const auto& b = PlanarReacher::Obstacles();
  BOOST_REQUIRE(b.size() == 3u);
  BOOST_TEST(b[0].x0 == 2.5);
  BOOST_TEST(b[0].x1 == 3.3);
  BOOST_TEST(b[0].y0 == -0.5);
  BOOST_TEST(b[0].y1 == 0.5);
  BOOST_TEST(b[1].x0 == 2.7);
  BOOST_TEST(b[1].x1 == 3.5);
  BOOST_TEST(b[1].y0 == -3.5);
  BOOST_TEST(b[1].y1 == -2.5);
  BOOST_TEST(b[2].x0 == 3.0);
  BOOST_TEST(b[2].x1 == 3.8);
  BOOST_TEST(b[2].y0 == 2.5);
  BOOST_TEST(b[2].y1 == 3.5);
}

BOOST_AUTO_TEST_CASE(straight_arm_by_hand) {
  PlanarReacher task;
  // theta = 0: the arm lies on the x axis, tip (10, 0); link 3 ((2,0)-(3,0)) runs through box 1.
  const Eigen::Matrix2Xd p = task.JointPositions(Theta({}).transpose());
  BOOST_REQUIRE(p.cols() == 11);
  for (int i = 0; i <= 10; ++i) {
    BOOST_TEST(p(0, i) == double(i));
    BOOST_TEST(p(1, i) == 0.0);
  }
  const TaskOutcome o = EvaluateOne(task, Theta({}), 6.0, 0.0);
  BOOST_TEST(o.distance[0] == 4.0);
  BOOST_TEST(o.collision[0] == 1);
  BOOST_TEST(o.context_valid[0] == 1);
  BOOST_TEST(o.reward[0] == -2.0 * 16.0 - 3.0);  // -2 d^2 - ||0||^2 - 3 (collision)
}

BOOST_AUTO_TEST_CASE(clear_posture_by_hand) {
  // Up to (0,4), then right to (6,4): no box touched, target reached.
  PlanarReacher paper;
  const Eigen::Matrix2Xd p = paper.JointPositions(UpThenRight().transpose());
  BOOST_TEST(std::abs(p(0, 4)) < 1e-12);
  BOOST_TEST(std::abs(p(1, 4) - 4.0) < 1e-12);
  BOOST_TEST(std::abs(p(0, 10) - 6.0) < 1e-12);
  BOOST_TEST(std::abs(p(1, 10) - 4.0) < 1e-12);
  TaskOutcome o = EvaluateOne(paper, UpThenRight(), 6.0, 4.0);
  BOOST_TEST(o.collision[0] == 0);
  BOOST_TEST(o.distance[0] < 1e-12);
  BOOST_TEST(o.reward[0] == -kPi * kPi / 2, boost::test_tools::tolerance(1e-12));  // two joints of pi/2

  // The reference code's variant: the first joint is not penalised.
  PlanarReacherOptions ref;
  ref.penalize_first_joint = false;
  PlanarReacher reference(ref);
  o = EvaluateOne(reference, UpThenRight(), 6.0, 4.0);
  BOOST_TEST(o.reward[0] == -kPi * kPi / 4, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(reference.options().penalize_first_joint == false);
}

BOOST_AUTO_TEST_CASE(collision_with_each_box) {
  PlanarReacher task;
  // Box 2 [2.7,3.5]x[-3.5,-2.5]: point the arm at its centre (3.1, -3); the line passes through it.
  // Box 3 [3.0,3.8]x[2.5,3.5]: point at (3.4, 3).
  // A ray towards (0.5, -8) passes left of every box.
  const double angles[3] = {std::atan2(-3.0, 3.1), std::atan2(3.0, 3.4), std::atan2(-8.0, 0.5)};
  const int expect[3] = {1, 1, 0};
  for (int k = 0; k < 3; ++k) {
    const TaskOutcome o = EvaluateOne(task, Theta({angles[k]}), 6.0, 0.0);
    BOOST_TEST(o.collision[0] == expect[k], "ray " << k);
  }
}

BOOST_AUTO_TEST_CASE(wrapping) {
  PlanarReacher task;
  const TaskOutcome a = EvaluateOne(task, Theta({0.1, 0.2}), 6.0, 1.0);
  const TaskOutcome b = EvaluateOne(task, Theta({2 * kPi + 0.1, 0.2 - 4 * kPi}), 6.0, 1.0);
  BOOST_TEST(std::abs(a.reward[0] - b.reward[0]) < 1e-12);
  BOOST_TEST(std::abs(a.distance[0] - b.distance[0]) < 1e-12);
  BOOST_TEST(a.collision[0] == b.collision[0]);
  const Eigen::Matrix2Xd pa = task.JointPositions(Theta({0.1, 0.2}).transpose());
  const Eigen::Matrix2Xd pb = task.JointPositions(Theta({2 * kPi + 0.1, 0.2 - 4 * kPi}).transpose());
  BOOST_TEST((pa - pb).cwiseAbs().maxCoeff() < 1e-12);

  // The penalty uses the wrapped angle: -3 pi / 2 is pi / 2, so ||theta||^2 = (pi/2)^2, not (3 pi/2)^2.
  const TaskOutcome up = EvaluateOne(task, Theta({kPi / 2}), 0.0, 10.0);  // arm straight up, tip on target
  const TaskOutcome wrapped = EvaluateOne(task, Theta({-3 * kPi / 2}), 0.0, 10.0);
  BOOST_TEST(up.reward[0] == -kPi * kPi / 4 - 10.0, boost::test_tools::tolerance(1e-12));  // (0,10) is outside
  BOOST_TEST(std::abs(wrapped.reward[0] - up.reward[0]) < 1e-12);

  BOOST_TEST(PlanarReacher::WrapAngle(0.5) == 0.5);
  BOOST_TEST(PlanarReacher::WrapAngle(kPi) == kPi);
  BOOST_TEST(PlanarReacher::WrapAngle(-kPi) == -kPi);
  BOOST_TEST(std::abs(PlanarReacher::WrapAngle(3 * kPi / 2) + kPi / 2) < 1e-15);
  for (double a : {-100.0, -7.0, 4.0, 1e6}) BOOST_TEST(std::abs(PlanarReacher::WrapAngle(a)) <= kPi);
}

BOOST_AUTO_TEST_CASE(outside_context_costs_exactly_ten) {
  PlanarReacher task;
  // Tip (10, 0); (7, 0) is inside the box, (13, 0) outside, both at distance 3.
  Eigen::MatrixXd c(2, 2);
  c << 7.0, 0.0, 13.0, 0.0;
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(2, 10);
  TaskOutcome o;
  task.Evaluate(c, t, &o);
  BOOST_TEST(o.distance[0] == 3.0);
  BOOST_TEST(o.distance[1] == 3.0);
  BOOST_TEST(o.context_valid[0] == 1);
  BOOST_TEST(o.context_valid[1] == 0);
  BOOST_TEST(o.reward[0] == -2.0 * 9.0 - 3.0);
  BOOST_TEST(o.reward[1] - o.reward[0] == -10.0);
}

BOOST_AUTO_TEST_CASE(input_errors_name_the_field) {
  PlanarReacher task;
  TaskOutcome o;
  Eigen::MatrixXd c = Eigen::MatrixXd::Constant(3, 2, 5.0), t = Eigen::MatrixXd::Zero(3, 10);
  BOOST_CHECK_NO_THROW(task.Evaluate(c, t, &o));
  BOOST_CHECK_EXCEPTION(task.Evaluate(Eigen::MatrixXd::Zero(3, 3), t, &o), std::invalid_argument,
                        (MessageHas{"contexts = 3 x 3", "2 columns"}));
  BOOST_CHECK_EXCEPTION(task.Evaluate(c, Eigen::MatrixXd::Zero(3, 9), &o), std::invalid_argument,
                        (MessageHas{"theta = 3 x 9", "10 columns"}));
  BOOST_CHECK_EXCEPTION(task.Evaluate(c, Eigen::MatrixXd::Zero(4, 10), &o), std::invalid_argument,
                        (MessageHas{"theta = 4 x 10", "rows"}));
  BOOST_CHECK_EXCEPTION(task.Evaluate(c, t, nullptr), std::invalid_argument, (MessageHas{"out"}));
  Eigen::MatrixXd bad_t = t;
  bad_t(1, 4) = kNan;
  BOOST_CHECK_EXCEPTION(task.Evaluate(c, bad_t, &o), std::invalid_argument, (MessageHas{"theta(1, 4)", "finite"}));
  Eigen::MatrixXd bad_c = c;
  bad_c(2, 1) = kInf;
  BOOST_CHECK_EXCEPTION(task.Evaluate(bad_c, t, &o), std::invalid_argument, (MessageHas{"contexts(2, 1)", "finite"}));
  BOOST_CHECK_EXCEPTION(task.JointPositions(Eigen::VectorXd::Zero(9)), std::invalid_argument,
                        (MessageHas{"theta.size() = 9"}));
  Eigen::VectorXd nan_theta = Eigen::VectorXd::Zero(10);
  nan_theta[3] = kNan;
  BOOST_CHECK_EXCEPTION(task.JointPositions(nan_theta), std::invalid_argument, (MessageHas{"theta(3, 0)"}));
  // An empty batch is fine.
  task.Evaluate(Eigen::MatrixXd::Zero(0, 2), Eigen::MatrixXd::Zero(0, 10), &o);
  BOOST_TEST(o.reward.size() == 0);
}

BOOST_AUTO_TEST_CASE(batch_matches_joint_positions_and_reference) {
  // Random postures (angles up to +-2 pi, so wrapping matters) over a batch; every row must agree with a
  // one-posture reference computed from JointPositions and an independent segment-box test.
  PlanarReacher task;
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> angle(-2 * kPi, 2 * kPi), small(-0.6, 0.6), cx(3.5, 8.0), cy(-7.0, 7.0);
  const int n = 4000;
  Eigen::MatrixXd c(n, 2), t(n, 10);
  for (int r = 0; r < n; ++r) {
    c(r, 0) = cx(gen);
    c(r, 1) = cy(gen);
    for (int i = 0; i < 10; ++i) t(r, i) = (r % 2 == 0) ? angle(gen) : (i == 0 ? angle(gen) : small(gen));
  }
  TaskOutcome o;
  task.Evaluate(c, t, &o);
  int collisions = 0, invalid = 0;
  for (int r = 0; r < n; ++r) {
    const Eigen::Matrix2Xd p = task.JointPositions(t.row(r).transpose());
    bool hit = false;
    for (int i = 0; i < 10; ++i)
      for (const Box& b : PlanarReacher::Obstacles()) hit = hit || ReferenceSegmentBox(p.col(i), p.col(i + 1), b);
    double pen = 0;
    for (int i = 0; i < 10; ++i) pen += std::pow(PlanarReacher::WrapAngle(t(r, i)), 2);
    const double d = (p.col(10) - c.row(r).transpose()).norm();
    const bool valid = task.InContextBox(c.row(r).transpose());
    const double reward = -2 * d * d - pen - (hit ? 3.0 : 0.0) - (valid ? 0.0 : 10.0);
    BOOST_TEST(o.collision[r] == (hit ? 1 : 0), "row " << r);
    BOOST_TEST(o.context_valid[r] == (valid ? 1 : 0), "row " << r);
    BOOST_TEST(std::abs(o.distance[r] - d) < 1e-12, "row " << r);
    BOOST_TEST(std::abs(o.reward[r] - reward) < 1e-10 * (1 + std::abs(reward)), "row " << r);
    collisions += hit;
    invalid += !valid;
  }
  // The sample exercises both outcomes of both indicators.
  BOOST_TEST(collisions > 100);
  BOOST_TEST(collisions < n - 100);
  BOOST_TEST(invalid > 100);

  // Evaluate on a non-contiguous block gives the same rows.
  Eigen::MatrixXd big = Eigen::MatrixXd::Zero(n + 3, 14);
  big.block(3, 1, n, 2) = c;
  big.block(3, 4, n, 10) = t;
  TaskOutcome ob;
  task.Evaluate(big.block(3, 1, n, 2), big.block(3, 4, n, 10), &ob);
  BOOST_TEST((ob.reward - o.reward).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST((ob.collision - o.collision).cwiseAbs().maxCoeff() == 0);
}

BOOST_AUTO_TEST_CASE(segment_box_corner_cases) {
  const Box b{2.5, 3.3, -0.5, 0.5};
  auto hit = [&](double ax, double ay, double bx, double by) {
    const bool lb = PlanarReacher::SegmentIntersectsBox(Eigen::Vector2d(ax, ay), Eigen::Vector2d(bx, by), b);
    const bool lb_rev = PlanarReacher::SegmentIntersectsBox(Eigen::Vector2d(bx, by), Eigen::Vector2d(ax, ay), b);
    BOOST_TEST(lb == lb_rev);
    BOOST_TEST(lb == ReferenceSegmentBox(Eigen::Vector2d(ax, ay), Eigen::Vector2d(bx, by), b));
    return lb;
  };
  BOOST_TEST(hit(2.0, 1.0, 2.5, 0.5));          // ends exactly at the corner (2.5, 0.5)
  BOOST_TEST(hit(2.25, 0.25, 2.75, 0.75));      // grazes the corner (2.5, 0.5) only
  BOOST_TEST(hit(2.25, 0.75, 2.75, 0.25));      // enters through the corner
  BOOST_TEST(hit(2.6, -0.1, 3.0, 0.2));         // fully inside
  BOOST_TEST(hit(2.9, 0.0, 2.9, 0.0));          // a point inside
  BOOST_TEST(hit(0.0, 0.0, 10.0, 0.0));         // through the middle
  BOOST_TEST(hit(0.0, 0.5, 10.0, 0.5));         // along the top edge
  BOOST_TEST(hit(3.3, -3.0, 3.3, 3.0));         // along the right edge line, crossing the whole edge
  BOOST_TEST(hit(2.0, 0.0, 2.5, 0.0));          // ends on the left edge
  BOOST_TEST(!hit(2.4, -1.0, 2.4, 1.0));        // parallel to the left edge, 0.1 outside
  BOOST_TEST(!hit(2.0, 0.0, 2.49, 0.0));        // stops 0.01 short
  BOOST_TEST(!hit(2.4, 0.5, 2.5, 0.6));         // passes the corner (2.5, 0.5) at 0.1 / sqrt 2
  BOOST_TEST(!hit(2.0, 1.0, 3.0, 0.5 + 1e-9));  // ends 1e-9 above the top edge
  BOOST_TEST(!hit(3.4, 0.6, 3.4, 0.6));         // a point outside
  BOOST_TEST(!hit(0.0, 0.51, 10.0, 0.51));      // parallel above the top edge
  BOOST_TEST(!hit(2.0, 0.0, 3.0, 2.0));         // diagonal passing above: at x = 2.5, y = 1
}

BOOST_AUTO_TEST_SUITE_END()
