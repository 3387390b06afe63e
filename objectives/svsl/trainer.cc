#include "moeps/objectives/svsl/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <sstream>

#include "moeps/models/linalg.h"
#include "moeps/objectives/more_step.h"
#include "moeps/objectives/reps_step.h"
#include "moeps/objectives/surrogate.h"
#include "moeps/objectives/surrogate_ceres.h"
#include "moeps/objectives/surrogate_ridge.h"
#include "moeps/objectives/svsl/streams.h"
#include "moeps/common/check.h"

namespace moeps {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::shared_ptr<const QuadraticFitter> MakeFitter(SurrogateFitterKind kind) {
  if (kind == SurrogateFitterKind::kCeres) return std::make_shared<CeresQuadratic>();
  return std::make_shared<QuadraticRidge>();
}

StepOptions MakeStepOptions(const SvslConfig& c, double epsilon, double tau, bool entropy_bound) {
  StepOptions o;
  o.epsilon = epsilon;
  o.entropy_bonus = tau;
  o.entropy_bound.enabled = entropy_bound;
  o.entropy_bound.gamma = c.entropy_bound_gamma;
  o.entropy_bound.h0 = c.entropy_bound_h0;
  o.solver.backend = c.solver;
  return o;
}

int BufferSize(int configured, int dim) { return configured > 0 ? configured : RecommendedSampleCount(dim); }

// cache->Update(...), counting its work into *computed / *requested.
ResponsibilityCache& UpdateCache(std::shared_ptr<ResponsibilityCache>* p, const Mixture& model, const ReplayBuffer& b,
                                 int rows, bool gating, long* computed, long* requested) {
  if (!*p) *p = std::make_shared<ResponsibilityCache>();
  ResponsibilityCache& c = **p;
  const long c0 = c.densities_computed(), r0 = c.densities_requested();
  c.Update(model, b.contexts.topRows(rows), b.theta.topRows(rows), b.stamps, gating);
  *computed += c.densities_computed() - c0;
  *requested += c.densities_requested() - r0;
  return c;
}

}  // namespace

SvslTrainer::SvslTrainer(SvslConfig config, Eigen::VectorXd box_lo, Eigen::VectorXd box_hi, int parameter_dim,
                         SampleEvaluator evaluator, SvslRunSettings run)
    : config_(std::move(config)),
      run_(std::move(run)),
      box_lo_(std::move(box_lo)),
      box_hi_(std::move(box_hi)),
      parameter_dim_(parameter_dim),
      evaluator_(std::move(evaluator)) {
  config_.Validate();
  run_.Validate();
  MOEPS_REQUIRE(box_lo_.size() >= 1 && box_lo_.size() == box_hi_.size(), "context box size", box_lo_.size(),
                "lower and upper must have the same size >= 1");
  for (Eigen::Index i = 0; i < box_lo_.size(); ++i)
    MOEPS_REQUIRE(std::isfinite(box_lo_(i)) && std::isfinite(box_hi_(i)) && box_lo_(i) < box_hi_(i),
                  "context box axis " + std::to_string(i), box_hi_(i) - box_lo_(i), "needs finite lower < upper");
  MOEPS_REQUIRE(parameter_dim >= 1, "parameter_dim", parameter_dim, "must be >= 1");
  MOEPS_REQUIRE(
      config_.init_expert_variances.empty() || static_cast<int>(config_.init_expert_variances.size()) == parameter_dim,
      "init_expert_variances", config_.Get("init_expert_variances"),
      "must have one entry per parameter (" + std::to_string(parameter_dim) + ") or none");
  MOEPS_REQUIRE(static_cast<bool>(evaluator_), "evaluator", "empty", "a sample evaluator is required");
  MOEPS_REQUIRE(IsBackendAvailable(config_.solver), "solver", config_.Get("solver"),
                "this build does not have that backend");
  model_ = Mixture(static_cast<int>(box_lo_.size()), parameter_dim_);
}

void SvslTrainer::set_threads(int threads) {
  SvslRunSettings r = run_;
  r.threads = threads;
  r.Validate();
  run_ = r;
}

void SvslTrainer::set_checkpoint_every(int iterations) {
  SvslRunSettings r = run_;
  r.checkpoint_every = iterations;
  r.Validate();
  run_ = r;
}

long SvslTrainer::rejected_total() const {
  long r = removed_rejected_;
  for (const ComponentState& s : state_) r += s.rejected;
  return r;
}

