#include "moeps/rollouts/skill_eval.h"

#include "moeps/common/json.h"

#include <algorithm>
#include <cstdio>
#include <utility>
#include <vector>
#include <limits>
#include <set>
#include <sstream>

#include "moeps/rollouts/rollout_engine.h"
#include "moeps/common/check.h"

namespace moeps {

bool SkillEvalOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& field, double v, const std::string& rule) {
    if (why) *why = FieldMessage(field, v, rule);
    return false;
  };
  if (grid < 1 || grid > 10000) return fail("grid", grid, "must be in [1, 10000]");
  if (draws < 1) return fail("draws", draws, "must be >= 1");
  if (entropy_draws < 1) return fail("entropy_draws", entropy_draws, "must be >= 1");
  if (!(loose_distance > 0)) return fail("loose_distance", loose_distance, "must be > 0");
  if (threads < 1 || threads > 256) return fail("threads", threads, "must be in [1, 256]");
  return true;
}

void RequireModelFitsTask(const Mixture& model, const Task& task) {
  MOEPS_REQUIRE(model.size() >= 1, "model.size()", model.size(), "the model has no components");
  MOEPS_REQUIRE(model.context_dim() == task.context_dim(), "model.context_dim()", model.context_dim(),
                "must equal the task's context dimension " + std::to_string(task.context_dim()));
  MOEPS_REQUIRE(model.parameter_dim() == task.parameter_dim(), "model.parameter_dim()", model.parameter_dim(),
                "must equal the task's parameter dimension " + std::to_string(task.parameter_dim()));
}

bool IsSuccessfulDraw(const TaskOutcome& out, Eigen::Index row, double distance) {
  return !out.collision(row) && out.distance(row) <= distance;
}

bool IsValidContext(const TaskOutcome& out, Eigen::Index row) {
  return out.context_valid.size() == 0 || out.context_valid(row) != 0;
}

Eigen::MatrixXd SkillEvalContexts(const Task& task, const SkillEvalOptions& options, Eigen::VectorXd* xs_out,
                                  Eigen::VectorXd* ys_out) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("eval." + why);
  const int m = task.context_dim();
  MOEPS_REQUIRE(m >= 1, "task.context_dim()", m, "must be >= 1");
  const int g = options.grid;
  const Eigen::VectorXd& lo = task.context_lower();
  const Eigen::VectorXd& hi = task.context_upper();
  Eigen::VectorXd xs(g);
  for (int i = 0; i < g; ++i) xs(i) = g == 1 ? 0.5 * (lo(0) + hi(0)) : lo(0) + (hi(0) - lo(0)) * i / (g - 1);
  const int gy = m == 2 ? g : 1;
  Eigen::VectorXd ys(gy);
  for (int j = 0; j < gy; ++j)
    ys(j) = m == 1 || g == 1 ? (m == 2 ? 0.5 * (lo(1) + hi(1)) : 0.0) : lo(1) + (hi(1) - lo(1)) * j / (g - 1);
  const int n_ctx = m > 2 ? g * g : g * gy;
  Eigen::MatrixXd grid(n_ctx, m);
  if (m > 2) {
    // More than two context dimensions: g^2 contexts drawn uniformly from the box (a stream of its own, fixed
    // by the seed) instead of a grid; the per-context maps hold them in draw order (g x g).
    ys.resize(g);
    for (int j = 0; j < g; ++j) ys(j) = j;
    for (int i = 0; i < g; ++i) xs(i) = i;
    Rng crng(options.seed ^ 0xc0ffeeULL);
    for (int r = 0; r < n_ctx; ++r)
      for (int k = 0; k < m; ++k) grid(r, k) = lo(k) + (hi(k) - lo(k)) * crng.Uniform();
  } else {
    for (int j = 0; j < gy; ++j)
      for (int i = 0; i < g; ++i) {
        grid(j * g + i, 0) = xs(i);
        if (m == 2) grid(j * g + i, 1) = ys(j);
      }
  }
  if (xs_out) *xs_out = xs;
  if (ys_out) *ys_out = ys;
  return grid;
}

