// moeps bench nets: one training step of models/mlp.h's Mlp (Forward, Backward of a mean-squared loss,
// ClipGradientNorm, an Adam step) at the network sizes of the Di-SkilL work (float64, one thread), against the
// same step written with plain Eigen products and Eigen's own tanh. The two are timed alternately in one loop
// and the medians of the repeats are compared, so the ratio does not depend on how busy the machine was. Before
// timing, the gradients of the two from the same parameters are compared (exit 1 if they differ by more than
// rounding).
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "moeps/bench/bench.h"
#include "moeps/bench/bench_util.h"
#include "moeps/common/json.h"
#include "moeps/models/mlp.h"
#include "moeps/models/random.h"

namespace moeps::bench {

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kMaxGradNorm = 1.0;

// The plain-Eigen reference: the same parameter layout as Mlp (one vector, W_l column-major then b_l), the
// layers as Eigen products (A W, rowwise bias, Eigen's tanh), the backward pass as A^T delta and delta W^T, and
// the clipping and Adam update as Eigen array expressions. Buffers are members, reused between steps.
class PlainNet {
 public:
  PlainNet(std::vector<int> sizes, const Eigen::VectorXd& params, const AdamOptions& o)
      : sizes_(std::move(sizes)), params_(params), options_(o) {
    Eigen::Index total = 0;
    for (std::size_t l = 0; l + 1 < sizes_.size(); ++l) {
      offsets_.push_back(total);
      total += static_cast<Eigen::Index>(sizes_[l]) * sizes_[l + 1] + sizes_[l + 1];
    }
    grad_ = Eigen::VectorXd::Zero(total);
    m_ = Eigen::VectorXd::Zero(total);
    v_ = Eigen::VectorXd::Zero(total);
    acts_.resize(sizes_.size());
    deltas_.resize(sizes_.size() - 1);
  }

  const Eigen::VectorXd& grad() const { return grad_; }

  // Forward and backward of L = mean over all entries of (Y - target)^2; the gradient is left in grad().
  void Gradient(const Eigen::MatrixXd& x, const Eigen::MatrixXd& target) {
    const int layers = static_cast<int>(sizes_.size()) - 1;
    acts_[0] = x;
    for (int l = 0; l < layers; ++l) {
      const auto w = W(l);
      Eigen::MatrixXd& z = acts_[static_cast<std::size_t>(l) + 1];
      z.noalias() = acts_[static_cast<std::size_t>(l)] * w;
      z.rowwise() += B(l).transpose();
      if (l + 1 < layers) z = z.array().tanh().matrix();
    }
    const Eigen::MatrixXd& y = acts_.back();
    deltas_.back() = (2.0 / static_cast<double>(y.size())) * (y - target);
    for (int l = layers - 1; l >= 0; --l) {
      const Eigen::MatrixXd& delta = deltas_[static_cast<std::size_t>(l)];
      const Eigen::MatrixXd& a = acts_[static_cast<std::size_t>(l)];
      Eigen::Map<Eigen::MatrixXd> gw(grad_.data() + offsets_[static_cast<std::size_t>(l)], sizes_[l], sizes_[l + 1]);
      Eigen::Map<Eigen::VectorXd> gb(gw.data() + gw.size(), sizes_[l + 1]);
      gw.noalias() = a.transpose() * delta;
      gb = delta.colwise().sum().transpose();
      if (l == 0) break;
      Eigen::MatrixXd& prev = deltas_[static_cast<std::size_t>(l) - 1];
      prev.noalias() = delta * W(l).transpose();
      prev.array() *= 1.0 - a.array().square();
    }
  }