void SvslTrainer::Sample(int o, int n, std::uint64_t purpose, Eigen::MatrixXd* c, Eigen::MatrixXd* th,
                         SampleEvaluation* ev, double* seconds_sampling, double* seconds_evaluation) const {
  auto t0 = Clock::now();
  Rng rng(StreamSeed(run_.seed, static_cast<std::uint64_t>(iteration_), static_cast<std::uint64_t>(o), purpose));
  model_.SampleComponent(o, n, rng, c, th);
  if (seconds_sampling) *seconds_sampling = Since(t0);
  t0 = Clock::now();
  ev->reward.resize(0);
  ev->success.resize(0);
  ev->simulated.resize(0);
  ev->in_region.resize(0);
  evaluator_(*c, *th, ev);
  if (seconds_evaluation) *seconds_evaluation = Since(t0);
  MOEPS_REQUIRE(ev->reward.size() == n, "evaluator reward size", ev->reward.size(),
                "must equal the number of samples " + std::to_string(n));
  RequireFinite("evaluator reward", ev->reward);
  // Finite but huge rewards overflow the surrogate fits (their least squares square them) and would fail there
  // under an internal name; refuse them here, naming the row.
  constexpr double kMaxAbsReward = 1e150;
  for (int i = 0; i < n; ++i)
    MOEPS_REQUIRE(std::abs(ev->reward(i)) <= kMaxAbsReward, "evaluator reward(" + std::to_string(i) + ")",
                  ev->reward(i), "must lie within +-1e150 (larger rewards overflow the surrogate fit)");
  if (ev->success.size() != n) ev->success = Eigen::VectorXi::Zero(n);
  if (ev->simulated.size() != n) ev->simulated = Eigen::VectorXi::Ones(n);
  if (ev->in_region.size() == n) {
    for (int i = 0; i < n; ++i)
      MOEPS_REQUIRE(ev->in_region(i) == 0 || ev->in_region(i) == 1, "evaluator in_region(" + std::to_string(i) + ")",
                    ev->in_region(i), "must be 0 or 1");
  } else {
    MOEPS_REQUIRE(ev->in_region.size() == 0, "evaluator in_region size", ev->in_region.size(),
                  "must be 0 (the trainer tests the box) or the number of samples " + std::to_string(n));
    ev->in_region.resize(n);
    for (int i = 0; i < n; ++i) ev->in_region(i) = InBox(c->row(i), box_lo_, box_hi_) ? 1 : 0;
  }
}

template <typename F>
void SvslTrainer::ForEach(const std::vector<int>& which, F&& f) {
  if (std::min<int>(run_.threads, static_cast<int>(which.size())) <= 1) {
    for (std::size_t i = 0; i < which.size(); ++i) f(i);
    return;
  }
  if (!pool_ || pool_->threads() != run_.threads) pool_ = std::make_unique<ThreadPool>(run_.threads);
  pool_->ParallelFor(static_cast<std::int64_t>(which.size()),
                     [&](std::int64_t i, int) { f(static_cast<std::size_t>(i)); });
}

void SvslTrainer::Log(const std::string& kind, int o, const StepSummary& s) {
  if (!step_log_) return;
  std::ostringstream os;
  os << iteration_ + 1 << ' ' << kind << ' ' << o << ' ' << s.BriefReport();
  step_log_(os.str());
}

