// The beer-pong task's parts that need no simulator (rollouts/beerpong.h): options, the trajectory, the checks
// before simulation, the success flag.
#include "moeps/rollouts/beerpong.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/models/linalg.h"
#include "moeps/models/random.h"

namespace moeps {

namespace {

constexpr double kDt = 0.005;                          // the model's timestep (checked against it at load)
constexpr double kBasisWidth = 0.01;                   // variance of the phase Gaussians
constexpr double kReferenceRate = 3.5;                 // the reference's velocity divisor (see the header)
const double kCentres[4] = {-0.01, 0.33, 0.67, 1.01};  // linspace(-0.01, 1.01, 4)

}  // namespace

bool BeerpongOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  auto positive = [&](const char* field, double v) {
    if (!(std::isfinite(v) && v > 0)) os << field << " = " << v << ": must be finite and > 0";
  };
  if (name.empty()) os << "name = '': must not be empty";
  positive("duration_lower", duration_lower);
  positive("duration_upper", duration_upper);
  if (os.str().empty() && !(duration_upper > duration_lower))
    os << "duration_upper = " << duration_upper << ": must exceed duration_lower = " << duration_lower;
  if (os.str().empty() && duration_upper > 60.0)
    os << "duration_upper = " << duration_upper << ": must be <= 60 s (the trajectory is stored per step)";
  positive("weight_scale", weight_scale);
  if (os.str().empty() && !(flight_steps >= 1 && flight_steps <= 100000))
    os << "flight_steps = " << flight_steps << ": must be in [1, 100000]";
  if (os.str().empty() && !(std::isfinite(invalid_punishment) && invalid_punishment >= 0))
    os << "invalid_punishment = " << invalid_punishment << ": must be finite and >= 0";
  if (os.str().empty() && !(std::isfinite(duration_slope) && duration_slope >= 0))
    os << "duration_slope = " << duration_slope << ": must be finite and >= 0";
  if (os.str().empty() && !(std::isfinite(table_contact_punishment) && table_contact_punishment >= 0))
    os << "table_contact_punishment = " << table_contact_punishment << ": must be finite and >= 0";
  if (os.str().empty()) positive("max_velocity", max_velocity);
  if (why) *why = os.str();
  return os.str().empty();
}

const Eigen::Matrix<double, 7, 1>& Beerpong::StartPosture() {
  static const Eigen::Matrix<double, 7, 1> q =
      (Eigen::Matrix<double, 7, 1>() << 0, 1.35, 0, 1.18, 0, -0.786, -1.59).finished();
  return q;
}
const Eigen::Matrix<double, 7, 1>& Beerpong::Kp() {
  static const Eigen::Matrix<double, 7, 1> k =
      (Eigen::Matrix<double, 7, 1>() << 200, 300, 100, 100, 10, 10, 2.5).finished();
  return k;
}
const Eigen::Matrix<double, 7, 1>& Beerpong::Kd() {
  static const Eigen::Matrix<double, 7, 1> k =
      (Eigen::Matrix<double, 7, 1>() << 3.5, 7.5, 2.5, 1.25, 0.15, 0.15, 0.025).finished();
  return k;
}

int Beerpong::TrajectoryLength(double duration) {
  MOEPS_REQUIRE(std::isfinite(duration) && duration > 0 && duration <= 60.0, "duration", duration,
                "must be in (0, 60] s");
  return static_cast<int>(duration / kDt + 3.5);  // the reference's int(): truncation, duration > 0
}

void Beerpong::DesiredTrajectory(const Eigen::Ref<const Eigen::VectorXd>& theta, Eigen::MatrixXd* q,
                                 Eigen::MatrixXd* qd) const {
  MOEPS_REQUIRE(theta.size() == parameter_dim(), "theta.size()", theta.size(),
                "must be " + std::to_string(parameter_dim()));
  RequireFinite("theta", theta);
  const double L = theta[2 * kJoints];
  MOEPS_REQUIRE(
      L >= options_.duration_lower && L <= options_.duration_upper, "theta[14] (duration)", L,
      "must be in [" + FormatDouble(options_.duration_lower) + ", " + FormatDouble(options_.duration_upper) + "] s");
  const int n = TrajectoryLength(L);
  q->resize(n, kJoints);
  qd->resize(n, kJoints);
  const double rate = options_.corrected_velocity ? L : kReferenceRate;
  const double step = 1.0 / (n - 1);  // numpy's linspace(0, 1, n): k * step, the last point exactly 1
  const Eigen::Map<const Eigen::Matrix<double, 7, 1>> a(theta.data());
  const Eigen::Map<const Eigen::Matrix<double, 7, 1>> b(theta.data() + kJoints);
  const Eigen::Matrix<double, 7, 1>& q0 = StartPosture();
  for (int k = 0; k < n; ++k) {
    const double z = k == n - 1 ? 1.0 : k * step;
    double g[4], dg[4], sum = 0.0, dsum = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double u = z - kCentres[i];
      g[i] = std::exp(-u * u / (2.0 * kBasisWidth));
      dg[i] = -u / kBasisWidth * g[i];
      sum += g[i];
      dsum += dg[i];
    }
    // Only the basis functions at 0.67 (row A) and 1.01 (row B) carry weights.
    const double b2 = g[2] / sum, b3 = g[3] / sum;
    const double d2 = (dg[2] * sum - g[2] * dsum) / (sum * sum), d3 = (dg[3] * sum - g[3] * dsum) / (sum * sum);
    const double s = options_.weight_scale;
    for (int j = 0; j < kJoints; ++j) {
      (*q)(k, j) = q0[j] + s * (b2 * a[j] + b3 * b[j]);
      (*qd)(k, j) = s * (d2 * a[j] + d3 * b[j]) / rate;
    }
  }
}

