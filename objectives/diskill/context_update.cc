#include "moeps/objectives/diskill/context_update.h"

#include <algorithm>
#include <functional>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/models/linalg.h"

namespace moeps {

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

bool ContextUpdateOptions::IsValid(std::string* why) const {
  std::string local;
  std::string& w = why ? *why : local;
  auto fail = [&](const std::string& field, double v, const std::string& rule) {
    w = FieldMessage(field, v, rule);
    return false;
  };
  for (const auto& [name, v] :
       {std::pair<const char*, double>{"alpha", alpha}, {"beta", beta}, {"alpha_tilde", alpha_tilde}})
    if (!std::isfinite(v)) return fail(name, v, "must be finite");
  if (!(std::isfinite(clip) && clip > 0 && clip < 1)) return fail("clip", clip, "must be in (0, 1)");
  if (!(std::isfinite(max_gradient_norm) && max_gradient_norm > 0))
    return fail("max_gradient_norm", max_gradient_norm, "must be finite and > 0");
  if (epochs < 0 || epochs > 1000000) return fail("epochs", epochs, "must be in [0, 1000000]");
  if (chunk_rows < 1) return fail("chunk_rows", chunk_rows, "must be >= 1");
  return true;
}

ContextUpdater::ContextUpdater(ContextUpdateOptions options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ContextUpdateOptions: " + why);
}

double ContextUpdater::Loss(Mlp* energy, const ContextBatch& b, Eigen::VectorXd* gradient, double* clipped_fraction,
                            double* entropy) const {
  Scratch scratch;
  return Loss(energy, b, gradient, clipped_fraction, entropy, &scratch, nullptr);
}

double ContextUpdater::Loss(Mlp* energy, const ContextBatch& b, Eigen::VectorXd* gradient, double* clipped_fraction,
                            double* entropy, Scratch* scratch, ThreadPool* pool) const {
  MOEPS_REQUIRE(energy, "ContextUpdater::Loss", "null", "needs an energy network");
  const Eigen::Index n = b.contexts.rows();
  // Buffer part: the clipped ratio.
  const Eigen::VectorXd phi = energy->Forward(b.contexts).col(0);
  const double lse = LogSumExp(phi);
  const Eigen::ArrayXd l = phi.array() - lse;
  const Eigen::ArrayXd r = (l - b.old_log_softmax.array()).exp();
  const double lo = 1.0 - options_.clip, hi = 1.0 + options_.clip;
  Eigen::ArrayXd g(n);  // d S / d l_i * n
  double s = 0.0;
  int clipped = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double a = b.advantages(i), unclipped = r(i) * a, cl = std::clamp(r(i), lo, hi) * a;
    s += std::min(unclipped, cl);
    const bool outside = r(i) < lo || r(i) > hi;
    clipped += outside ? 1 : 0;
    g(i) = (!outside || unclipped <= cl) ? unclipped : 0.0;
  }
  s /= static_cast<double>(n);
  Eigen::VectorXd d_phi_buffer;
  if (gradient) {
    // -S through l_i = phi_i - LSE: -(1/n) (g_k - q_k sum_i g_i).
    const Eigen::ArrayXd q = l.exp();
    d_phi_buffer = (-(g - q * g.sum()) / static_cast<double>(n)).matrix();
  }
  Eigen::VectorXd grad_buffer;
  if (gradient) energy->Backward(d_phi_buffer, &grad_buffer);
  // Big batch: entropy and gating term, chunk by chunk (each chunk on its own copy of the network).
  const Eigen::Index nb = b.big_contexts.rows(), chunk = options_.chunk_rows;
  const Eigen::Index chunks = (nb + chunk - 1) / chunk;
  if (static_cast<Eigen::Index>(scratch->nets.size()) != chunks || scratch->nets.empty() ||
      scratch->nets.front().sizes() != energy->sizes()) {
    scratch->nets.assign(static_cast<std::size_t>(chunks), *energy);
    scratch->grads.assign(static_cast<std::size_t>(chunks), Eigen::VectorXd());
  }
  auto run = [&](const std::function<void(std::int64_t)>& f) {
    if (pool && chunks > 1) pool->ParallelFor(chunks, [&](std::int64_t c, int) { f(c); });
    else
      for (std::int64_t c = 0; c < chunks; ++c) f(c);
  };
  Eigen::VectorXd phib(nb);
  run([&](std::int64_t c) {
    Mlp& net = scratch->nets[static_cast<std::size_t>(c)];
    net.mutable_parameters() = energy->parameters();
    const Eigen::Index r0 = c * chunk, rows = std::min(chunk, nb - r0);
    phib.segment(r0, rows) = net.Forward(b.big_contexts.middleRows(r0, rows)).col(0);
  });
  const Eigen::ArrayXd logp = phib.array() - LogSumExp(phib);
  const Eigen::ArrayXd p = logp.exp();
  const double h = -(p * logp).sum();
  const double gate = (p * b.big_log_gating.array()).sum();
  const double c = options_.beta - options_.alpha - options_.alpha_tilde;
  const double loss = -s - options_.beta * h - c * gate;
  if (clipped_fraction) *clipped_fraction = static_cast<double>(clipped) / static_cast<double>(n);
  if (entropy) *entropy = h;
  if (gradient) {
    if (!std::isfinite(loss)) {
      gradient->setConstant(energy->num_parameters(), std::numeric_limits<double>::quiet_NaN());
      return loss;
    }
    const Eigen::ArrayXd dh = -p * (logp + h);
    const Eigen::ArrayXd dg = p * (b.big_log_gating.array() - gate);
    const Eigen::VectorXd d_phi_big = (-options_.beta * dh - c * dg).matrix();
    run([&](std::int64_t k) {
      const Eigen::Index r0 = k * chunk, rows = std::min(chunk, nb - r0);
      scratch->nets[static_cast<std::size_t>(k)].Backward(d_phi_big.segment(r0, rows),
                                                          &scratch->grads[static_cast<std::size_t>(k)]);
    });
    *gradient = grad_buffer;
    for (const Eigen::VectorXd& g : scratch->grads) *gradient += g;  // in chunk order
  }
  return loss;
}