void SvslTrainer::AddComponent() {
  const int m = model_.context_dim(), d = parameter_dim_;
  Rng rng(StreamSeed(run_.seed, static_cast<std::uint64_t>(iteration_), components_created_, kInit));
  ++components_created_;
  const Eigen::VectorXd range = box_hi_ - box_lo_;
  const Eigen::VectorXd centre = 0.5 * (box_lo_ + box_hi_);
  Eigen::VectorXd mu(m);
  for (int i = 0; i < m; ++i) mu(i) = centre(i) + config_.init_context_mean_spread * range(i) * rng.Normal();
  const Eigen::MatrixXd gamma_chol = (config_.init_context_std * range).asDiagonal();
  Eigen::VectorXd k(d);
  for (int i = 0; i < d; ++i) k(i) = config_.init_expert_mean_std * rng.Normal();
  Eigen::MatrixXd sigma_chol = Eigen::MatrixXd::Identity(d, d) * config_.init_expert_std;
  if (config_.init_expert_std_first > 0) sigma_chol(0, 0) = config_.init_expert_std_first;
  if (!config_.init_expert_variances.empty())
    for (int i = 0; i < d; ++i) sigma_chol(i, i) = std::sqrt(config_.init_expert_variances[i]);
  model_.Add(LinearGaussian::FromCholesky(Eigen::MatrixXd::Zero(d, m), k, sigma_chol),
             Gaussian::FromCholesky(mu, gamma_chol));
  ComponentState s;
  s.component_buffer.Reset(BufferSize(config_.buffer_component, m + d), m, d);
  s.context_buffer.Reset(BufferSize(config_.buffer_context, m), m, d);
  state_.push_back(std::move(s));
  const int o = model_.size() - 1;
  Eigen::MatrixXd c, th;
  SampleEvaluation ev;
  Sample(o, state_[o].component_buffer.capacity(), kFillComponent, &c, &th, &ev);
  state_[o].component_buffer.Push(c, th, ev.reward, ev.in_region);
  env_samples_ += ev.simulated.sum();
  Sample(o, state_[o].context_buffer.capacity(), kFillContext, &c, &th, &ev);
  state_[o].context_buffer.Push(c, th, ev.reward, ev.in_region);
  env_samples_ += ev.simulated.sum();
}

struct SvslTrainer::Work {
  StepSummary summary;
  bool accepted = false;
  LinearGaussian expert;
  Gaussian context;
  double mean_reward = 0, success = 0, seconds_sampling = 0, seconds_evaluation = 0, seconds_resp = 0;
  long densities_computed = 0, densities_requested = 0;  // by the responsibility caches
  int fresh = 0;
  long counted = 0;                    // fresh rows that count as environment samples
  ContextualQuadraticModel surrogate;  // component step: its fitted surrogate
};

// The bookkeeping every step's result goes through, in component order: counters, timings, the step log, and
// the warm start; true if the caller should keep the new distribution.
bool SvslTrainer::Settle(const char* kind, int o, const Work& w, ComponentState* s, Multipliers* warm) {
  ++s->updates;
  timings_.sampling += w.seconds_sampling;
  timings_.evaluation += w.seconds_evaluation;
  timings_.responsibilities += w.seconds_resp;
  timings_.densities_computed += w.densities_computed;
  timings_.densities_requested += w.densities_requested;
  timings_.fit += w.summary.seconds_fit;
  timings_.dual += w.summary.seconds_dual;
  timings_.update += w.summary.seconds_update;
  env_samples_ += w.counted;
  Log(kind, o, w.summary);
  if (!w.accepted) {
    ++s->rejected;
    return false;
  }
  *warm = w.summary.multipliers();
  return true;
}