  void Step(const Eigen::MatrixXd& x, const Eigen::MatrixXd& target) {
    Gradient(x, target);
    const double norm = grad_.norm();
    if (std::isfinite(norm) && norm > kMaxGradNorm) grad_ *= kMaxGradNorm / norm;
    ++step_;
    const AdamOptions& o = options_;
    const double c1 = 1.0 - std::pow(o.beta1, static_cast<double>(step_));
    const double c2 = 1.0 - std::pow(o.beta2, static_cast<double>(step_));
    m_ = o.beta1 * m_ + (1.0 - o.beta1) * grad_;
    v_ = o.beta2 * v_ + (1.0 - o.beta2) * grad_.cwiseAbs2();
    params_.array() -= o.learning_rate * (m_.array() / c1) / ((v_.array() / c2).sqrt() + o.eps);
  }

 private:
  Eigen::Map<const Eigen::MatrixXd> W(int l) const {
    return {params_.data() + offsets_[static_cast<std::size_t>(l)], sizes_[l], sizes_[l + 1]};
  }
  Eigen::Map<const Eigen::VectorXd> B(int l) const {
    return {
        params_.data() + offsets_[static_cast<std::size_t>(l)] + static_cast<Eigen::Index>(sizes_[l]) * sizes_[l + 1],
        sizes_[l + 1]};
  }

  std::vector<int> sizes_;
  std::vector<Eigen::Index> offsets_;
  Eigen::VectorXd params_, grad_, m_, v_;
  AdamOptions options_;
  long step_ = 0;
  std::vector<Eigen::MatrixXd> acts_, deltas_;
};

struct NetSize {
  const char* role;
  std::vector<int> sizes;
  int batch;
};

std::string SizeName(const NetSize& s) {
  std::string name = std::string(s.role) + " ";
  for (std::size_t i = 0; i < s.sizes.size(); ++i) name += (i ? "-" : "") + std::to_string(s.sizes[i]);
  return name + " N=" + std::to_string(s.batch);
}

// The floating-point work of one step. For layer l with fan-in i_l and fan-out o_l and N samples:
//   forward  A_l W_l:           N i_l o_l multiply-adds (every layer)
//   backward A_l^T delta_l:     N i_l o_l multiply-adds (the weight gradient, every layer)
//   backward delta_l W_l^T:     N i_l o_l multiply-adds (the input gradient, layers l >= 1 only: the step needs
//                               no gradient with respect to the network's input)
//   tanh:                       N o_l evaluations (hidden layers)
// flops = 2 * multiply-adds (a multiply and an add each); the elementwise work (biases, tanh', the loss, the
// clipping and Adam, O(N o_l + parameters)) and the tanh evaluations are not in the flops (the tanh count is
// printed on its own).
struct Work {
  double madds = 0, tanhs = 0;
};
Work StepWork(const NetSize& s) {
  Work w;
  const double n = s.batch;
  const std::size_t layers = s.sizes.size() - 1;
  for (std::size_t l = 0; l < layers; ++l) {
    const double io = static_cast<double>(s.sizes[l]) * s.sizes[l + 1];
    w.madds += n * io * (l == 0 ? 2.0 : 3.0);
    if (l + 1 < layers) w.tanhs += n * s.sizes[l + 1];
  }
  return w;
}

}  // namespace