ContextUpdateSummary ContextUpdater::Update(Mlp* energy, Adam* adam, const ContextBatch& b, ThreadPool* pool) const {
  const auto t0 = Clock::now();
  MOEPS_REQUIRE(energy && adam, "ContextUpdater::Update", "null", "needs an energy network and its optimiser");
  const int m = energy->input_dim();
  MOEPS_REQUIRE(energy->output_dim() == 1, "energy output_dim()", energy->output_dim(), "must be 1");
  const Eigen::Index n = b.contexts.rows(), nb = b.big_contexts.rows();
  MOEPS_REQUIRE(n >= 1, "batch.contexts.rows()", n, "must be >= 1");
  MOEPS_REQUIRE(nb >= 1, "batch.big_contexts.rows()", nb, "must be >= 1");
  RequireRows("batch.contexts", b.contexts, n, m);
  RequireRows("batch.old_log_softmax", b.old_log_softmax, n, 1);
  RequireRows("batch.advantages", b.advantages, n, 1);
  RequireRows("batch.big_contexts", b.big_contexts, nb, m);
  RequireRows("batch.big_log_gating", b.big_log_gating, nb, 1);
  RequireFinite("batch.contexts", b.contexts);
  RequireFinite("batch.old_log_softmax", b.old_log_softmax);
  RequireFinite("batch.advantages", b.advantages);
  RequireFinite("batch.big_contexts", b.big_contexts);
  RequireFinite("batch.big_log_gating", b.big_log_gating);
  MOEPS_REQUIRE(adam->size() == energy->num_parameters(), "adam.size()", adam->size(),
                "must equal the energy network's parameters, " + std::to_string(energy->num_parameters()));
  ContextUpdateSummary s;
  Eigen::VectorXd grad;
  Scratch scratch;
  for (int epoch = 0; epoch < options_.epochs; ++epoch) {
    double clipped = 0.0, h = 0.0;
    const double loss = Loss(energy, b, &grad, &clipped, &h, &scratch, pool);
    if (!std::isfinite(loss) || !grad.allFinite()) {
      s.rejected_step = true;
      s.message = "epoch " + std::to_string(epoch) + ": non-finite loss or gradient; stopped";
      break;
    }
    if (epoch == 0) {
      s.loss_first = loss;
      s.entropy_before = h;
    }
    s.loss_last = loss;
    s.clipped_fraction_last = clipped;
    s.gradient_norm_last = ClipGradientNorm(grad, options_.max_gradient_norm);
    adam->Step(energy->mutable_parameters(), grad);
    ++s.epochs;
  }
  double h = 0.0;
  Loss(energy, b, nullptr, nullptr, &h, &scratch, pool);
  s.entropy_after = h;
  if (s.epochs == 0 && !s.rejected_step) s.entropy_before = h;
  if (s.message.empty())
    s.message =
        std::to_string(s.epochs) + " epochs, loss " + FormatDouble(s.loss_first) + " -> " + FormatDouble(s.loss_last);
  s.seconds = Since(t0);
  return s;
}

CriticUpdateSummary UpdateCritic(Mlp* critic, Adam* adam, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                 const Eigen::Ref<const Eigen::VectorXd>& returns, int epochs) {
  const auto t0 = Clock::now();
  MOEPS_REQUIRE(critic && adam, "UpdateCritic", "null", "needs a critic and its optimiser");
  MOEPS_REQUIRE(critic->output_dim() == 1, "critic output_dim()", critic->output_dim(), "must be 1");
  MOEPS_REQUIRE(contexts.rows() >= 1, "contexts.rows()", contexts.rows(), "must be >= 1");
  RequireRows("contexts", contexts, contexts.rows(), critic->input_dim());
  RequireRows("returns", returns, contexts.rows(), 1);
  RequireFinite("contexts", contexts);
  RequireFinite("returns", returns);
  MOEPS_REQUIRE(epochs >= 0 && epochs <= 1000000, "epochs", epochs, "must be in [0, 1000000]");
  MOEPS_REQUIRE(adam->size() == critic->num_parameters(), "adam.size()", adam->size(),
                "must equal the critic's parameters, " + std::to_string(critic->num_parameters()));
  CriticUpdateSummary s;
  const double n = static_cast<double>(contexts.rows());
  Eigen::VectorXd grad;
  for (int epoch = 0; epoch < epochs; ++epoch) {
    const Eigen::VectorXd err = critic->Forward(contexts).col(0) - returns;
    const double loss = err.squaredNorm() / n;
    if (!std::isfinite(loss)) {
      s.rejected_step = true;
      break;
    }
    critic->Backward((2.0 / n) * err, &grad);
    if (!grad.allFinite()) {
      s.rejected_step = true;
      break;
    }
    if (epoch == 0) s.loss_first = loss;
    s.loss_last = loss;
    adam->Step(critic->mutable_parameters(), grad);
    ++s.epochs;
  }
  s.seconds = Since(t0);
  return s;
}

}  // namespace moeps
