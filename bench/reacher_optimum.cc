// moeps bench reacher-optimum: how precise is the planar reacher's reward optimum itself?
//
// For every context of a grid over the valid box, the task reward R(c, theta) is maximised over theta from
// several random starts (the stand-alone MORE optimizer, 20,000 evaluations each). The distance of the best
// optimum found to the target bounds what any reward-maximising skill library can reach in `moeps eval`'s
// success rate within 0.1: a policy that puts its mean at the reward optimum misses by that distance. With
// --model FILE the trained library's reward at the same contexts (component means, drawn from the gating as in
// moeps eval) is compared with the optimum (the optimality gap). With --model FILE --polish B each of the
// library's postures is also moved to its nearest local reward optimum (the MORE optimizer started at the
// component mean with sigma 0.02, B evaluations): if the polished postures succeed much more often than the
// library's own, the library is not converged; if not, the precision its local optima allow is the limit.
#include <chrono>
#include <cstdio>
#include <sstream>

#include "bench.h"
#include "bench_util.h"
#include "moeps/models/mixture.h"
#include "moeps/objectives/more_optimizer.h"
#include "moeps/rollouts/planar_reacher.h"

namespace moeps::bench {
namespace {

// Maximises the task reward at context c from x0 (MORE optimizer, initial sigma, `budget` evaluations) and
// returns the task's outcome at the point found.
TaskOutcome RewardOptimum(const PlanarReacher& task, const Eigen::MatrixXd& c, const Eigen::VectorXd& x0, double sigma,
                          long budget, std::uint64_t seed) {
  TaskOutcome o;
  auto f = [&](const Eigen::VectorXd& th) {
    task.Evaluate(c, th.transpose(), &o);
    return -o.reward(0);
  };
  MoreOptimizerOptions opt;
  opt.max_evaluations = budget;
  opt.seed = seed;
  const MinimizeResult r = Minimize(f, x0, sigma, opt);
  task.Evaluate(c, r.x.transpose(), &o);
  return o;
}

}  // namespace

int RunReacherOptimum(const std::vector<std::string>& args) {
  std::string json, model_path;
  int grid = 10, starts = 6;
  long budget = 20000, polish = 0;
  PlanarReacherOptions task_options;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--first-joint-free") {  // the public reference code's reward: no penalty on the first joint
      task_options.penalize_first_joint = false;
      continue;
    }
    if (i + 1 >= args.size()) ThrowInvalid(a, "(missing)", "needs a value");
    const std::string& v = args[++i];
    if (a == "--json") {
      json = v;
    } else if (a == "--polish") {
      polish = std::atol(v.c_str());
      if (polish < 100) ThrowInvalid("--polish", v, "must be >= 100");
    } else if (a == "--model") {
      model_path = v;
    } else if (a == "--grid") {
      grid = std::atoi(v.c_str());
      if (grid < 2 || grid > 100) ThrowInvalid("--grid", v, "must be in [2, 100]");
    } else if (a == "--starts") {
      starts = std::atoi(v.c_str());
      if (starts < 1 || starts > 1000) ThrowInvalid("--starts", v, "must be in [1, 1000]");
    } else if (a == "--budget") {
      budget = std::atol(v.c_str());
      if (budget < 100) ThrowInvalid("--budget", v, "must be >= 100");
    } else {
      ThrowInvalid("option", a, "unknown; known: --json --model --polish --grid --starts --budget --first-joint-free");
    }
  }
  const PlanarReacher task(task_options);
  const Eigen::VectorXd& lo = task.context_lower();
  const Eigen::VectorXd& hi = task.context_upper();
  Mixture model;
  const bool with_model = !model_path.empty();
  if (with_model) model = Mixture::Load(model_path);
  std::printf("bench reacher-optimum: %d x %d contexts, %d starts x %ld evaluations each (MORE optimizer), reward %s\n",
              grid, grid, starts, budget,
              task_options.penalize_first_joint ? "as the paper (all joints in |theta|^2)"
                                                : "as the public reference code (first joint free)");
  const auto t0 = std::chrono::steady_clock::now();
  int within01 = 0, within025 = 0, collided = 0, n = 0;
  double dist_sum = 0, reward_sum = 0, gap_sum = 0, model_reward_sum = 0;
  long draws_total = 0, model_within01 = 0, polished_within01 = 0;
  double polished_reward_sum = 0, polished_dist_sum = 0, model_dist_sum = 0;
  // The best posture known per context: the starts' best or, when it is better, a polished library posture
  // (the starts are local searches too, so they can miss the global optimum that a library posture sits near).
  int known_within01 = 0, known_from_library = 0;
  double known_reward_sum = 0;
  Json js;
  js["penalize_first_joint"] = task_options.penalize_first_joint;
  js["grid"] = grid;
  js["starts"] = starts;
  js["budget"] = budget;
  js["contexts"] = Json::array();
  for (int j = 0; j < grid; ++j)
    for (int i = 0; i < grid; ++i) {
      Eigen::MatrixXd c(1, 2);
      c << lo(0) + (hi(0) - lo(0)) * i / (grid - 1), lo(1) + (hi(1) - lo(1)) * j / (grid - 1);
      double best = -1e300, best_d = 0;
      int best_col = 0;
      for (int s = 0; s < starts; ++s) {
        Rng rng(1000 * (j * grid + i) + s);
        Eigen::VectorXd x0(10);
        for (int k = 0; k < 10; ++k) x0(k) = 0.7 * rng.Normal();
        const TaskOutcome o = RewardOptimum(task, c, x0, 0.5, budget, 77 + s);
        if (o.reward(0) > best) {
          best = o.reward(0);
          best_d = o.distance(0);
          best_col = o.collision(0);
        }
      }
      ++n;
      within01 += best_d <= 0.1 && !best_col;
      within025 += best_d <= 0.25 && !best_col;
      collided += best_col;
      dist_sum += best_d;
      reward_sum += best;
      double model_reward = 0;
      if (with_model) {
        Eigen::MatrixXd cs = c.replicate(100, 1);
        Rng rng(5);
        const Eigen::MatrixXd th = model.Act(cs, rng, true);
        TaskOutcome o;
        task.Evaluate(cs, th, &o);
        model_reward = o.reward.mean();
        model_reward_sum += model_reward;
        gap_sum += best - model_reward;
        const int polish_draws = polish > 0 ? 10 : 0;  // the first 10 draws of the 100
        double known = best;
        bool known_ok = best_d <= 0.1 && !best_col, from_library = false;
        for (int k = 0; k < polish_draws; ++k) {
          ++draws_total;
          model_within01 += o.distance(k) <= 0.1 && !o.collision(k);
          model_dist_sum += o.distance(k);
          const TaskOutcome po = RewardOptimum(task, c, th.row(k).transpose(), 0.02, polish, 991 + k);
          polished_within01 += po.distance(0) <= 0.1 && !po.collision(0);
          polished_dist_sum += po.distance(0);
          polished_reward_sum += po.reward(0);
          if (po.reward(0) > known) {
            known = po.reward(0);
            known_ok = po.distance(0) <= 0.1 && !po.collision(0);
            from_library = true;
          }
        }
        if (polish_draws > 0) {
          known_within01 += known_ok;
          known_from_library += from_library;
          known_reward_sum += known;
        }
      }
      Json point;
      point["c"] = {c(0, 0), c(0, 1)};
      point["reward"] = best;
      point["distance"] = best_d;
      point["collision"] = best_col;
      if (with_model) point["model_reward"] = model_reward;
      js["contexts"].push_back(std::move(point));
    }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("reward optimum over %d contexts: mean reward %.4f, mean distance to the target %.4f\n", n,
              reward_sum / n, dist_sum / n);
  std::printf("  optimum within 0.1 of the target (no collision):  %.3f of the contexts\n",
              static_cast<double>(within01) / n);
  std::printf("  optimum within 0.25 of the target (no collision): %.3f of the contexts\n",
              static_cast<double>(within025) / n);
  std::printf("  optimum in collision:                               %.3f\n", static_cast<double>(collided) / n);
  if (with_model)
    std::printf("model %s: mean reward %.4f at the same contexts, optimality gap %.4f\n", model_path.c_str(),
                model_reward_sum / n, gap_sum / n);
  if (draws_total > 0)
    std::printf(
        "  %ld postures of the library (10 draws per context): within 0.1 %.3f, mean distance %.4f; polished to "
        "their local optimum (%ld evaluations): within 0.1 %.3f, mean distance %.4f, mean reward %.4f\n",
        draws_total, static_cast<double>(model_within01) / draws_total, model_dist_sum / draws_total, polish,
        static_cast<double>(polished_within01) / draws_total, polished_dist_sum / draws_total,
        polished_reward_sum / draws_total);
  if (draws_total > 0)
    std::printf(
        "  best posture known per context (the starts' best or a better polished library posture): mean reward "
        "%.4f, within 0.1 (no collision) at %.3f of the contexts; a library posture was better at %.3f\n",
        known_reward_sum / n, static_cast<double>(known_within01) / n, static_cast<double>(known_from_library) / n);
  std::printf("(%.1f s)\n", secs);
  js["fraction_within_01"] = static_cast<double>(within01) / n;
  js["fraction_within_025"] = static_cast<double>(within025) / n;
  js["mean_distance"] = dist_sum / n;
  js["mean_reward"] = reward_sum / n;
  if (with_model) {
    js["model_mean_reward"] = model_reward_sum / n;
    js["optimality_gap"] = gap_sum / n;
  }
  if (draws_total > 0) {
    js["polished_fraction_within_01"] = static_cast<double>(polished_within01) / draws_total;
    js["polished_mean_reward"] = polished_reward_sum / draws_total;
    js["best_known_mean_reward"] = known_reward_sum / n;
    js["best_known_fraction_within_01"] = static_cast<double>(known_within01) / n;
    js["best_known_from_library"] = static_cast<double>(known_from_library) / n;
  }
  if (!json.empty()) WriteJsonAtomically(json, js);
  return 0;
}

}  // namespace moeps::bench
