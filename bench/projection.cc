// moeps bench projection: the KL trust-region projection of objectives/kl_projection.h at the sizes of the
// Di-SkilL tasks (d = 23 table tennis 5-D, 30 the 5-link reacher's ProDMP, 50 a larger one; full and diagonal
// covariances; eps_Sigma 0.005 and 0.001 of the presets), one forward projection and one backward pass per call.
//
// Backends, timed alternately in one loop (medians of the repeats): the exact Newton solver from the large-eta
// expansion (the library's default), NLopt L-BFGS from the same start, and NLopt L-BFGS from eta = 1 on every
// call (what the reference implementation does). Each must land on the bound (|KL / eps - 1| <= 1e-8, else the
// bench exits 1). "set-up" is the whitening and eigendecomposition every backend pays before its first dual
// evaluation, timed alone; per Di-SkilL seed the layer runs ~4.5 M times (100 epochs x 10 experts x 4,500
// iterations), which the last column converts the forward + backward time into.
#include <Eigen/Core>
#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "moeps/bench/bench.h"
#include "moeps/bench/bench_util.h"
#include "moeps/common/json.h"
#include "moeps/models/random.h"
#include "moeps/objectives/kl_projection.h"
#include "moeps/solvers/solver.h"

namespace moeps::bench {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kCallsPerSeed = 4.5e6;

Eigen::MatrixXd Spd(int d, double lo, double hi, Rng& rng) {
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(rng.StandardNormal(d, d)).householderQ();
  Eigen::VectorXd ev(d);
  for (int i = 0; i < d; ++i) ev(i) = std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * rng.Uniform());
  const Eigen::MatrixXd s = q * ev.asDiagonal() * q.transpose();
  return 0.5 * (s + s.transpose());
}

struct Variant {
  std::string name;
  SolverBackend backend;
  double start_eta;  // 0: cold-start expansion
};

double TimeOnce(const std::function<void()>& f, int calls) {
  const auto t0 = Clock::now();
  for (int j = 0; j < calls; ++j) f();
  return std::chrono::duration<double>(Clock::now() - t0).count() / calls;
}

}  // namespace