void SvslTrainer::UpdateComponents(const std::vector<int>& which, IterationMetrics* metrics) {
  const SvslCoefficients coef{config_.alpha, config_.beta, config_.use_responsibilities};
  const std::shared_ptr<const QuadraticFitter> step_fitter = MakeFitter(config_.fitter);
  const ContextualMoreStep step(
      MakeStepOptions(config_, config_.epsilon_component, config_.alpha, config_.component_entropy_bound), step_fitter);
  std::vector<Work> work(which.size());
  ForEach(which, [&](std::size_t i) {
    const int o = which[i];
    Work& w = work[i];
    ComponentState& s = state_[o];
    Eigen::MatrixXd c, th;
    SampleEvaluation ev;
    Sample(o, config_.samples_component, kComponentSamples, &c, &th, &ev, &w.seconds_sampling, &w.seconds_evaluation);
    w.fresh = static_cast<int>(c.rows());
    w.counted = ev.simulated.sum();
    w.mean_reward = ev.reward.mean();
    w.success = ev.success.cast<double>().mean();
    s.component_buffer.Push(c, th, ev.reward, ev.in_region);
    const ReplayBuffer& b = s.component_buffer;
    const auto t0 = Clock::now();
    // SVSL Eq. 5: r = R + alpha log pi~(o|c,theta), the responsibilities of the model before this step.
    Eigen::VectorXd r = b.rewards.head(b.count);
    if (coef.use_responsibilities && coef.alpha != 0.0) {
      const ResponsibilityCache& cache =
          UpdateCache(&s.component_cache, model_, b, b.count, false, &w.densities_computed, &w.densities_requested);
      r += coef.alpha * cache.LogResponsibility(o);
    }
    w.seconds_resp = Since(t0);
    const Multipliers* warm =
        config_.warm_start && s.updates > 0 && s.warm_component.eta > 0 ? &s.warm_component : nullptr;
    // Rows of this iteration's fresh samples in the FIFO buffer (the last w.fresh pushed, ending before head).
    Eigen::VectorXd weights;
    if (config_.component_stale_weight != 1.0 && b.count > w.fresh) {
      weights = Eigen::VectorXd::Constant(b.count, config_.component_stale_weight);
      for (int j = 0; j < std::min(w.fresh, b.count); ++j)
        weights((b.head - 1 - j + b.capacity()) % b.capacity()) = 1.0;
    }
    if (config_.component_fit_in_box) {
      // Rows whose context lies outside the task's box carry the task's punishment, a step in c the quadratic
      // cannot represent; leave them out of the fit (weight 0) unless too few rows would remain.
      Eigen::VectorXd inbox(b.count);
      for (int j = 0; j < b.count; ++j) inbox(j) = b.in_region(j) != 0 ? 1.0 : 0.0;
      const int dims = model_.context_dim() + parameter_dim_;
      const double needed = std::max(0.75 * b.count, 0.5 * (dims + 1) * (dims + 2));  // the quadratic's terms
      if (inbox.sum() < b.count && inbox.sum() >= needed) {
        if (weights.size() == 0) weights = Eigen::VectorXd::Ones(b.count);
        weights = weights.cwiseProduct(inbox);
      }
    }
    const auto tf = Clock::now();
    ContextualQuadraticFit fit = FitContextualSurrogate(*step_fitter, model_.expert(o), b.contexts.topRows(b.count),
                                                        b.theta.topRows(b.count), r, weights);
    const double seconds_fit = Since(tf);
    StepResult<LinearGaussian> res = config_.component_kl_contexts == KlContexts::kFresh
                                         ? step.Update(model_.expert(o), fit.model, c, warm)
                                         : step.Update(model_.expert(o), fit.model, b.contexts.topRows(b.count), warm);
    res.summary.surrogate = fit.diagnostics;
    res.summary.seconds_fit = seconds_fit;
    w.surrogate = std::move(fit.model);
    w.summary = res.summary;
    w.accepted = res.summary.accepted;
    w.expert = std::move(res.distribution);
  });
  double kl = 0, eta = 0, ent = 0, reward = 0, success = 0;
  int fresh = 0;
  for (std::size_t i = 0; i < which.size(); ++i) {
    const int o = which[i];
    Work& w = work[i];
    ComponentState& s = state_[o];
    s.last_reward = w.mean_reward;
    reward += w.mean_reward * w.fresh;
    success += w.success * w.fresh;
    fresh += w.fresh;
    if (config_.context_control_variate) component_surrogates_.emplace_back(o, std::move(w.surrogate));
    if (Settle("component", o, w, &s, &s.warm_component)) model_.SetExpert(o, w.expert);
    kl += w.summary.kl;
    eta += w.summary.eta;
    ent += model_.expert(o).Entropy();
  }
  const double n = static_cast<double>(which.size());
  metrics->mean_kl = kl / n;
  metrics->mean_eta = eta / n;
  metrics->expert_entropy = ent / n;
  metrics->mean_reward = fresh ? reward / fresh : 0.0;
  metrics->success_rate = fresh ? success / fresh : 0.0;
}

