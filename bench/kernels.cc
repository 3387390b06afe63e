// moeps bench kernels: the per-element kernels of models/kernels.h (log densities, exp, Gram lower triangle,
// Cholesky) at the paper's sizes, each copy (baseline, AVX2 where the CPU has it) against the Eigen code that
// does the same work, timed alternately in one loop (medians of the repeats, so the ratios do not depend on how
// busy the machine was), and the copies' results compared bit for bit (exit 1 if they differ).
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "moeps/bench/bench.h"
#include "moeps/bench/bench_util.h"
#include "moeps/common/json.h"
#include "moeps/models/kernels.h"
#include "moeps/models/random.h"

namespace moeps::bench {

namespace {

using Clock = std::chrono::steady_clock;
namespace k = kernels;

struct Variant {
  std::string name;
  std::function<void()> run;
  std::vector<double> seconds;
};

struct Case {
  std::string kernel, size;
  long elements = 0;  // outputs per call, for the per-element time
  std::vector<Variant> variants;
  bool copies_equal = true;
};

void Time(Case* c, int repeats) {
  std::vector<int> calls;
  for (Variant& v : c->variants) {
    v.run();                                       // warm-up
    calls.push_back(util::CallsFor(v.run, 5e-4));  // one timing ~0.5 ms
  }
  for (int r = 0; r < repeats; ++r)
    for (std::size_t i = 0; i < c->variants.size(); ++i) {
      Variant& v = c->variants[i];
      const auto t0 = Clock::now();
      for (int j = 0; j < calls[i]; ++j) v.run();
      v.seconds.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / calls[i]);
    }
}

bool SameBits(const double* a, const double* b, std::size_t n) { return std::memcmp(a, b, n * sizeof(double)) == 0; }

// Runs `compute` with each copy of the kernels and compares the outputs it leaves in `out`.
bool CopiesAgree(const std::function<void()>& compute, const std::vector<double>& out, bool avx2) {
  if (!avx2) return true;
  k::ForceIsa(k::Isa::kBaseline);
  compute();
  const std::vector<double> base(out.begin(), out.end());  // a snapshot: compute() rewrites out
  k::ForceIsa(k::Isa::kAvx2);
  compute();
  return SameBits(base.data(), out.data(), out.size());
}

}  // namespace

