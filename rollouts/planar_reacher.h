// The planar reacher (SVSL paper App. C.1; docs/formulas.md Sec. 6): a 10-link planar arm must put its tip on a target
// while avoiding three box obstacles.
//
//   theta  = the 10 relative joint angles (d = 10), each wrapped to [-pi, pi] before use;
//   link i has length 1 and absolute angle phi_i = theta_1 + ... + theta_i (angle 0 points along +x);
//   the base is at the origin, joint positions p_0 = (0,0), p_i = p_{i-1} + (cos phi_i, sin phi_i), tip f(theta) = p_10;
//   context c = the target (x, y), valid box [4.5, 7] x [-6, 6] (m = 2);
//   obstacles = the axis-aligned boxes [2.5,3.3]x[-0.5,0.5], [2.7,3.5]x[-3.5,-2.5], [3.0,3.8]x[2.5,3.5];
//   collision = some link segment [p_{i-1}, p_i] meets some box (touching the boundary counts);
//   R(c, theta) = -2 ||f(theta) - c||^2 - ||theta||^2 - 3 [collision] - 10 [c outside the valid box],
//   with ||theta||^2 over the wrapped angles (without theta_1 if !penalize_first_joint);
//   distance = ||f(theta) - c||, success = distance <= 0.1 and no collision.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/rollouts/task.h"

namespace moeps {

struct PlanarReacherOptions {
  // Include the first (base) joint in the ||theta||^2 penalty. The paper does (default); the public reference
  // code leaves it out (false).
  bool penalize_first_joint = true;

  // Every combination is valid; kept for the house pattern (options are checked on construction).
  bool IsValid(std::string* why) const;
};

class PlanarReacher : public Task {
 public:
  static constexpr int kLinks = 10;
  static constexpr double kLinkLength = 1.0;
  static constexpr double kSuccessDistance = 0.1;
  static constexpr double kCollisionPenalty = 3.0;
  static constexpr double kOutsidePenalty = 10.0;

  // An axis-aligned box [x0, x1] x [y0, y1].
  struct Box {
    double x0, x1, y0, y1;
  };

  // Throws std::invalid_argument for invalid options.
  explicit PlanarReacher(PlanarReacherOptions options = {});

  std::string name() const override {
    return options_.penalize_first_joint ? "planar-reacher" : "planar-reacher-reference";
  }
  int context_dim() const override { return 2; }
  int parameter_dim() const override { return kLinks; }
  const Eigen::VectorXd& context_lower() const override { return lower_; }
  const Eigen::VectorXd& context_upper() const override { return upper_; }
  double success_distance() const override { return kSuccessDistance; }
  bool deterministic() const override { return true; }  // analytic
  const PlanarReacherOptions& options() const { return options_; }

  // contexts N x 2, theta N x 10, all finite; otherwise std::invalid_argument naming "contexts" or "theta"
  // (and the first bad entry). out is resized to N. Single-threaded, no allocation per row; rows are
  // independent, so callers split large batches over threads themselves.
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out) const override;

  // The 2 x 11 joint positions of one posture: the base (0,0), then the end of each link; the last column is
  // the tip f(theta) used by Evaluate. theta must have 10 finite entries (std::invalid_argument otherwise).
  Eigen::Matrix2Xd JointPositions(const Eigen::Ref<const Eigen::VectorXd>& theta) const;

  // The three obstacles, in the order listed above.
  static const std::vector<Box>& Obstacles();

  // True if the closed segment [a, b] and the closed box share a point (Liang-Barsky clipping): a segment
  // touching the boundary, ending on a corner or lying inside the box intersects it.
  static bool SegmentIntersectsBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Box& box);

  // An angle mapped to [-pi, pi] (exact: std::remainder by 2 pi; angles already in range are unchanged).
  static double WrapAngle(double angle);

 private:
  PlanarReacherOptions options_;
  Eigen::VectorXd lower_, upper_;
};

}  // namespace moeps
