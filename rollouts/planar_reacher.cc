#include "moeps/rollouts/planar_reacher.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "moeps/models/linalg.h"
#include "moeps/common/check.h"

namespace moeps {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kPi = 3.141592653589793238462643383279;

using Box = PlanarReacher::Box;

// The obstacles as plain data for the hot loop (the same numbers as Obstacles()).
constexpr Box kBoxes[3] = {{2.5, 3.3, -0.5, 0.5}, {2.7, 3.5, -3.5, -2.5}, {3.0, 3.8, 2.5, 3.5}};
// Their union's bounding box: a segment missing it misses every obstacle.
constexpr double kAllX0 = 2.5, kAllX1 = 3.8, kAllY0 = -3.5, kAllY1 = 3.5;

inline double Wrap(double a) { return (a >= -kPi && a <= kPi) ? a : std::remainder(a, kTwoPi); }

// Liang-Barsky: clip the parameter interval [0, 1] of a + t (b - a) against the four half-planes of the box.
// Closed sets throughout, so touching counts.
inline bool SegmentBox(double ax, double ay, double bx, double by, const Box& box) {
  // Cheap rejection by bounding boxes (also settles every case a degenerate direction would make delicate).
  if (std::fmax(ax, bx) < box.x0 || std::fmin(ax, bx) > box.x1 || std::fmax(ay, by) < box.y0 ||
      std::fmin(ay, by) > box.y1)
    return false;
  const double dx = bx - ax, dy = by - ay;
  double t0 = 0.0, t1 = 1.0;
  // p t <= q for each boundary.
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {ax - box.x0, box.x1 - ax, ay - box.y0, box.y1 - ay};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) return false;  // parallel to this boundary and outside it
    } else {
      const double r = q[k] / p[k];
      if (p[k] < 0.0) {
        if (r > t0) t0 = r;  // entering
      } else {
        if (r < t1) t1 = r;  // leaving
      }
      if (t0 > t1) return false;
    }
  }
  return true;
}

}  // namespace

bool PlanarReacherOptions::IsValid(std::string* why) const {
  if (why) why->clear();
  return true;
}

PlanarReacher::PlanarReacher(PlanarReacherOptions options) : options_(options), lower_(2), upper_(2) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("PlanarReacherOptions: " + why);
  lower_ << 4.5, -6.0;
  upper_ << 7.0, 6.0;
}

const std::vector<PlanarReacher::Box>& PlanarReacher::Obstacles() {
  static const std::vector<Box> boxes(std::begin(kBoxes), std::end(kBoxes));
  return boxes;
}

bool PlanarReacher::SegmentIntersectsBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Box& box) {
  return SegmentBox(a.x(), a.y(), b.x(), b.y(), box);
}

double PlanarReacher::WrapAngle(double angle) { return Wrap(angle); }

Eigen::Matrix2Xd PlanarReacher::JointPositions(const Eigen::Ref<const Eigen::VectorXd>& theta) const {
  MOEPS_REQUIRE(theta.size() == kLinks, "theta.size()", theta.size(), "must be 10 (one angle per link)");
  RequireFinite("theta", theta);
  Eigen::Matrix2Xd p(2, kLinks + 1);
  double x = 0.0, y = 0.0, phi = 0.0;
  p.col(0).setZero();
  for (int i = 0; i < kLinks; ++i) {
    phi += Wrap(theta[i]);
    x += kLinkLength * std::cos(phi);
    y += kLinkLength * std::sin(phi);
    p(0, i + 1) = x;
    p(1, i + 1) = y;
  }
  return p;
}

void PlanarReacher::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                             const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) const {
  MOEPS_REQUIRE(out != nullptr, "out", "null", "must point to a TaskOutcome");
  RequireBatch(contexts, theta);

  const Eigen::Index n = contexts.rows();
  out->Resize(n);
  const double cx0 = lower_[0], cx1 = upper_[0], cy0 = lower_[1], cy1 = upper_[1];
  const int first_penalized = options_.penalize_first_joint ? 0 : 1;

  for (Eigen::Index r = 0; r < n; ++r) {
    double px[kLinks + 1], py[kLinks + 1];
    px[0] = 0.0;
    py[0] = 0.0;
    double phi = 0.0, penalty = 0.0;
    for (int i = 0; i < kLinks; ++i) {
      const double a = Wrap(theta(r, i));
      if (i >= first_penalized) penalty += a * a;
      phi += a;
      px[i + 1] = px[i] + kLinkLength * std::cos(phi);
      py[i + 1] = py[i] + kLinkLength * std::sin(phi);
    }

    bool collided = false;
    for (int i = 0; i < kLinks && !collided; ++i) {
      const double ax = px[i], ay = py[i], bx = px[i + 1], by = py[i + 1];
      if (std::fmax(ax, bx) < kAllX0 || std::fmin(ax, bx) > kAllX1 || std::fmax(ay, by) < kAllY0 ||
          std::fmin(ay, by) > kAllY1)
        continue;
      for (const Box& box : kBoxes)
        if (SegmentBox(ax, ay, bx, by, box)) {
          collided = true;
          break;
        }
    }

    const double cx = contexts(r, 0), cy = contexts(r, 1);
    const bool valid = cx >= cx0 && cx <= cx1 && cy >= cy0 && cy <= cy1;
    const double ex = px[kLinks] - cx, ey = py[kLinks] - cy;
    const double d2 = ex * ex + ey * ey;

    out->reward[r] = -2.0 * d2 - penalty - (collided ? kCollisionPenalty : 0.0) - (valid ? 0.0 : kOutsidePenalty);
    out->distance[r] = std::sqrt(d2);
    out->collision[r] = collided ? 1 : 0;
    out->context_valid[r] = valid ? 1 : 0;
  }
}

}  // namespace moeps