int RunKernels(const std::vector<std::string>& args) {
  const util::BenchArgs a = util::ParseBenchArgs(args, "kernels", 51);
  const k::Isa automatic = k::ActiveIsa();
  const bool avx2 = k::IsaAvailable(k::Isa::kAvx2);
  Rng rng(20261215);
  std::vector<Case> cases;
  auto with = [](k::Isa isa, std::function<void()> f) {
    return [isa, f] {
      k::ForceIsa(isa);
      f();
    };
  };
  auto add_copies = [&](Case* c, const std::function<void()>& f) {
    c->variants.push_back({"baseline", with(k::Isa::kBaseline, f), {}});
    if (avx2) c->variants.push_back({"avx2", with(k::Isa::kAvx2, f), {}});
  };

  // Log densities of one component for N samples (d x d whitening, d x m gain), against the formulation the
  // mixture used before: a product with the full L^-1, minus the gain product, then column norms.
  struct DensitySize {
    const char* name;
    int d, m, n;
  };
  for (const DensitySize& s : {DensitySize{"planar reacher d=10 m=2 N=136", 10, 2, 136},
                               DensitySize{"table tennis d=22 m=4 N=567", 22, 4, 567}}) {
    auto th = std::make_shared<Eigen::MatrixXd>(rng.StandardNormal(s.n, s.d));
    auto c = std::make_shared<Eigen::MatrixXd>(rng.StandardNormal(s.n, s.m));
    Eigen::MatrixXd l = rng.StandardNormal(s.d, s.d);
    l = l.triangularView<Eigen::Lower>();
    l.diagonal().array() = l.diagonal().array().abs() + 1.0;
    auto il = std::make_shared<Eigen::MatrixXd>(l);
    auto g = std::make_shared<Eigen::MatrixXd>(rng.StandardNormal(s.d, s.m));
    auto off = std::make_shared<Eigen::VectorXd>(rng.StandardNormal(s.d, 1));
    auto out = std::make_shared<std::vector<double>>(s.n);
    Case cs{"log density", s.name, s.n, {}, true};
    const auto f = [=] {
      k::LogGaussianDensities(s.n, s.d, s.m, th->data(), s.n, c->data(), s.n, il->data(), s.d, g->data(), s.d,
                              off->data(), -1.0, out->data());
    };
    add_copies(&cs, f);
    cs.variants.push_back({"eigen",
                           [=] {
                             Eigen::MatrixXd z = (*il) * th->transpose();
                             z.noalias() -= (*g) * c->transpose();
                             z.colwise() -= *off;
                             Eigen::Map<Eigen::VectorXd>(out->data(), s.n) =
                                 (-1.0 - 0.5 * z.colwise().squaredNorm().array()).matrix().transpose();
                           },
                           {}});
    cs.copies_equal = CopiesAgree(f, *out, avx2);
    cases.push_back(std::move(cs));
  }
  {
    const int n = 4096;
    auto x = std::make_shared<Eigen::VectorXd>(-30.0 * rng.StandardNormal(n, 1).cwiseAbs());
    auto out = std::make_shared<std::vector<double>>(n);
    Case cs{"exp", "N=4096 values in (-inf, 0]", n, {}, true};
    const auto f = [=] { k::Exp(n, x->data(), out->data()); };
    add_copies(&cs, f);
    cs.variants.push_back({"eigen", [=] { Eigen::Map<Eigen::ArrayXd>(out->data(), n) = x->array().exp(); }, {}});
    cs.copies_equal = CopiesAgree(f, *out, avx2);
    cases.push_back(std::move(cs));
  }
  struct FitSize {
    const char* name;
    int n, f;
  };
  for (const FitSize& s :
       {FitSize{"planar reacher N=136 F=90", 136, 90}, FitSize{"table tennis N=567 F=377", 567, 377}}) {
    auto x = std::make_shared<Eigen::MatrixXd>(rng.StandardNormal(s.n, s.f));
    auto gram = std::make_shared<Eigen::MatrixXd>(s.f, s.f);
    auto pack = std::make_shared<std::vector<double>>();
    auto out = std::make_shared<std::vector<double>>(static_cast<std::size_t>(s.f) * s.f);
    Case cs{"gram lower", s.name, static_cast<long>(s.f) * (s.f + 1) / 2, {}, true};
    const auto f = [=] {
      gram->setZero();
      k::GramLower(s.n, s.f, x->data(), s.n, gram->data(), s.f, pack.get());
      std::memcpy(out->data(), gram->data(), out->size() * sizeof(double));
    };
    add_copies(&cs, f);
    cs.variants.push_back({"eigen",
                           [=] {
                             gram->setZero();
                             gram->selfadjointView<Eigen::Lower>().rankUpdate(x->transpose());
                           },
                           {}});
    cs.copies_equal = CopiesAgree(f, *out, avx2);
    cases.push_back(std::move(cs));

    Eigen::MatrixXd spd = x->transpose() * (*x);
    spd.diagonal().array() += 1.0;
    auto a0 = std::make_shared<Eigen::MatrixXd>(spd);
    auto work = std::make_shared<Eigen::MatrixXd>(spd);
    Case ch{"cholesky", s.name, static_cast<long>(s.f) * (s.f + 1) / 2, {}, true};
    const auto fc = [=] {
      *work = *a0;
      k::CholeskyLower(s.f, work->data(), s.f);
      std::memcpy(out->data(), work->data(), out->size() * sizeof(double));
    };
    add_copies(&ch, fc);
    ch.variants.push_back({"eigen",
                           [=] {
                             *work = *a0;
                             Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(*work);
                           },
                           {}});
    ch.copies_equal = CopiesAgree(fc, *out, avx2);
    cases.push_back(std::move(ch));
  }

  std::printf(
      "bench kernels: models/kernels.h per copy vs the Eigen code doing the same work, medians of %d "
      "(timed alternately), the copies compared bit for bit; CPU %s AVX2, automatic choice: %s\n",
      a.repeats, avx2 ? "has" : "lacks", k::IsaName(automatic));
  std::printf("%-12s %-32s %-9s %12s %10s %12s %8s\n", "kernel", "size", "variant", "median[us]", "ns/elem", "vs eigen",
              "bitwise");
  Json rows = Json::array();
  bool all_equal = true;
  for (Case& c : cases) {
    Time(&c, a.repeats);
    const double eigen = util::Median(c.variants.back().seconds);
    for (const Variant& v : c.variants) {
      const double med = util::Median(v.seconds);
      std::printf("%-12s %-32s %-9s %12.2f %10.2f %12.2f %8s\n", c.kernel.c_str(), c.size.c_str(), v.name.c_str(),
                  med * 1e6, med * 1e9 / c.elements, med / eigen,
                  v.name == "eigen" ? "" : (c.copies_equal ? "equal" : "DIFFER"));
      rows.push_back({{"kernel", c.kernel},
                      {"size", c.size},
                      {"variant", v.name},
                      {"median_seconds", med},
                      {"ratio_to_eigen", med / eigen},
                      {"copies_equal", c.copies_equal}});
    }
    all_equal = all_equal && c.copies_equal;
  }
  k::ForceIsa(automatic);
  if (!a.json.empty()) {
    WriteJsonAtomically(a.json, rows);
    std::printf("wrote %s (%zu records)\n", a.json.c_str(), rows.size());
  }
  if (!all_equal) {
    std::printf("FAILED: the baseline and AVX2 copies gave different doubles\n");
    return 1;
  }
  std::printf("PASSED: %s\n", avx2 ? "the baseline and AVX2 copies gave the same doubles in every case"
                                   : "(one copy only on this CPU)");
  return 0;
}

}  // namespace moeps::bench