void SvslTrainer::UpdateContexts(const std::vector<int>& which) {
  const SvslCoefficients coef{config_.alpha, config_.beta, config_.use_responsibilities};
  const MoreStep step(MakeStepOptions(config_, config_.epsilon_context, config_.beta, false),
                      MakeFitter(config_.fitter));
  const bool shared = config_.context_step_samples == ContextStepSamples::kShared;
  std::vector<Work> work(which.size());
  ForEach(which, [&](std::size_t i) {
    const int o = which[i];
    Work& w = work[i];
    ComponentState& s = state_[o];
    Eigen::MatrixXd c, th;
    SampleEvaluation ev;
    Sample(o, config_.samples_context, kContextSamples, &c, &th, &ev, &w.seconds_sampling, &w.seconds_evaluation);
    w.fresh = static_cast<int>(c.rows());
    w.counted = ev.simulated.sum();
    s.context_buffer.Push(c, th, ev.reward, ev.in_region);
    const ReplayBuffer& b = s.context_buffer;
    const ReplayBuffer& cb = s.component_buffer;
    const int nb = b.count, nc = shared ? cb.count : 0;
    Eigen::MatrixXd cs(nb + nc, b.contexts.cols()), ths(nb + nc, b.theta.cols());
    Eigen::VectorXd rs(nb + nc);
    cs.topRows(nb) = b.contexts.topRows(nb);
    ths.topRows(nb) = b.theta.topRows(nb);
    rs.head(nb) = b.rewards.head(nb);
    if (nc > 0) {
      cs.bottomRows(nc) = cb.contexts.topRows(nc);
      ths.bottomRows(nc) = cb.theta.topRows(nc);
      rs.tail(nc) = cb.rewards.head(nc);
    }
    if (config_.context_control_variate) {
      // R(c, theta) - q(c, theta) + E_{theta ~ pi(theta|c,o)} q(c, theta) with q this iteration's component
      // surrogate: the same expectation over theta, less of the theta noise in the context step's fit.
      for (const auto& cs_model : component_surrogates_) {
        if (cs_model.first != o) continue;
        const ContextualQuadraticModel& q = cs_model.second;
        const LinearGaussian& ex = model_.expert(o);
        const Eigen::MatrixXd mu = ex.Mean(cs);
        const double tr = (q.A * ex.covariance()).trace();
        for (int j = 0; j < nb + nc; ++j) {
          const Eigen::VectorXd lin = q.B * cs.row(j).transpose() + q.a;
          const Eigen::VectorXd t = ths.row(j).transpose(), mj = mu.row(j).transpose();
          const double at = -0.5 * t.dot(q.A * t) + t.dot(lin);
          const double am = -0.5 * mj.dot(q.A * mj) - 0.5 * tr + mj.dot(lin);
          rs(j) += am - at;
        }
      }
    }
    // SVSL Eq. 6: r = R + alpha H[pi(theta|c,o)] + alpha log pi~(o|c,theta) + (beta - alpha) log pi~(o|c).
    const auto t0 = Clock::now();
    Eigen::VectorXd r = (rs.array() + coef.alpha * model_.expert(o).Entropy()).matrix();
    if (coef.use_responsibilities) {
      const ResponsibilityCache& bc =
          UpdateCache(&s.context_cache, model_, b, nb, true, &w.densities_computed, &w.densities_requested);
      r.head(nb) += coef.alpha * bc.LogResponsibility(o) + (coef.beta - coef.alpha) * bc.LogGating(o);
      if (nc > 0) {
        const ResponsibilityCache& cc =
            UpdateCache(&s.component_cache, model_, cb, nc, true, &w.densities_computed, &w.densities_requested);
        r.tail(nc) += coef.alpha * cc.LogResponsibility(o) + (coef.beta - coef.alpha) * cc.LogGating(o);
      }
    }
    w.seconds_resp = Since(t0);
    StepResult<Gaussian> res = step.Update(model_.context(o), cs, r, Eigen::VectorXd(),
                                           config_.warm_start && s.warm_context.eta > 0 ? &s.warm_context : nullptr);
    w.summary = res.summary;
    w.accepted = res.summary.accepted;
    w.context = std::move(res.distribution);
  });
  for (std::size_t i = 0; i < which.size(); ++i) {
    const int o = which[i];
    Work& w = work[i];
    ComponentState& s = state_[o];
    if (Settle("context", o, w, &s, &s.warm_context)) model_.SetContext(o, w.context);
  }
}

void SvslTrainer::MaybeDeleteNewest() {
  if (!config_.delete_stuck || model_.size() < 2) return;
  const int o = model_.size() - 1;
  std::vector<double> others;
  for (int i = 0; i < o; ++i) {
    const ReplayBuffer& b = state_[i].component_buffer;
    others.push_back(b.rewards.head(b.count).mean());
  }
  std::nth_element(others.begin(), others.begin() + others.size() / 2, others.end());
  const double median = others[others.size() / 2];
  const ReplayBuffer& b = state_[o].component_buffer;
  const double mine = b.rewards.head(b.count).mean();
  if (mine < median - config_.delete_margin) {
    std::ostringstream os;
    os << "iteration " << iteration_ + 1 << ": deleted component " << o << " (mean buffer reward " << mine
       << " < median of the others " << median << " - " << config_.delete_margin << ")";
    deleted_.push_back(os.str());
    removed_rejected_ += state_[o].rejected;
    model_.Remove(o);
    state_.erase(state_.begin() + o);
  }
}