SkillEvalReport EvaluateSkillLibrary(const Mixture& model, const Task& task, const SkillEvalOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("eval." + why);
  RequireModelFitsTask(model, task);
  const int m = task.context_dim();
  const int g = options.grid;
  SkillEvalReport rep;
  const Eigen::MatrixXd grid = SkillEvalContexts(task, options, &rep.xs, &rep.ys);
  const int gy = m == 2 ? g : 1;
  const int n_ctx = static_cast<int>(grid.rows());
  const int rows_g = m > 2 ? g : gy;
  const int draws = options.draws;
  Eigen::MatrixXd contexts(n_ctx * draws, m);
  for (int k = 0; k < draws; ++k) contexts.middleRows(k * n_ctx, n_ctx) = grid;
  Rng rng(options.seed);
  std::vector<int> comp;
  const Eigen::MatrixXd theta = model.Act(contexts, rng, /*use_mean=*/true, &comp);
  // The rows to evaluate: every draw, or for a deterministic task the first draw of each (context, component).
  std::vector<Eigen::Index> source(static_cast<std::size_t>(n_ctx) * draws);  // row -> evaluated row
  std::vector<Eigen::Index> unique_rows;
  if (options.reuse_repeats && task.deterministic()) {
    std::vector<std::vector<std::pair<int, Eigen::Index>>> seen(n_ctx);  // per context: (component, evaluated row)
    for (Eigen::Index r = 0; r < contexts.rows(); ++r) {
      auto& s = seen[r % n_ctx];
      auto it = std::find_if(s.begin(), s.end(), [&](const auto& e) { return e.first == comp[r]; });
      if (it == s.end()) {
        s.emplace_back(comp[r], static_cast<Eigen::Index>(unique_rows.size()));
        source[r] = static_cast<Eigen::Index>(unique_rows.size());
        unique_rows.push_back(r);
      } else {
        source[r] = it->second;
      }
    }
  } else {
    for (Eigen::Index r = 0; r < contexts.rows(); ++r) source[r] = r;
  }
  const bool reused = !unique_rows.empty();
  Eigen::MatrixXd eval_c, eval_t;
  if (reused) {
    eval_c.resize(static_cast<Eigen::Index>(unique_rows.size()), m);
    eval_t.resize(eval_c.rows(), theta.cols());
    for (Eigen::Index k = 0; k < eval_c.rows(); ++k) {
      eval_c.row(k) = contexts.row(unique_rows[k]);
      eval_t.row(k) = theta.row(unique_rows[k]);
    }
  }
  const Eigen::MatrixXd& ec = reused ? eval_c : contexts;
  const Eigen::MatrixXd& et = reused ? eval_t : theta;
  TaskOutcome evaluated;
  if (options.threads > 1) {
    RolloutEngine engine(task, options.threads);
    engine.Evaluate(ec, et, &evaluated);
  } else {
    task.Evaluate(ec, et, &evaluated);
  }
  rep.episodes = static_cast<long>(ec.rows());
  TaskOutcome out;
  if (reused) {
    // Copy the evaluated rows to every draw they stand for; a field the task left empty stays empty.
    auto spread = [&](const auto& from, auto* to) {
      if (from.size() != ec.rows()) {
        to->resize(0);
        return;
      }
      to->resize(contexts.rows());
      for (Eigen::Index r = 0; r < contexts.rows(); ++r) (*to)(r) = from(source[r]);
    };
    spread(evaluated.reward, &out.reward);
    spread(evaluated.distance, &out.distance);
    spread(evaluated.collision, &out.collision);
    spread(evaluated.context_valid, &out.context_valid);
    spread(evaluated.simulated, &out.simulated);
    spread(evaluated.unstable, &out.unstable);
    spread(evaluated.success, &out.success);
  } else {
    out = std::move(evaluated);
  }
  rep.success_grid.setZero(rows_g, g);
  rep.components_grid.setZero(rows_g, g);
  double succ = 0, succ025 = 0, coll = 0, punished = 0, unstable = 0;
  const bool has_simulated = out.simulated.size() == out.reward.size();
  const bool has_unstable = out.unstable.size() == out.reward.size();
  std::vector<std::set<int>> used(n_ctx);
  Eigen::VectorXd ctx_success = Eigen::VectorXd::Zero(n_ctx);
  // Grid contexts outside the task's valid region (e.g. the corners of a disk's bounding square) are left out.
  std::vector<char> valid(n_ctx, 1);
  for (int r = 0; r < n_ctx; ++r) valid[r] = IsValidContext(out, r);
  const Eigen::VectorXi success = task.Success(out);
  double reward_sum = 0, distance_sum = 0;
  int n_valid = 0;
  for (int c = 0; c < n_ctx; ++c) n_valid += valid[c];
  MOEPS_REQUIRE(n_valid > 0, "eval grid", g, "no grid context lies in the task's valid region");
  for (int r = 0; r < n_ctx * draws; ++r) {
    const int c = r % n_ctx;
    if (!valid[c]) continue;
    reward_sum += out.reward(r);
    distance_sum += out.distance(r);
    const bool ok = !out.collision(r);
    const bool s = success(r) != 0;
    succ += s;
    succ025 += IsSuccessfulDraw(out, r, options.loose_distance);
    coll += !ok;
    punished += has_simulated && out.simulated(r) == 0;
    unstable += has_unstable && out.unstable(r) != 0;
    ctx_success(c) += s;
    used[c].insert(comp[r]);
  }
  const double total = static_cast<double>(n_valid) * draws;
  rep.mean_reward = reward_sum / total;
  rep.mean_distance = distance_sum / total;
  rep.success_rate = succ / total;
  rep.success_rate_025 = succ025 / total;
  rep.collision_rate = coll / total;
  rep.punished_rate = punished / total;
  rep.unstable_rate = unstable / total;
  int covered = 0;
  double cpc = 0;
  for (int c = 0; c < n_ctx; ++c) {
    if (!valid[c]) {
      rep.success_grid(c / g, c % g) = std::numeric_limits<double>::quiet_NaN();  // drawn empty
      continue;
    }
    const double rate = ctx_success(c) / draws;
    covered += rate >= 0.5;
    cpc += static_cast<double>(used[c].size());
    rep.success_grid(c / g, c % g) = rate;
    rep.components_grid(c / g, c % g) = static_cast<double>(used[c].size());
  }
  rep.covered_fraction = static_cast<double>(covered) / n_valid;
  rep.components_per_context = cpc / n_valid;
  Rng erng(options.seed ^ 0x5eedULL);
  Eigen::MatrixXd valid_grid(n_valid, m);
  for (int c = 0, k = 0; c < n_ctx; ++c)
    if (valid[c]) valid_grid.row(k++) = grid.row(c);
  rep.mixture_entropy = model.ExpectedMixtureEntropy(valid_grid, options.entropy_draws, erng);
  rep.contexts = n_valid;
  rep.draws = draws;
  rep.components = model.size();
  return rep;
}