bool Beerpong::PassesPreChecks(const Eigen::Ref<const Eigen::VectorXd>& context,
                               const Eigen::Ref<const Eigen::VectorXd>& theta, double* punishment, std::string* reason,
                               Eigen::MatrixXd* q_out, Eigen::MatrixXd* qd_out) const {
  MOEPS_REQUIRE(context.size() == 2 && theta.size() == parameter_dim(), "context/theta size",
                std::to_string(context.size()) + "/" + std::to_string(theta.size()),
                "must be 2/" + std::to_string(parameter_dim()));
  const double L = theta[2 * kJoints];
  const BeerpongOptions& o = options_;
  auto fail = [&](const char* r, double value) {
    if (reason) *reason = r;
    if (punishment) *punishment = value;
    return false;
  };
  if (L < o.duration_lower)
    return fail("duration", -o.invalid_punishment - o.duration_slope * (L - o.duration_lower) * (L - o.duration_lower));
  if (L > o.duration_upper)
    return fail("duration", -o.invalid_punishment - o.duration_slope * (L - o.duration_upper) * (L - o.duration_upper));
  double d2 = 0.0;
  for (int i = 0; i < 2; ++i) {
    const double v =
        context[i] < lower_[i] ? lower_[i] - context[i] : (context[i] > upper_[i] ? context[i] - upper_[i] : 0.0);
    d2 += v * v;
  }
  if (d2 > 0.0) return fail("context", -o.invalid_punishment - d2);
  Eigen::MatrixXd q_local, qd_local;
  Eigen::MatrixXd& q = q_out ? *q_out : q_local;
  DesiredTrajectory(theta, &q, qd_out ? qd_out : &qd_local);
  for (int k = 0; k < q.rows(); ++k)
    for (int j = 0; j < kJoints; ++j)
      if (q(k, j) >= joint_upper_[j] || q(k, j) <= joint_lower_[j]) return fail("joint-limits", -o.invalid_punishment);
  if (reason) reason->clear();
  if (punishment) *punishment = 0.0;
  return true;
}

std::string Beerpong::BallPathName(const std::string& bounces) {
  if (bounces.empty()) return "direct";
  std::string name;
  for (char b : bounces) {
    if (!name.empty()) name += '-';
    name += b == 'T' ? "table" : b == 'W' ? "wall" : "?";
  }
  return name;
}

Eigen::VectorXi Beerpong::Success(const TaskOutcome& outcome) const {
  MOEPS_REQUIRE(outcome.success.size() == outcome.reward.size(), "outcome.success size", outcome.success.size(),
                "must equal the reward's " + std::to_string(outcome.reward.size()) + " (a beer-pong outcome)");
  return outcome.success;
}

std::unique_ptr<Task> MakeBeerpong(const BeerpongOptions& options) {
  return std::unique_ptr<Task>(new Beerpong(options));
}

Eigen::MatrixXd BallPathContexts(const Beerpong& task) {
  const Eigen::VectorXd& lo = task.context_lower();
  const Eigen::VectorXd& hi = task.context_upper();
  Eigen::MatrixXd c(12, 2);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 4; ++i) {
      c(j * 4 + i, 0) = lo(0) + (hi(0) - lo(0)) * (i + 0.5) / 4.0;
      c(j * 4 + i, 1) = lo(1) + (hi(1) - lo(1)) * (j + 0.5) / 3.0;
    }
  return c;
}

std::vector<BallPathsAtContext> BeerpongBallPaths(const Mixture& model, const Beerpong& task,
                                                  const Eigen::Ref<const Eigen::MatrixXd>& contexts, int draws,
                                                  std::uint64_t seed) {
  MOEPS_REQUIRE(model.context_dim() == 2 && model.parameter_dim() == task.parameter_dim(), "model dimensions",
                std::to_string(model.context_dim()) + " x " + std::to_string(model.parameter_dim()),
                "must be 2 x " + std::to_string(task.parameter_dim()) + " for beer pong");
  MOEPS_REQUIRE(model.size() >= 1, "model.size()", model.size(), "the model has no components");
  MOEPS_REQUIRE(contexts.cols() == 2 && contexts.allFinite(), "contexts", contexts.cols(),
                "must have 2 finite columns");
  MOEPS_REQUIRE(draws >= 1, "draws", draws, "must be >= 1");
  std::vector<BallPathsAtContext> out;
  Rng rng(seed);
  for (Eigen::Index r = 0; r < contexts.rows(); ++r) {
    BallPathsAtContext a;
    a.context = contexts.row(r).transpose();
    a.draws = draws;
    Eigen::MatrixXd c(draws, 2);
    c.rowwise() = contexts.row(r);
    std::vector<int> comp;
    const Eigen::MatrixXd theta = model.Act(c, rng, /*use_mean=*/true, &comp);
    std::map<int, std::pair<int, int>> picked;  // component -> (draws, first row)
    for (int i = 0; i < draws; ++i) {
      auto it = picked.try_emplace(comp[i], 0, i).first;
      ++it->second.first;
    }
    a.components = static_cast<int>(picked.size());
    std::map<std::string, int> paths;
    for (const auto& [o, use] : picked) {
      const int n = use.first;
      const Beerpong::Trace tr = task.Replay(a.context, theta.row(use.second).transpose());
      if (!tr.success) continue;
      a.successes += n;
      paths[Beerpong::BallPathName(tr.bounces)] += n;
    }
    a.paths.assign(paths.begin(), paths.end());
    std::stable_sort(a.paths.begin(), a.paths.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace moeps