int RunNets(const std::vector<std::string>& args) {
  const util::BenchArgs a = util::ParseBenchArgs(args, "nets", 21);
  const std::vector<NetSize> sizes = {{"expert", {5, 64, 64, 30}, 50},
                                      {"expert", {5, 128, 128, 23}, 50},
                                      {"critic", {5, 8, 8, 1}, 50},
                                      {"energy", {5, 16, 16, 1}, 5000}};
  std::printf(
      "bench nets: one training step (Forward + Backward of a mean-squared loss + ClipGradientNorm + Adam) of "
      "models/mlp.h vs the same step with plain Eigen products and Eigen's tanh; float64, one thread, medians of "
      "%d (timed alternately)\n",
      a.repeats);
  std::printf("%-32s %10s %8s %12s %12s %8s %12s %8s %10s\n", "size", "Mflop", "tanh[k]", "ours[us]", "eigen[us]",
              "GFLOP/s", "eigen GF/s", "ours/eig", "grad diff");
  Json rows = Json::array();
  bool all_agree = true;
  Rng rng(20261219);
  for (const NetSize& s : sizes) {
    Mlp net(s.sizes);
    net.InitOrthogonal(rng, std::sqrt(2.0), 1.0);
    AdamOptions o;
    o.learning_rate = 1e-4;
    Adam adam(net.num_parameters(), o);
    PlainNet plain(s.sizes, net.parameters(), o);
    const Eigen::MatrixXd x = rng.StandardNormal(s.batch, s.sizes.front());
    const Eigen::MatrixXd target = rng.StandardNormal(s.batch, s.sizes.back());
    Eigen::VectorXd grad;
    Eigen::MatrixXd dy;
    const auto ours_gradient = [&] {
      const Eigen::MatrixXd& y = net.Forward(x);
      dy.noalias() = (2.0 / static_cast<double>(y.size())) * (y - target);
      net.Backward(dy, &grad);
    };
    // The two gradients from the same parameters agree up to rounding (relative to the gradient's norm).
    ours_gradient();
    plain.Gradient(x, target);
    const double diff = (grad - plain.grad()).norm() / std::max(plain.grad().norm(), 1e-300);
    const bool agree = diff < 1e-12;
    all_agree = all_agree && agree;

    const std::function<void()> ours = [&] {
      ours_gradient();
      ClipGradientNorm(grad, kMaxGradNorm);
      adam.Step(net.mutable_parameters(), grad);
    };
    const std::function<void()> eigen = [&] { plain.Step(x, target); };
    ours();  // warm-up (and buffer sizes)
    eigen();
    const int calls_ours = util::CallsFor(ours, 1e-3), calls_eigen = util::CallsFor(eigen, 1e-3);
    std::vector<double> t_ours, t_eigen;
    for (int r = 0; r < a.repeats; ++r) {
      auto t0 = Clock::now();
      for (int j = 0; j < calls_ours; ++j) ours();
      t_ours.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / calls_ours);
      t0 = Clock::now();
      for (int j = 0; j < calls_eigen; ++j) eigen();
      t_eigen.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / calls_eigen);
    }
    const double mo = util::Median(t_ours), me = util::Median(t_eigen);
    const Work w = StepWork(s);
    const std::string name = SizeName(s);
    std::printf("%-32s %10.3f %8.1f %12.1f %12.1f %8.2f %12.2f %8.2f %10.1e%s\n", name.c_str(), 2 * w.madds * 1e-6,
                w.tanhs * 1e-3, mo * 1e6, me * 1e6, 2 * w.madds / mo * 1e-9, 2 * w.madds / me * 1e-9, mo / me, diff,
                agree ? "" : " DIFFER");
    rows.push_back({{"size", name},
                    {"batch", s.batch},
                    {"multiply_adds", w.madds},
                    {"flops", 2 * w.madds},
                    {"tanh_evaluations", w.tanhs},
                    {"ours_median_seconds", mo},
                    {"eigen_median_seconds", me},
                    {"ours_gflops", 2 * w.madds / mo * 1e-9},
                    {"eigen_gflops", 2 * w.madds / me * 1e-9},
                    {"ratio_ours_to_eigen", mo / me},
                    {"gradient_relative_difference", diff},
                    {"repeats", a.repeats}});
  }
  std::printf(
      "flops = 2 x multiply-adds of the forward and backward products (see bench/nets.cc); tanh[k] = "
      "thousands of tanh evaluations per step\n");
  if (!a.json.empty()) {
    WriteJsonAtomically(a.json, rows);
    std::printf("wrote %s (%zu records)\n", a.json.c_str(), rows.size());
  }
  if (!all_agree) {
    std::printf("FAILED: the Mlp's gradient and the plain Eigen one differ by more than rounding\n");
    return 1;
  }
  std::printf("PASSED: the Mlp's gradient equals the plain Eigen one up to rounding at every size\n");
  return 0;
}

}  // namespace moeps::bench