std::string SkillEvalReport::Json() const {
  moeps::Json j;
  j["mean_reward"] = mean_reward;
  j["success_rate"] = success_rate;
  j["success_rate_025"] = success_rate_025;
  j["covered_fraction"] = covered_fraction;
  j["components_per_context"] = components_per_context;
  j["mixture_entropy"] = mixture_entropy;
  j["collision_rate"] = collision_rate;
  j["punished_rate"] = punished_rate;
  j["unstable_rate"] = unstable_rate;
  j["mean_distance"] = mean_distance;
  j["contexts"] = contexts;
  j["draws"] = draws;
  j["components"] = components;
  j["episodes"] = episodes;
  std::string text = JsonText(j, -1);
  text.pop_back();  // one line without the newline: callers embed it (summary.json) or add their own
  return text;
}

std::string SkillEvalReport::Table() const {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "mean_reward             %10.4f\n"
                "success_rate            %10.4f\n"
                "success_rate_025        %10.4f\n"
                "covered_fraction        %10.4f\n"
                "components_per_context  %10.4f\n"
                "mixture_entropy         %10.4f\n"
                "collision_rate          %10.4f\n"
                "punished_rate           %10.4f\n"
                "unstable_rate           %10.4f\n"
                "mean_distance           %10.4f\n"
                "components              %10d\n"
                "contexts x draws        %6d x %d\n"
                "episodes evaluated      %10ld\n",
                mean_reward, success_rate, success_rate_025, covered_fraction, components_per_context, mixture_entropy,
                collision_rate, punished_rate, unstable_rate, mean_distance, components, contexts, draws, episodes);
  return buf;
}

}  // namespace moeps