const std::vector<std::string>& SvslTrainer::PriorPhaseKeys() {
  static const std::vector<std::string> keys = {"prior_iterations",   "prune_threshold", "beta_w",
                                                "epsilon_prior",      "value_bandwidth", "prior_component_samples",
                                                "prior_entropy_gamma"};
  return keys;
}

void SvslTrainer::SetPriorPhaseKey(const std::string& key, const std::string& value) {
  const std::vector<std::string>& keys = PriorPhaseKeys();
  if (std::find(keys.begin(), keys.end(), key) == keys.end())
    throw std::invalid_argument(FieldMessage(
        key, "'" + value + "'", "a resumed run may change only the prior phase's keys (" + JoinNames(keys) + ")"));
  if (prior_started_ || done())
    throw std::invalid_argument(FieldMessage(
        key, "'" + value + "'",
        std::string(done() ? "the run is complete" : "the prior phase has started") + " (iteration " +
            std::to_string(iteration_) + " of " + std::to_string(total_iterations()) + "): its keys are fixed"));
  SvslConfig changed = config_;
  changed.Set(key, value);
  changed.Validate();
  config_ = changed;
}

void SvslTrainer::StartPriorPhase() {
  // Refill the replay buffers with fresh samples and freeze pi_hat (Eq. 13). The context buffers carry V(c)'s
  // regression; the first prior_component_samples rows of the refilled component buffers join them in the
  // per-component averages r_o (the reference code refills its one buffer of buffer_component samples).
  const int m = model_.context_dim();
  for (int o = 0; o < model_.size(); ++o) {
    Eigen::MatrixXd c, th;
    SampleEvaluation ev;
    Sample(o, state_[o].context_buffer.capacity(), kPriorSamples, &c, &th, &ev);
    state_[o].context_buffer.Reset(state_[o].context_buffer.capacity(), m, parameter_dim_);
    state_[o].context_buffer.Push(c, th, ev.reward, ev.in_region);
    env_samples_ += ev.simulated.sum();
    const int extra = std::min(config_.prior_component_samples, state_[o].component_buffer.capacity());
    if (extra > 0) {
      Sample(o, extra, kPriorComponentSamples, &c, &th, &ev);
      state_[o].component_buffer.Reset(state_[o].component_buffer.capacity(), m, parameter_dim_);
      state_[o].component_buffer.Push(c, th, ev.reward, ev.in_region);
      env_samples_ += ev.simulated.sum();
    }
  }
  frozen_prior_ = model_.prior();
  prior_started_ = true;
}

namespace {
// The context buffers (with_component = false), or each component's context buffer followed by the first
// `component_rows` rows of its component buffer.
PriorSamples CollectPriorSamples(const std::vector<ComponentState>& state, int m, int d, int component_rows) {
  PriorSamples ps;
  auto extra = [&](const ComponentState& s) { return std::min(component_rows, s.component_buffer.count); };
  int total = 0;
  for (const ComponentState& s : state) total += s.context_buffer.count + extra(s);
  ps.contexts.resize(total, m);
  ps.theta.resize(total, d);
  ps.rewards.resize(total);
  int row = 0;
  for (std::size_t o = 0; o < state.size(); ++o) {
    for (const ReplayBuffer* b : {&state[o].context_buffer, &state[o].component_buffer}) {
      const int n = b == &state[o].context_buffer ? b->count : extra(state[o]);
      ps.contexts.middleRows(row, n) = b->contexts.topRows(n);
      ps.theta.middleRows(row, n) = b->theta.topRows(n);
      ps.rewards.segment(row, n) = b->rewards.head(n);
      for (int j = 0; j < n; ++j) {
        ps.component.push_back(static_cast<int>(o));
        ps.in_region.push_back(b->in_region(j) != 0);
      }
      row += n;
    }
  }
  return ps;
}
}  // namespace