int RunProjection(const std::vector<std::string>& args) {
  const util::BenchArgs a = util::ParseBenchArgs(args, "projection", 15);
  std::vector<Variant> variants = {{"exact", SolverBackend::kExactNewton, 0.0}};
  if (IsBackendAvailable(SolverBackend::kNlopt)) {
    variants.push_back({"nlopt", SolverBackend::kNlopt, 0.0});
    variants.push_back({"nlopt from 1", SolverBackend::kNlopt, 1.0});
  }
  struct Size {
    int d;
    bool diagonal;
    double eps;
  };
  const std::vector<Size> sizes = {{23, false, 0.005}, {30, false, 0.001}, {30, true, 0.001}, {50, false, 0.005}};
  std::printf(
      "bench projection: one KL covariance projection (forward) + its backward pass; medians of %d, variants "
      "timed alternately; evaluations = dual evaluations per solve (polishing included)\n",
      a.repeats);
  std::printf("%-22s %-13s %10s %10s %10s %6s %10s %8s %12s\n", "size", "solver", "set-up[us]", "fwd[us]", "bwd[us]",
              "evals", "|KL/eps-1|", "fwd/exact", "s per seed");
  Json rows = Json::array();
  bool all_ok = true;
  Rng rng(20261220);
  for (const Size& s : sizes) {
    const Eigen::MatrixXd old = Spd(s.d, 0.05, 2.0, rng);
    // A proposal a few trust regions away: one Adam step's worth of change in a covariance parameter.
    const Eigen::MatrixXd sigma = old + 0.15 * Spd(s.d, 0.01, 1.0, rng);
    const Eigen::MatrixXd w = [&] {
      const Eigen::MatrixXd r = rng.StandardNormal(s.d, s.d);
      return Eigen::MatrixXd(0.5 * (r + r.transpose()));
    }();
    const std::string name =
        std::string(s.diagonal ? "diag" : "full") + " d=" + std::to_string(s.d) + " eps=" + util::Format("%g", s.eps);
    std::vector<KlProjection> projections;
    for (const Variant& v : variants) {
      KlProjectionOptions o;
      o.epsilon_cov = s.eps;
      o.solver.backend = v.backend;
      o.start_eta = v.start_eta;
      projections.emplace_back(o);
    }
    auto run = [&](std::size_t i) {
      return s.diagonal ? projections[i].ProjectVariances(sigma.diagonal(), old.diagonal())
                        : projections[i].ProjectCovariance(sigma, old);
    };
    std::vector<CovarianceProjection> first;
    for (std::size_t i = 0; i < variants.size(); ++i) first.push_back(run(i));
    // The set-up alone: a proposal inside the bound returns right after the whitening (no dual).
    KlProjectionOptions inside;
    inside.epsilon_cov = 1e6;
    KlProjection setup_only(inside);
    const std::function<void()> setup = [&] {
      if (s.diagonal) setup_only.ProjectVariances(sigma.diagonal(), old.diagonal());
      else setup_only.ProjectCovariance(sigma, old);
    };
    std::vector<std::function<void()>> fwd, bwd;
    for (std::size_t i = 0; i < variants.size(); ++i) {
      fwd.push_back([&, i] { run(i); });
      bwd.push_back([&, i] { projections[i].CovarianceBackward(first[i], w); });
    }
    const int calls_setup = util::CallsFor(setup, 2e-3);
    std::vector<int> calls_f, calls_b;
    for (std::size_t i = 0; i < variants.size(); ++i) {
      calls_f.push_back(util::CallsFor(fwd[i], 2e-3));
      calls_b.push_back(util::CallsFor(bwd[i], 2e-3));
    }
    std::vector<double> t_setup;
    std::vector<std::vector<double>> t_f(variants.size()), t_b(variants.size());
    for (int r = 0; r < a.repeats; ++r) {
      t_setup.push_back(TimeOnce(setup, calls_setup));
      for (std::size_t i = 0; i < variants.size(); ++i) {
        t_f[i].push_back(TimeOnce(fwd[i], calls_f[i]));
        t_b[i].push_back(TimeOnce(bwd[i], calls_b[i]));
      }
    }
    const double setup_median = util::Median(t_setup);
    const double exact_fwd = util::Median(t_f[0]);
    for (std::size_t i = 0; i < variants.size(); ++i) {
      const CovarianceProjection& p = first[i];
      const double kl_error = p.active && !p.fallback ? std::abs(p.kl_after / s.eps - 1.0) : 1.0;
      const bool ok = kl_error <= 1e-8;
      all_ok = all_ok && ok;
      const double mf = util::Median(t_f[i]), mb = util::Median(t_b[i]);
      const int evals = p.summary.evaluations + p.summary.polish_evaluations;
      std::printf("%-22s %-13s %10.1f %10.1f %10.1f %6d %10.1e %8.2f %12.1f%s\n", name.c_str(),
                  variants[i].name.c_str(), setup_median * 1e6, mf * 1e6, mb * 1e6, evals, kl_error, mf / exact_fwd,
                  (mf + mb) * kCallsPerSeed, ok ? "" : " OFF THE BOUND");
      rows.push_back({{"size", name},
                      {"dimension", s.d},
                      {"diagonal", s.diagonal},
                      {"epsilon_cov", s.eps},
                      {"solver", variants[i].name},
                      {"setup_median_seconds", setup_median},
                      {"forward_median_seconds", mf},
                      {"backward_median_seconds", mb},
                      {"dual_evaluations", evals},
                      {"eta", p.eta},
                      {"kl_relative_error", kl_error},
                      {"forward_ratio_to_exact", mf / exact_fwd},
                      {"seconds_per_diskill_seed", (mf + mb) * kCallsPerSeed},
                      {"repeats", a.repeats}});
    }
  }
  std::printf("s per seed = (forward + backward) x %.1e calls, the projection layer's share of one Di-SkilL seed\n",
              kCallsPerSeed);
  if (!a.json.empty()) {
    WriteJsonAtomically(a.json, rows);
    std::printf("wrote %s (%zu records)\n", a.json.c_str(), rows.size());
  }
  return all_ok ? 0 : 1;
}

}  // namespace moeps::bench
