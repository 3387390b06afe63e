#include "moeps/objectives/svsl/config.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "moeps/common/check.h"
#include "moeps/common/config_text.h"
#include "moeps/common/numbers.h"
#include "moeps/common/thread_pool.h"

namespace moeps {

namespace {

struct Entry {
  const char* key;
  std::function<std::string(const SvslConfig&)> get;
  std::function<void(SvslConfig&, const std::string&)> set;
};

[[noreturn]] void Bad(const std::string& key, const std::string& value, const std::string& rule) {
  throw std::invalid_argument(FieldMessage(key, QuoteValue(value), rule));
}

// The range every integer key is read into: inside its type (int, or the seed's 64 bits) and large enough
// for any real run, small enough that the products the trainer forms (components x iterations, buffer rows
// x dimensions) cannot overflow. Keys not listed take the int range. The finer rules (for example that
// components x iterations_per_component fits) are checked by ValidateMagnitudes.
struct IntRange {
  const char* key;
  long lo, hi;
};
constexpr long kIntMax = std::numeric_limits<int>::max();
constexpr IntRange kIntRanges[] = {
    {"components", 1, 100000},
    {"iterations_per_component", 1, 100000000},
    {"finetune_every", 1, kIntMax},
    {"prior_iterations", 0, 100000000},
    {"buffer_component", 0, 10000000},
    {"buffer_context", 0, 10000000},
    {"samples_component", 1, 10000000},
    {"samples_context", 1, 10000000},
    {"prior_component_samples", 0, 10000000},
    {"context_warmup", 0, kIntMax},
    {"threads", 1, 256},
    {"checkpoint_every", 0, kIntMax},
    {"seed", 0, std::numeric_limits<long>::max()},
};

long ParseLong(const std::string& key, const std::string& v) {
  long lo = std::numeric_limits<int>::min(), hi = kIntMax;
  for (const IntRange& r : kIntRanges)
    if (key == r.key) lo = r.lo, hi = r.hi;
  return ParseInteger<long>(key, v, lo, hi);
}

double ParseDouble(const std::string& key, const std::string& v) { return ::moeps::ParseDouble(key, v); }

bool ParseBool(const std::string& key, const std::string& v) {
  if (v == "true" || v == "1" || v == "on" || v == "yes") return true;
  if (v == "false" || v == "0" || v == "off" || v == "no") return false;
  Bad(key, v, "must be true or false");
}

// The shortest decimal that reads back as exactly x (0.3, not 0.29999999999999999): config files stay
// readable and still reproduce the run bit for bit.
std::string Num(double x) { return FormatDouble(x); }

// Lists of numbers: "a, b, c" (common/config_text.h).
std::string JoinNumbers(const std::vector<double>& v) { return JoinConfigNumbers(v); }
std::vector<double> SplitNumbers(const std::string& key, const std::string& text) {
  return SplitConfigNumbers(key, text);
}

template <typename E>
using EnumNames = std::vector<std::pair<E, const char*>>;

const EnumNames<SolverBackend>& SolverNames() {
  static const EnumNames<SolverBackend> n = {
      {SolverBackend::kExactNewton, "exact"}, {SolverBackend::kNlopt, "nlopt"}, {SolverBackend::kIpopt, "ipopt"}};
  return n;
}
const EnumNames<SurrogateFitterKind>& FitterNames() {
  static const EnumNames<SurrogateFitterKind> n = {{SurrogateFitterKind::kRidge, "ridge"},
                                                   {SurrogateFitterKind::kCeres, "ceres"}};
  return n;
}
const EnumNames<ContextStepSamples>& ContextStepSamplesNames() {
  static const EnumNames<ContextStepSamples> n = {{ContextStepSamples::kShared, "shared"},
                                                  {ContextStepSamples::kOwn, "own"}};
  return n;
}
const EnumNames<KlContexts>& KlContextsNames() {
  static const EnumNames<KlContexts> n = {{KlContexts::kBuffer, "buffer"}, {KlContexts::kFresh, "fresh"}};
  return n;
}

template <typename E>
std::string EnumName(const EnumNames<E>& names, E value) {
  for (const auto& p : names)
    if (p.first == value) return p.second;
  return "?";
}

template <typename E>
E ParseEnum(const std::string& key, const std::string& value, const EnumNames<E>& names) {
  std::string known;
  for (const auto& p : names) {
    if (value == p.second) return p.first;
    known += (known.empty() ? "" : ", ") + std::string(p.second);
  }
  Bad(key, value, "must be one of " + known);
}

// Not formatted: clang-format reads the #name at the start of a continuation line as a directive.
// clang-format off
#define MOEPS_INT(name)                                                                                   \
  Entry{#name, [](const SvslConfig& c) { return std::to_string(c.name); },                               \
        [](SvslConfig& c, const std::string& v) { c.name = static_cast<int>(ParseLong(#name, v)); }}
#define MOEPS_DBL(name)                                                                                   \
  Entry{#name, [](const SvslConfig& c) { return Num(c.name); },                                          \
        [](SvslConfig& c, const std::string& v) { c.name = ParseDouble(#name, v); }}
#define MOEPS_BOOL(name)                                                                                  \
  Entry{#name, [](const SvslConfig& c) { return std::string(c.name ? "true" : "false"); },               \
        [](SvslConfig& c, const std::string& v) { c.name = ParseBool(#name, v); }}
#define MOEPS_ENUM(name, names)                                                                           \
  Entry{#name, [](const SvslConfig& c) { return EnumName(names(), c.name); },                            \
        [](SvslConfig& c, const std::string& v) { c.name = ParseEnum(#name, v, names()); }}
#define MOEPS_STR(name)                                                                                   \
  Entry{#name, [](const SvslConfig& c) { return c.name; }, [](SvslConfig& c, const std::string& v) { c.name = v; }}
// clang-format on

const std::vector<Entry>& Entries() {
  static const std::vector<Entry> entries = {
      MOEPS_STR(preset),
      MOEPS_INT(components),
      MOEPS_INT(iterations_per_component),
      MOEPS_INT(finetune_every),
      MOEPS_INT(prior_iterations),
      MOEPS_DBL(prune_threshold),
      MOEPS_DBL(alpha),
      MOEPS_DBL(beta),
      MOEPS_DBL(beta_w),
      MOEPS_BOOL(use_responsibilities),
      MOEPS_DBL(epsilon_component),
      MOEPS_DBL(epsilon_context),
      MOEPS_DBL(epsilon_prior),
      MOEPS_BOOL(component_entropy_bound),
      MOEPS_DBL(entropy_bound_gamma),
      MOEPS_DBL(entropy_bound_h0),
      MOEPS_ENUM(solver, SolverNames),
      MOEPS_ENUM(fitter, FitterNames),
      MOEPS_INT(buffer_component),
      MOEPS_INT(buffer_context),
      MOEPS_INT(samples_component),
      MOEPS_INT(samples_context),
      MOEPS_DBL(value_bandwidth),
      MOEPS_INT(prior_component_samples),
      MOEPS_DBL(prior_entropy_gamma),
      MOEPS_ENUM(context_step_samples, ContextStepSamplesNames),
      MOEPS_BOOL(context_step_first),
      MOEPS_INT(context_warmup),
      MOEPS_ENUM(component_kl_contexts, KlContextsNames),
      MOEPS_DBL(component_stale_weight),
      MOEPS_BOOL(warm_start),
      MOEPS_BOOL(component_fit_in_box),
      MOEPS_BOOL(context_control_variate),
      MOEPS_DBL(init_context_mean_spread),
      MOEPS_DBL(init_context_std),
      MOEPS_DBL(init_expert_mean_std),
      MOEPS_DBL(init_expert_std),
      MOEPS_DBL(init_expert_std_first),
      Entry{"init_expert_variances", [](const SvslConfig& c) { return JoinNumbers(c.init_expert_variances); },
            [](SvslConfig& c, const std::string& v) {
              c.init_expert_variances = SplitNumbers("init_expert_variances", v);
            }},
      MOEPS_BOOL(delete_stuck),
      MOEPS_DBL(delete_margin),
  };
  return entries;
}

const Entry& Find(const std::string& key) {
  for (const Entry& e : Entries())
    if (key == e.key) return e;
  if (SvslRunSettings::IsKey(key))
    throw std::invalid_argument("config key '" + key +
                                "' is a run setting (SvslRunSettings), not a hyperparameter of SvslConfig");
  std::vector<std::string> known;
  for (const Entry& e : Entries()) known.emplace_back(e.key);
  ThrowUnknownConfigKey("SVSL", key, known);
}

// Finite values too large to mean anything, rejected here with the key that holds them instead of failing
// later inside a step with the name of an internal object ("rewards(0, 0) = inf"). Measured on
// planar-reacher-small with 2 components (bench/RESULTS.md, section "One I/O layer"): alpha = 1e308 overflowed
// the augmented rewards, beta = 1e300 the surrogate, init_context_std = 1e200 the task reward;
// epsilon_component = 1e300 / epsilon_context = 1e300 had every step rejected, 100 / 10 about half / a third,
// 1 and 3 none; alpha, beta = 1e6 and init_expert_std = 1e6 ran without a rejected step.
bool MagnitudesValid(const SvslConfig& c, std::string* why) {
  auto fail = [&](const std::string& key, const std::string& rule) {
    if (why) *why = FieldMessage(key, c.Get(key), rule);
    return false;
  };
  constexpr double kMaxKl = 10, kMaxWeight = 1e6, kMaxSpread = 1e6;
  const char* kl = "must be at most 10 (a KL bound in nats; the presets use 0.001 to 0.01, beyond 10 most steps fail)";
  if (c.epsilon_component > kMaxKl) return fail("epsilon_component", kl);
  if (c.epsilon_context > kMaxKl) return fail("epsilon_context", kl);
  if (c.epsilon_prior > kMaxKl) return fail("epsilon_prior", kl);
  const char* weight = "must be at most 1e6 (it weighs log densities against the task reward; larger values overflow)";
  if (c.alpha > kMaxWeight) return fail("alpha", weight);
  if (c.beta > kMaxWeight) return fail("beta", weight);
  if (c.beta_w > kMaxWeight) return fail("beta_w", weight);
  if (!(std::abs(c.entropy_bound_h0) <= 1e6))
    return fail("entropy_bound_h0", "must be in [-1e6, 1e6] (an entropy in nats)");
  const char* spread = "must be at most 1e6 (its square is a variance)";
  if (c.init_context_mean_spread > kMaxSpread) return fail("init_context_mean_spread", spread);
  if (c.init_context_std > kMaxSpread) return fail("init_context_std", spread);
  if (c.init_expert_mean_std > kMaxSpread) return fail("init_expert_mean_std", spread);
  if (c.init_expert_std > kMaxSpread) return fail("init_expert_std", spread);
  if (c.init_expert_std_first > kMaxSpread) return fail("init_expert_std_first", spread);
  if (c.init_expert_variances.size() > 100000)
    return fail("init_expert_variances", "must have at most 100000 entries (one per parameter)");
  for (double v : c.init_expert_variances)
    if (!(v > 0 && v <= kMaxSpread * kMaxSpread))
      return fail("init_expert_variances", "every entry must be in (0, 1e12] (a variance)");
  if (!(c.value_bandwidth >= 1e-12 && c.value_bandwidth <= 1e12))
    return fail("value_bandwidth", "must be in [1e-12, 1e12]");
  if (!(c.delete_margin <= 1e12)) return fail("delete_margin", "must be at most 1e12");
  // The schedule counts iterations in an int: components x iterations_per_component + prior_iterations.
  const long long total = static_cast<long long>(c.components) * c.iterations_per_component + c.prior_iterations;
  if (total > std::numeric_limits<int>::max())
    return fail("iterations_per_component", "components x iterations_per_component + prior_iterations = " +
                                                std::to_string(total) + " must be at most 2147483647");
  return true;
}

}  // namespace

SvslConfig SvslConfig::Preset(const std::string& name) {
  SvslConfig c;  // the defaults are the planar reacher's (paper Table 1)
  if (name == "planar-reacher") return c;
  if (name == "planar-reacher-reference") {  // same preset; the task variant differs only in its reward
    c.preset = name;
    return c;
  }
  if (name.rfind("reacher5-", 0) == 0) {
    // The MuJoCo 5-link reacher: SVSL App. C.4.1, Table 4 (alpha, beta, beta_w, N, K, H per reward);
    // reacher5-sparse (Di-SkilL's sparse reward, no SVSL table) takes the Eq. 17 row, the other last-step reward.
    // Not in the tables, our choices: buffers 1.5 x features of the 27-D (c, theta) quadratic (0 = automatic,
    // 609 and 9), 0.6 x the buffer fresh samples per component update (as 81 / 136 on the planar reacher).
    c.preset = name;
    c.buffer_component = 0;
    c.buffer_context = 0;
    c.samples_component = 365;
    c.samples_context = 5;
    c.finetune_every = 50;
    c.components = 40;
    c.prior_iterations = 100;
    // The wider start N(0, I), I: the planar reacher's narrower one measured mixed here (bench/RESULTS.md), so
    // not taken over.
    c.init_expert_mean_std = 1.0;
    c.init_expert_std = 1.0;
    if (name == "reacher5-svsl-eq15") {
      c.alpha = 1e-6, c.beta = 15, c.beta_w = 15, c.iterations_per_component = 250;
    } else if (name == "reacher5-svsl-eq16") {
      c.alpha = 0.01, c.beta = 1, c.beta_w = 2.5, c.iterations_per_component = 250;
    } else if (name == "reacher5-svsl" || name == "reacher5-sparse" || name == "reacher5-diskill") {
      c.alpha = 1, c.beta = 25, c.beta_w = 25, c.iterations_per_component = 800;
    } else {
      c.preset = "";
    }
    if (!c.preset.empty()) return c;
  }
  if (name == "table-tennis-4d") {
    // SVSL's 4-D table tennis: paper Table 1 (alpha 1e-5, beta = beta_w = 0.2, N = 50, K = 800, H = 50; the
    // public reference's run script trains K = 1000 iterations per component instead) and the reference's other
    // settings: KL bounds 0.01 / 0.01 / 0.5 (component / context / prior), buffers 1.5 x the features of the
    // quadratic surrogate (26-D (c, theta): 567; 4-D c: 22), 0.4 x those fresh samples per update (226 / 8),
    // 100 prior iterations, pruning below 1e-5, no deletion of stuck components.
    // Component initialisation: not in the paper. The reference's run script starts every expert at mean 0
    // (so T = 0 lies outside [0.1, 5]: the first samples are punished unsimulated) with covariance I, and draws
    // the context mean around the box centre with per-axis std (0.625, 0.75, 0.58, 0.75) and a context
    // covariance diag(0.32, 0.375, 0.29, 0.375); on our per-range knobs that is a mean spread of ~0.6 and a
    // context std of ~0.5 of the box's range per axis (0.47-0.57 there).
    c.preset = name;
    c.components = 50;
    c.iterations_per_component = 800;
    c.finetune_every = 50;
    c.prior_iterations = 100;
    c.prune_threshold = 1e-5;
    c.alpha = 1e-5;
    c.beta = 0.2;
    c.beta_w = 0.2;
    c.epsilon_component = 0.01;
    c.epsilon_context = 0.01;
    c.epsilon_prior = 0.5;
    c.buffer_component = 567;
    c.buffer_context = 22;
    c.samples_component = 226;
    c.samples_context = 8;
    c.delete_stuck = false;
    // The prior phase as the reference: each component buffer refilled with 567 fresh samples for the r_o
    // averages (planar and beer pong keep our 40; the measurement behind this is in bench/RESULTS.md) and
    // the default pi(o) entropy bound 0.99.
    c.prior_component_samples = 567;
    c.init_context_mean_spread = 0.6;
    c.init_context_std = 0.5;
    c.init_expert_mean_std = 0.0;
    c.init_expert_std = 1.0;
    return c;
  }
  if (name == "beerpong" || name == "beerpong-corrected") {
    // SVSL Table 1 (alpha, beta, beta_w, 70 components, K = 750, H = 50) and the public reference's beer-pong
    // run: KL bounds 0.01 / 0.005 / 0.01, component buffer 256 = 1.5 x the features of the 17-D (c, theta)
    // quadratic, 24 new component samples and 12 context samples per iteration, and its component start: mean
    // 0 (so the duration starts below its valid range and the first samples are punished, not simulated) and
    // variances 0.25 / 5 alternating over the seven joints of each basis row, 0.25 for the duration. Not
    // given there, our choices: the context buffer's automatic size (9), the context start and the prior
    // phase of the planar preset.
    c.preset = name;
    c.alpha = 1e-3, c.beta = 0.5, c.beta_w = 2.5;
    c.components = 70;
    c.iterations_per_component = 750;
    c.finetune_every = 50;
    c.epsilon_component = 0.01, c.epsilon_context = 0.005, c.epsilon_prior = 0.01;
    c.buffer_component = 256;
    c.buffer_context = 0;
    c.samples_component = 24;
    c.samples_context = 12;
    c.init_expert_mean_std = 0.0;
    const std::vector<double> row = {0.25, 5, 0.25, 5, 0.25, 5, 0.25};
    c.init_expert_variances = row;
    c.init_expert_variances.insert(c.init_expert_variances.end(), row.begin(), row.end());
    c.init_expert_variances.push_back(0.25);
    return c;
  }
  if (name == "planar-reacher-small") {
    // A short run for tests and the smoke check: 4 components of 150 iterations.
    c.preset = name;
    c.components = 4;
    c.iterations_per_component = 150;
    c.prior_iterations = 50;
    return c;
  }
  throw std::invalid_argument("preset = '" + name + "': unknown (known presets: " + JoinNames(PresetNames()) + ")");
}

std::vector<std::string> SvslConfig::PresetNames() {
  return {"planar-reacher", "planar-reacher-reference", "planar-reacher-small", "reacher5-sparse", "reacher5-diskill",
          "reacher5-svsl",  "reacher5-svsl-eq15",       "reacher5-svsl-eq16",   "beerpong",        "beerpong-corrected",
          "table-tennis-4d"};
}

void SvslConfig::Set(const std::string& key, const std::string& value) {
  if (key == "preset") {
    *this = Preset(value);
    return;
  }
  Find(key).set(*this, value);
}

std::string SvslConfig::Get(const std::string& key) const { return Find(key).get(*this); }

std::vector<std::string> SvslConfig::Keys() {
  std::vector<std::string> k;
  for (const Entry& e : Entries()) k.push_back(e.key);
  return k;
}

void SvslConfig::ApplyText(const std::string& text, const std::string& source, SvslRunSettings* run) {
  ApplyConfigText(text, source, [&](const std::string& key, const std::string& value) {
    if (run && SvslRunSettings::IsKey(key)) run->Set(key, value);
    else Set(key, value);
  });
}

std::string SvslConfig::Serialize() const {
  std::string out = "# moeps SVSL config (every key; apply with --config FILE)\n";
  for (const Entry& e : Entries()) out += std::string(e.key) + " = " + e.get(*this) + "\n";
  return out;
}

bool SvslConfig::IsValid(std::string* why) const {
  auto fail = [&](const std::string& key, const std::string& rule) {
    if (why) *why = FieldMessage(key, Get(key), rule);
    return false;
  };
  if (components < 1) return fail("components", "must be >= 1");
  if (iterations_per_component < 1) return fail("iterations_per_component", "must be >= 1");
  if (finetune_every < 1) return fail("finetune_every", "must be >= 1");
  if (prior_iterations < 0) return fail("prior_iterations", "must be >= 0");
  if (!(prune_threshold >= 0 && prune_threshold < 1)) return fail("prune_threshold", "must be in [0, 1)");
  if (!(alpha >= 0)) return fail("alpha", "must be >= 0");
  if (!(beta >= 0)) return fail("beta", "must be >= 0");
  if (!(beta_w >= 0)) return fail("beta_w", "must be >= 0");
  if (!(epsilon_component > 0)) return fail("epsilon_component", "must be > 0");
  if (!(epsilon_context > 0)) return fail("epsilon_context", "must be > 0");
  if (!(epsilon_prior > 0)) return fail("epsilon_prior", "must be > 0");
  if (!(entropy_bound_gamma > 0 && entropy_bound_gamma <= 1)) return fail("entropy_bound_gamma", "must be in (0, 1]");
  if (buffer_component < 0) return fail("buffer_component", "must be >= 0 (0 = 1.5 x features)");
  if (buffer_context < 0) return fail("buffer_context", "must be >= 0 (0 = 1.5 x features)");
  if (samples_component < 1) return fail("samples_component", "must be >= 1");
  if (samples_context < 1) return fail("samples_context", "must be >= 1");
  if (!(value_bandwidth > 0)) return fail("value_bandwidth", "must be > 0");
  if (!(init_context_mean_spread >= 0)) return fail("init_context_mean_spread", "must be >= 0");
  if (!(init_context_std > 0)) return fail("init_context_std", "must be > 0");
  if (!(init_expert_mean_std >= 0)) return fail("init_expert_mean_std", "must be >= 0");
  if (!(init_expert_std > 0)) return fail("init_expert_std", "must be > 0");
  if (!(init_expert_std_first >= 0)) return fail("init_expert_std_first", "must be >= 0 (0 = init_expert_std)");
  if (prior_component_samples < 0) return fail("prior_component_samples", "must be >= 0");
  if (!(prior_entropy_gamma >= 0 && prior_entropy_gamma < 1))
    return fail("prior_entropy_gamma", "must be in [0, 1) (0 = no entropy bound on the pi(o) step)");
  if (!(component_stale_weight > 0 && component_stale_weight <= 1))
    return fail("component_stale_weight", "must be in (0, 1]");
  if (context_warmup < 0) return fail("context_warmup", "must be >= 0");
  if (!(delete_margin >= 0)) return fail("delete_margin", "must be >= 0");
  return MagnitudesValid(*this, why);
}

std::vector<std::string> SvslConfig::DifferingKeys(const SvslConfig& other) const {
  std::vector<std::string> keys;
  for (const Entry& e : Entries())
    if (e.get(*this) != e.get(other)) keys.push_back(e.key);
  return keys;
}

// ---- run settings ----

std::vector<std::string> SvslRunSettings::Keys() { return {"seed", "threads", "checkpoint_every"}; }

bool SvslRunSettings::IsKey(const std::string& key) {
  return key == "seed" || key == "threads" || key == "checkpoint_every";
}

void SvslRunSettings::Set(const std::string& key, const std::string& value) {
  if (key == "seed") seed = ParseInteger<std::uint64_t>(key, value);
  else if (key == "threads") threads = ParseInteger<int>(key, value, 1, ThreadPool::kMaxThreads);
  else if (key == "checkpoint_every") checkpoint_every = ParseInteger<int>(key, value, 0);
  else throw std::invalid_argument("run setting '" + key + "' is unknown (known: seed, threads, checkpoint_every)");
}

std::string SvslRunSettings::Get(const std::string& key) const {
  if (key == "seed") return std::to_string(seed);
  if (key == "threads") return std::to_string(threads);
  if (key == "checkpoint_every") return std::to_string(checkpoint_every);
  throw std::invalid_argument("run setting '" + key + "' is unknown (known: seed, threads, checkpoint_every)");
}

std::string SvslRunSettings::Serialize() const {
  std::string out;
  for (const std::string& k : Keys()) out += k + " = " + Get(k) + "\n";
  return out;
}

bool SvslRunSettings::IsValid(std::string* why) const {
  auto fail = [&](const std::string& key, const std::string& rule) {
    if (why) *why = FieldMessage(key, Get(key), rule);
    return false;
  };
  if (threads < 1 || threads > ThreadPool::kMaxThreads)
    return fail("threads", "must be in [1, " + std::to_string(ThreadPool::kMaxThreads) + "]");
  if (checkpoint_every < 0) return fail("checkpoint_every", "must be >= 0");
  for (char ch : task)
    if (std::isspace(static_cast<unsigned char>(ch))) {
      if (why) *why = FieldMessage("task", "'" + task + "'", "must not contain white space");
      return false;
    }
  return true;
}

void SvslRunSettings::Validate() const {
  std::string why;
  if (!IsValid(&why)) throw std::invalid_argument("run settings: " + why);
}

void SvslConfig::Validate() const {
  std::string why;
  if (!IsValid(&why)) throw std::invalid_argument("config: " + why);
}

}  // namespace moeps