void SvslTrainer::PriorStep(IterationMetrics* metrics) {
  const auto t0 = Clock::now();
  if (!prior_objective_)
    prior_objective_ = std::make_unique<PriorObjective>(
        model_, frozen_prior_,
        CollectPriorSamples(state_, model_.context_dim(), parameter_dim_, config_.prior_component_samples),
        CollectPriorSamples(state_, model_.context_dim(), parameter_dim_, 0), config_.value_bandwidth,
        SvslCoefficients{config_.alpha, config_.beta, config_.use_responsibilities});
  const Eigen::VectorXd r = prior_objective_->Rewards(model_);
  StepOptions options = MakeStepOptions(config_, config_.epsilon_prior, config_.beta_w, false);
  // H(pi_new(o)) >= gamma H(pi_old(o)): the bound's offset h0 is 0 here (the components' bound uses its own).
  options.entropy_bound.enabled = config_.prior_entropy_gamma > 0;
  options.entropy_bound.gamma = config_.prior_entropy_gamma;
  options.entropy_bound.h0 = 0.0;
  const RepsStep step(options);
  StepResult<Categorical> res =
      step.Update(model_.prior(), r, config_.warm_start && warm_prior_.eta > 0 ? &warm_prior_ : nullptr);
  Log("prior", -1, res.summary);
  if (res.summary.accepted) {
    model_.SetPrior(res.distribution);
    warm_prior_ = res.summary.multipliers();
  } else {
    ++removed_rejected_;
  }
  metrics->mean_kl = res.summary.kl;
  metrics->mean_eta = res.summary.eta;
  const Eigen::VectorXd& rw = prior_objective_->samples().rewards;
  metrics->mean_reward = rw.mean();
  timings_.prior += Since(t0);
}

void SvslTrainer::Finish() {
  if (finished_) return;
  finished_ = true;
  if (!prior_started_ || model_.size() < 2) return;
  // Prune components whose weight fell below the threshold (keep at least the best one).
  const Eigen::VectorXd p = model_.prior().probabilities();
  for (int o = model_.size() - 1; o >= 0; --o) {
    if (model_.size() > 1 && p(o) < config_.prune_threshold) {
      std::ostringstream os;
      os << "pruned component " << o << " (pi(o) = " << p(o) << " < " << config_.prune_threshold << ")";
      deleted_.push_back(os.str());
      removed_rejected_ += state_[o].rejected;
      model_.Remove(o);
      state_.erase(state_.begin() + o);
      // Keep the frozen prior aligned with the remaining components (it is stored in checkpoints).
      Eigen::VectorXd lp(frozen_prior_.size() - 1);
      for (int i = 0, j = 0; i < frozen_prior_.size(); ++i)
        if (i != o) lp(j++) = frozen_prior_.log_probabilities()(i);
      frozen_prior_ = Categorical::FromLogits(lp);
    }
  }
  prior_objective_.reset();
}

IterationMetrics SvslTrainer::Step() {
  if (failed_)
    throw std::logic_error("SvslTrainer::Step(): an earlier Step() failed part-way through iteration " +
                           std::to_string(iteration_ + 1) + "; load the last checkpoint to continue");
  MOEPS_REQUIRE(!done(), "iteration", iteration_, "training is complete");
  failed_ = true;  // until the iteration completes: an exception leaves it set
  IterationMetrics m;
  const long add_iterations = static_cast<long>(config_.components) * config_.iterations_per_component;
  if (iteration_ < add_iterations) {
    const long i = iteration_ % config_.iterations_per_component + 1;
    if (i == 1) AddComponent();
    const int newest = model_.size() - 1;
    std::vector<int> which;
    if (i % config_.finetune_every == 0 && model_.size() > 1) {
      m.phase = "finetune";
      for (int o = 0; o < model_.size(); ++o) which.push_back(o);
    } else {
      m.phase = "add";
      which.push_back(newest);
      m.trained = newest;
    }
    const bool contexts_too = m.phase == "finetune" || i > config_.context_warmup;
    if (config_.context_step_first && contexts_too) UpdateContexts(which);
    UpdateComponents(which, &m);
    if (!config_.context_step_first && contexts_too) UpdateContexts(which);
    component_surrogates_.clear();
    double ce = 0;
    for (int o : which) ce += model_.context(o).Entropy();
    m.context_entropy = ce / which.size();
    if (i == config_.iterations_per_component) MaybeDeleteNewest();
  } else {
    m.phase = "prior";
    if (!prior_started_) StartPriorPhase();
    PriorStep(&m);
  }
  ++iteration_;
  if (done()) Finish();
  m.iteration = iteration_;
  m.components = model_.size();
  m.rejected_total = rejected_total();
  m.env_samples = env_samples_;
  failed_ = false;
  return m;
}

}  // namespace moeps
