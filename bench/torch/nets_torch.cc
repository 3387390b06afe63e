// moeps_bench_torch: one training step of models/mlp.h against the same step in LibTorch (Debian's
// libtorch-dev), at Di-SkilL's network sizes: forward, the mean-squared loss's gradient, gradient-norm
// clipping, Adam. float64, one thread for both (torch::set_num_threads(1)), the two timed alternately, medians of
// the repeats. Built only when CMake finds Torch (an optional comparison, never a dependency of the library).
//
//   moeps_bench_torch [--repeats N] [--json FILE]
#include <torch/torch.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/common/numbers.h"
#include "moeps/models/mlp.h"
#include "moeps/models/random.h"

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kMaxGradNorm = 0.5;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Calls f until 10 ms have passed (at least once); returns the calls per timed block for ~target seconds.
int CallsFor(const std::function<void()>& f, double target) {
  int calls = 0;
  const auto t0 = Clock::now();
  double s = 0;
  do {
    f();
    ++calls;
    s = std::chrono::duration<double>(Clock::now() - t0).count();
  } while (s < 0.01);
  return std::max(1, static_cast<int>(std::ceil(calls * target / s)));
}

struct Size {
  const char* role;
  std::vector<int> sizes;
  int batch;
};

}  // namespace

int main(int argc, char** argv) {
  int repeats = 21;
  std::string json;
  const char* usage =
      "usage: moeps_bench_torch [--repeats N] [--json FILE]\n"
      "  one training step of models/mlp.h against the same step in LibTorch at Di-SkilL's network sizes\n"
      "  (float64, one thread each, timed alternately); --repeats in [1, 100000] (default 21), the median is\n"
      "  reported; --json FILE also writes the rows as JSON.\n";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(usage, stdout);
      return 0;
    }
    if (a == "--repeats" && i + 1 < argc) {
      try {
        repeats = moeps::ParseInteger<int>("--repeats", argv[++i], 1, 100000);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "moeps_bench_torch: %s\n", e.what());
        return 2;
      }
    } else if (a == "--json" && i + 1 < argc) {
      json = argv[++i];
    } else {
      std::fprintf(stderr, "moeps_bench_torch: unknown or incomplete option '%s'\n%s", a.c_str(), usage);
      return 2;
    }
  }
  torch::set_num_threads(1);
  torch::set_num_interop_threads(1);
  const std::vector<Size> sizes = {{"expert", {5, 64, 64, 30}, 50},
                                   {"expert", {5, 128, 128, 23}, 50},
                                   {"critic", {5, 8, 8, 1}, 50},
                                   {"energy", {5, 16, 16, 1}, 5000},
                                   {"energy", {2, 16, 16, 1}, 5000}};
  std::printf(
      "bench torch: one training step (forward, mean-squared loss gradient, gradient-norm clipping, Adam) of "
      "models/mlp.h vs LibTorch %s; float64, one thread each, medians of %d (timed alternately)\n",
      TORCH_VERSION, repeats);
  std::printf("%-32s %12s %12s %12s %12s\n", "size", "ours[us]", "torch[us]", "torch/ours", "same start");
  std::string rows = "[";
  moeps::Rng rng(20261220);
  bool first = true;
  for (const Size& s : sizes) {
    moeps::Mlp net(s.sizes);
    net.InitOrthogonal(rng, std::sqrt(2.0), 1.0);
    moeps::AdamOptions o;
    o.learning_rate = 1e-4;
    moeps::Adam adam(net.num_parameters(), o);
    const Eigen::MatrixXd x = rng.StandardNormal(s.batch, s.sizes.front());
    const Eigen::MatrixXd target = rng.StandardNormal(s.batch, s.sizes.back());
    Eigen::VectorXd grad;
    Eigen::MatrixXd dy;
    const std::function<void()> ours = [&] {
      const Eigen::MatrixXd& y = net.Forward(x);
      dy.noalias() = (2.0 / static_cast<double>(y.size())) * (y - target);
      net.Backward(dy, &grad);
      moeps::ClipGradientNorm(grad, kMaxGradNorm);
      adam.Step(net.mutable_parameters(), grad);
    };

    // The same network in LibTorch, with our initial parameters (W_l's row j = unit j's incoming weights).
    torch::nn::Sequential seq;
    const std::size_t layers = s.sizes.size() - 1;
    std::vector<torch::nn::Linear> linears;
    for (std::size_t l = 0; l < layers; ++l) {
      linears.emplace_back(torch::nn::LinearOptions(s.sizes[l], s.sizes[l + 1]));
      seq->push_back(linears.back());
      if (l + 1 < layers) seq->push_back(torch::nn::Tanh());
    }
    seq->to(torch::kFloat64);
    {
      torch::NoGradGuard ng;
      const Eigen::VectorXd& p = net.parameters();
      Eigen::Index at = 0;
      for (std::size_t l = 0; l < layers; ++l) {
        const int in = s.sizes[l], out = s.sizes[l + 1];
        auto w = linears[l]->weight.accessor<double, 2>();
        for (int j = 0; j < out; ++j)
          for (int i = 0; i < in; ++i) w[j][i] = p(at + static_cast<Eigen::Index>(j) * in + i);
        at += static_cast<Eigen::Index>(in) * out;
        auto b = linears[l]->bias.accessor<double, 1>();
        for (int j = 0; j < out; ++j) b[j] = p(at + j);
        at += out;
      }
    }
    torch::Tensor tx = torch::empty({s.batch, s.sizes.front()}, torch::kFloat64);
    torch::Tensor tt = torch::empty({s.batch, s.sizes.back()}, torch::kFloat64);
    for (int r = 0; r < s.batch; ++r) {
      for (int c = 0; c < s.sizes.front(); ++c) tx[r][c] = x(r, c);
      for (int c = 0; c < s.sizes.back(); ++c) tt[r][c] = target(r, c);
    }
    // The outputs agree before any step (the same parameters and inputs).
    double start_diff = 0;
    {
      torch::NoGradGuard ng;
      const torch::Tensor ty = seq->forward(tx);
      const Eigen::MatrixXd& y = net.Forward(x);
      auto acc = ty.accessor<double, 2>();
      for (int r = 0; r < s.batch; ++r)
        for (int c = 0; c < s.sizes.back(); ++c) start_diff = std::max(start_diff, std::abs(acc[r][c] - y(r, c)));
    }
    torch::optim::Adam opt(seq->parameters(), torch::optim::AdamOptions(1e-4).eps(1e-8));
    const std::function<void()> lib = [&] {
      opt.zero_grad();
      const torch::Tensor loss = torch::mse_loss(seq->forward(tx), tt);
      loss.backward();
      torch::nn::utils::clip_grad_norm_(seq->parameters(), kMaxGradNorm);
      opt.step();
    };
    ours();
    lib();
    const int calls_ours = CallsFor(ours, 1e-3), calls_torch = CallsFor(lib, 1e-3);
    std::vector<double> to, tl;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = Clock::now();
      for (int j = 0; j < calls_ours; ++j) ours();
      to.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / calls_ours);
      t0 = Clock::now();
      for (int j = 0; j < calls_torch; ++j) lib();
      tl.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / calls_torch);
    }
    const double mo = Median(to), ml = Median(tl);
    std::string name = std::string(s.role) + " ";
    for (std::size_t i = 0; i < s.sizes.size(); ++i) name += (i ? "-" : "") + std::to_string(s.sizes[i]);
    name += " N=" + std::to_string(s.batch);
    std::printf("%-32s %12.1f %12.1f %12.2f %12.1e\n", name.c_str(), mo * 1e6, ml * 1e6, ml / mo, start_diff);
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%s{\"size\": \"%s\", \"ours_median_seconds\": %.6e, \"torch_median_seconds\": %.6e, "
                  "\"torch_over_ours\": %.4f, \"start_output_difference\": %.3e, \"repeats\": %d}",
                  first ? "" : ", ", name.c_str(), mo, ml, ml / mo, start_diff, repeats);
    rows += buf;
    first = false;
  }
  rows += "]\n";
  if (!json.empty()) {
    const std::string tmp = json + ".tmp";
    std::ofstream f(tmp);
    f << rows;
    f.close();
    if (!f || std::rename(tmp.c_str(), json.c_str()) != 0) {
      const int err = errno;
      std::remove(tmp.c_str());  // no .tmp left behind
      std::fprintf(stderr, "moeps_bench_torch: cannot write %s: %s\n", json.c_str(),
                   err != 0 ? std::strerror(err) : "write failed");
      return 1;
    }
    std::printf("wrote %s\n", json.c_str());
  }
  return 0;
}
