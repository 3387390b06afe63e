// `moeps train` and `moeps eval`: wiring of a task, a config and the SVSL trainer; pictures through gnuplot.
#include "train.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "moeps/models/kernels.h"
#include "moeps/models/text_io.h"
#include "moeps/objectives/hireps_trainer.h"
#include "moeps/objectives/ladips_trainer.h"
#include "moeps/objectives/svsl/checkpoint.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/mpi_rollouts.h"
#include "moeps/render/offscreen.h"
#include "moeps/rollouts/beerpong.h"
#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/rollout_engine.h"
#include "moeps/rollouts/skill_eval.h"
#include "moeps/rollouts/task.h"
#include "moeps/rollouts/table_tennis.h"
#include "moeps/rollouts/test_set_eval.h"
#include "moeps/common/check.h"
#include "moeps/common/config_text.h"
#include "moeps/common/files.h"
#include "moeps/common/thread_pool.h"
#include "diskill.h"
#include "hireps.h"
#include "ladips.h"
#include "plots.h"
#include "run_util.h"

namespace moeps::cli {

volatile std::sig_atomic_t g_interrupted = 0;
namespace {
void OnSignal(int) { g_interrupted = 1; }
}  // namespace

void InstallStopSignals() {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGPIPE, SIG_IGN);  // a closed stdout must not kill a training run
}

bool FileExists(const std::string& p) { return std::ifstream(p).good(); }

double PeakMemoryMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // Linux: KiB
}

std::string TaskOfNewRun(const TrainOptions& a, std::string* config_text) {
  config_text->clear();
  std::string task_name = a.task;
  if (a.config.empty()) return task_name;
  RequireInputFile("--config", a.config);
  std::string named;
  WithExitCode(kExitBadInput, [&] {
    *config_text = ReadTextFile(a.config);
    ApplyConfigText(*config_text, a.config, [&](const std::string& key, const std::string& value) {
      if (key == "task") named = value;
    });
    return 0;
  });
  if (!named.empty()) {
    if (a.has_task && a.task != named)
      ThrowUsage("--task", "'" + a.task + "'", "the config '" + a.config + "' sets task = '" + named + "'");
    task_name = named;
  }
  return task_name;
}

std::string TruncateLog(const std::string& path, long last, const char* header) {
  const bool has_header = header != nullptr;
  if (!FileExists(path)) {
    WriteFileAtomically(path, has_header ? std::string(header) + "\n" : std::string());
    return "";
  }
  const std::string text = ReadTextFile(path);
  std::string out, kept;
  bool first = true;
  for (std::size_t pos = 0; pos < text.size();) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) break;  // torn last line
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    if (first && has_header) {
      out += line + "\n";
      first = false;
      continue;
    }
    first = false;
    char* end = nullptr;
    errno = 0;
    const long it = std::strtol(line.c_str(), &end, 10);
    const bool whole = end != line.c_str() && errno == 0 && (*end == ',' || *end == ' ');
    if (whole && it <= last) {
      out += line + "\n";
      kept = line;
    }
  }
  WriteFileAtomically(path, out);
  return kept;
}

double RowSeconds(const std::string& row) {
  const std::size_t comma = row.rfind(',');
  if (comma == std::string::npos) return 0.0;
  char* end = nullptr;
  const double s = std::strtod(row.c_str() + comma + 1, &end);
  return std::isfinite(s) && s >= 0 ? s : 0.0;
}

RunLogs OpenRunLogs(const std::string& dir, bool resume, long iteration, const char* csv_header) {
  RunLogs logs;
  logs.csv_path = dir + "/metrics.csv";
  logs.steps_path = dir + "/steps.log";
  if (resume) {
    logs.earlier_seconds = RowSeconds(TruncateLog(logs.csv_path, iteration, csv_header));
    TruncateLog(logs.steps_path, iteration, nullptr);
  } else {
    WriteFileAtomically(logs.csv_path, std::string(csv_header) + "\n");
    WriteFileAtomically(logs.steps_path, "");
  }
  logs.csv = std::fopen(logs.csv_path.c_str(), "a");
  logs.steps = std::fopen(logs.steps_path.c_str(), "a");
  if (!logs.csv || !logs.steps) {
    const std::string failed = logs.csv ? logs.steps_path : logs.csv_path;
    const std::string why = std::strerror(errno);
    if (logs.csv) std::fclose(logs.csv);
    if (logs.steps) std::fclose(logs.steps);
    throw std::runtime_error("cannot open '" + failed + "' for appending: " + why);
  }
  return logs;
}

std::string FormatSeconds(double s) {
  char buf[64];
  if (s < 120) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

void AppendLine(std::FILE* f, const std::string& path, const std::string& line) {
  if (std::fputs(line.c_str(), f) == EOF || std::fputc('\n', f) == EOF)
    throw std::runtime_error(path + ": cannot be written: " + std::strerror(errno));
}
void FlushLog(std::FILE* f, const std::string& path) {
  if (std::fflush(f) != 0 || std::ferror(f))
    throw std::runtime_error(path + ": cannot be written: " + std::strerror(errno));
}
void CloseLog(std::FILE* f, const std::string& path) {
  const bool bad = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || bad) throw std::runtime_error(path + ": cannot be written: " + std::strerror(errno));
}

bool CheckpointOrStop(long iteration, int every, std::FILE* csv, const std::string& csv_path, std::FILE* steps,
                      const std::string& steps_path, const std::function<void()>& save) {
  // The logs also reach the file at least once a second, so that a running run can be watched (tail, moeps
  // curves); lines past the last checkpoint are cut again by a --resume (TruncateLog).
  static auto last_flush = std::chrono::steady_clock::now();
  const auto now = std::chrono::steady_clock::now();
  const bool checkpoint = (every > 0 && iteration % every == 0) || g_interrupted;
  if (checkpoint || now - last_flush >= std::chrono::seconds(1)) {
    FlushLog(csv, csv_path);
    FlushLog(steps, steps_path);
    last_flush = now;
  }
  if (checkpoint) save();
  if (!g_interrupted) return false;
  CloseLog(csv, csv_path);
  CloseLog(steps, steps_path);
  std::fprintf(stderr, "\ninterrupted at iteration %ld; checkpoint written, continue with --resume\n", iteration);
  return true;
}

void CloseRunLogs(bool tty, std::FILE* csv, const std::string& csv_path, std::FILE* steps,
                  const std::string& steps_path) {
  if (tty) std::fprintf(stderr, "\n");
  CloseLog(csv, csv_path);
  CloseLog(steps, steps_path);
}

void PrintProgress(bool tty, const char* line) {
  if (tty) std::fprintf(stderr, "\r%s   ", line);
  else std::fprintf(stderr, "%s\n", line);
  std::fflush(stderr);
}

namespace {

SampleEvaluator MakeEvaluator(const Task& task, TrainRollouts* rollouts) {
  return [&task, rollouts](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, SampleEvaluation* out) {
    TaskOutcome o;
    rollouts->distributed.Evaluate(c, th, &o);
    out->reward = o.reward;
    out->simulated = o.simulated;
    out->success = task.Success(o);
    out->in_region = o.context_valid;  // the task's own region (a disk for the 5-link reacher), not just its box
  };
}

const char* kCsvHeader =
    "iteration,phase,components,trained,mean_reward,success_rate,mean_kl,mean_eta,expert_entropy,context_entropy,"
    "rejected_total,env_samples,test_reward,test_success,seconds";

// test: the row's test-set evaluation, or null for a row without one (empty cells).
std::string CsvRow(const IterationMetrics& m, const TestSetResult* test) {
  char tests[64] = ",";
  if (test) std::snprintf(tests, sizeof tests, "%.10g,%.6g", test->mean_reward, test->success_rate);
  char buf[640];
  std::snprintf(buf, sizeof buf, "%ld,%s,%d,%d,%.10g,%.6g,%.6g,%.6g,%.8g,%.8g,%ld,%ld,%s,%.4f", m.iteration,
                m.phase.c_str(), m.components, m.trained, m.mean_reward, m.success_rate, m.mean_kl, m.mean_eta,
                m.expert_entropy, m.context_entropy, m.rejected_total, m.env_samples, tests, m.seconds);
  return buf;
}

// The solver and fitter of a config must be in this build (exit 2 like --solver on the command line).
void RequireBackendsBuilt(const SvslConfig& c) {
  RequireSolverBuilt("solver", c.Get("solver"));
  RequireFitterBuilt("fitter", c.Get("fitter"));
}

// ------------------------------------------------------------------------------------------- table tennis
// The landing statistics of table-tennis draws. A draw executes the drawn component's mean at its context, so
// all draws of one component at one context are the same episode: every distinct (context, component) pair is
// replayed once (TableTennis::Replay, the task's own checks and episode) and counted with its number of draws.
struct TableTennisPairResult {
  bool simulated = false, unstable = false, hit = false, table_first = false, success = false;
  Eigen::Vector2d landing_xy = Eigen::Vector2d::Zero();
  double landing_distance = kTableTennisNoLanding;
  StrikeSide side = StrikeSide::kNone;
};

struct TableTennisLandings {
  long draws = 0, executed = 0, hits = 0, on_table = 0, opponent_half = 0, successes = 0;
  double landing_distance_sum = 0;  // over the draws that landed on the table
  // Strike sides among the distinct (context, component) pairs whose episode hit the ball.
  long pairs = 0, hitting_pairs = 0, forehand = 0, backhand = 0;
  long contexts = 0, contexts_with_both = 0;
  double hitting_components_sum = 0;  // distinct hitting components per context, summed over the contexts
  // Per table-landing pair: landing minus target, and its strike side (pictures).
  std::vector<Eigen::Vector2d> offsets;
  std::vector<StrikeSide> offset_sides;

  static double Rate(long k, long n) { return n > 0 ? static_cast<double>(k) / n : std::nan(""); }
  std::string Table() const {
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "table tennis, over the executed (simulated) draws:\n"
                  "  executed_draws          %6ld of %ld\n"
                  "  hit_rate                %10.4f\n"
                  "  table_rate              %10.4f\n"
                  "  opponent_half_rate      %10.4f\n"
                  "  mean_landing_distance   %10.4f  (draws landing on the table)\n"
                  "  strikes among the %ld hitting (context, component) pairs: forehand %ld, backhand %ld\n"
                  "  hitting_components_per_context %6.4f, contexts with both strikes %ld of %ld\n",
                  executed, draws, Rate(hits, executed), Rate(on_table, executed), Rate(opponent_half, executed),
                  on_table > 0 ? landing_distance_sum / on_table : std::nan(""), hitting_pairs, forehand, backhand,
                  contexts > 0 ? hitting_components_sum / contexts : std::nan(""), contexts_with_both, contexts);
    return buf;
  }
  nlohmann::ordered_json Json() const {
    auto number = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(); };
    return {{"draws", draws},
            {"executed_draws", executed},
            {"hit_rate", number(Rate(hits, executed))},
            {"table_rate", number(Rate(on_table, executed))},
            {"opponent_half_rate", number(Rate(opponent_half, executed))},
            {"mean_landing_distance", number(on_table > 0 ? landing_distance_sum / on_table : std::nan(""))},
            {"success_rate", number(Rate(successes, draws))},
            {"pairs", pairs},
            {"hitting_pairs", hitting_pairs},
            {"forehand_pairs", forehand},
            {"backhand_pairs", backhand},
            {"hitting_components_per_context", number(contexts > 0 ? hitting_components_sum / contexts : std::nan(""))},
            {"contexts", contexts},
            {"contexts_with_both_strikes", contexts_with_both}};
  }
};

// Replays rows (context, theta) of distinct pairs on `threads` threads; results in row order.
std::vector<TableTennisPairResult> ReplayPairs(const TableTennis& tt, const Eigen::MatrixXd& contexts,
                                               const Eigen::MatrixXd& theta, int threads) {
  std::vector<TableTennisPairResult> out(static_cast<std::size_t>(contexts.rows()));
  ThreadPool pool(std::max(1, std::min(threads, ThreadPool::kMaxThreads)));
  pool.ParallelFor(contexts.rows(), [&](std::int64_t i, int) {
    const TableTennisReplay rp = tt.Replay(contexts.row(i).transpose(), theta.row(i).transpose());
    TableTennisPairResult& r = out[static_cast<std::size_t>(i)];
    r.simulated = rp.simulated();
    r.unstable = rp.unstable;
    r.hit = !rp.unstable && rp.episode.hit;
    r.table_first = !rp.unstable && rp.episode.table_first;
    r.success = rp.success;
    r.landing_xy = rp.episode.landing_xy;
    r.landing_distance = rp.distance;
    r.side = rp.strike_side;
  });
  return out;
}

// The protocol's own draws (SkillEvalContexts, model.Act with Rng(seed) and component means), as
// EvaluateSkillLibrary makes them, scored by landing.
TableTennisLandings EvaluateLandings(const Mixture& model, const TableTennis& tt, const SkillEvalOptions& eo) {
  const Eigen::MatrixXd grid = SkillEvalContexts(tt, eo);
  const Eigen::Index n_ctx = grid.rows();
  const int draws = eo.draws;
  Eigen::MatrixXd contexts(n_ctx * draws, grid.cols());
  for (int k = 0; k < draws; ++k) contexts.middleRows(k * n_ctx, n_ctx) = grid;
  Rng rng(eo.seed);
  std::vector<int> comp;
  const Eigen::MatrixXd theta = model.Act(contexts, rng, /*use_mean=*/true, &comp);
  // The distinct pairs: per context, per component its draw count and first row.
  std::vector<Eigen::Index> pair_ctx, pair_row;
  std::vector<long> pair_count;
  for (Eigen::Index c = 0; c < n_ctx; ++c) {
    std::map<int, std::pair<long, Eigen::Index>> seen;
    for (int k = 0; k < draws; ++k) {
      const Eigen::Index r = k * n_ctx + c;
      auto it = seen.find(comp[r]);
      if (it == seen.end()) seen.emplace(comp[r], std::make_pair(1L, r));
      else ++it->second.first;
    }
    for (const auto& [o, cr] : seen) {
      pair_ctx.push_back(c);
      pair_row.push_back(cr.second);
      pair_count.push_back(cr.first);
    }
  }
  const Eigen::Index n_pairs = static_cast<Eigen::Index>(pair_row.size());
  Eigen::MatrixXd pc(n_pairs, grid.cols()), pt(n_pairs, theta.cols());
  for (Eigen::Index i = 0; i < n_pairs; ++i) {
    pc.row(i) = contexts.row(pair_row[i]);
    pt.row(i) = theta.row(pair_row[i]);
  }
  const std::vector<TableTennisPairResult> res = ReplayPairs(tt, pc, pt, eo.threads);
  TableTennisLandings L;
  L.draws = static_cast<long>(n_ctx) * draws;
  L.pairs = n_pairs;
  L.contexts = n_ctx;
  std::vector<int> fore(n_ctx, 0), back(n_ctx, 0);
  for (Eigen::Index i = 0; i < n_pairs; ++i) {
    const TableTennisPairResult& r = res[static_cast<std::size_t>(i)];
    const long n = pair_count[static_cast<std::size_t>(i)];
    if (r.simulated) L.executed += n;
    if (r.success) L.successes += n;
    if (!r.hit) continue;
    L.hits += n;
    ++L.hitting_pairs;
    if (r.side == StrikeSide::kForehand) ++L.forehand, ++fore[pair_ctx[i]];
    if (r.side == StrikeSide::kBackhand) ++L.backhand, ++back[pair_ctx[i]];
    if (!r.table_first) continue;
    L.on_table += n;
    L.landing_distance_sum += n * r.landing_distance;
    if (r.landing_xy.x() < 0) L.opponent_half += n;
    L.offsets.push_back(r.landing_xy - pc.row(i).head<2>().transpose());
    L.offset_sides.push_back(r.side);
  }
  for (Eigen::Index c = 0; c < n_ctx; ++c) {
    L.hitting_components_sum += fore[c] + back[c];
    L.contexts_with_both += fore[c] > 0 && back[c] > 0;
  }
  return L;
}

// Landing-point pictures of a table-tennis model: landing_points (four fixed targets, one colour each, 20 draws
// per target from the gating, the serve at (-0.7, 0)) and landing_offsets (landing minus target of every
// table landing among the evaluation's (context, component) pairs, coloured by strike side).
void DrawLandings(const Mixture& model, const TableTennis& tt, const SkillEvalOptions& eo, const TableTennisLandings& L,
                  const std::string& dir) {
  const std::vector<Eigen::Vector2d> targets = {{-0.45, -0.35}, {-0.45, 0.35}, {-0.95, -0.35}, {-0.95, 0.35}};
  const int per_target = 20;
  Eigen::MatrixXd c(per_target * static_cast<int>(targets.size()), 4);
  for (std::size_t t = 0; t < targets.size(); ++t)
    for (int k = 0; k < per_target; ++k) c.row(t * per_target + k) << targets[t].x(), targets[t].y(), -0.7, 0.0;
  Rng rng(eo.seed + 23);
  std::vector<int> comp;
  const Eigen::MatrixXd theta = model.Act(c, rng, /*use_mean=*/true, &comp);
  const std::vector<TableTennisPairResult> res = ReplayPairs(tt, c, theta, eo.threads);
  std::vector<std::pair<int, Eigen::Matrix2Xd>> groups;
  std::vector<std::pair<int, Eigen::Vector2d>> marks;
  int landed = 0;
  for (std::size_t t = 0; t < targets.size(); ++t) {
    std::vector<Eigen::Vector2d> pts;
    for (int k = 0; k < per_target; ++k) {
      const TableTennisPairResult& r = res[t * per_target + k];
      if (r.table_first) pts.push_back(r.landing_xy);
    }
    landed += static_cast<int>(pts.size());
    Eigen::Matrix2Xd m(2, static_cast<Eigen::Index>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = pts[i];
    groups.emplace_back(static_cast<int>(t), m);
    marks.emplace_back(static_cast<int>(t), targets[t]);
  }
  // The table top, its opponent's half and the targets' box (dashed).
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> boxes = {
      {Eigen::Vector2d(-1.37, -0.7625), Eigen::Vector2d(1.37, 0.7625)},
      {Eigen::Vector2d(-1.37, -0.7625), Eigen::Vector2d(0.0, 0.7625)},
      {tt.context_lower().head<2>(), tt.context_upper().head<2>()}};
  PlotScatter(dir + "/landing_points", groups, marks, boxes,
              "landing points, " + std::to_string(per_target) + " draws per target (cross), serve (-0.7, 0): " +
                  std::to_string(landed) + " of " + std::to_string(c.rows()) + " on the table",
              "x [m] (opponent's half x < 0)", "y [m]");
  if (!L.offsets.empty()) {
    std::vector<Eigen::Vector2d> fore, back;
    for (std::size_t i = 0; i < L.offsets.size(); ++i)
      (L.offset_sides[i] == StrikeSide::kBackhand ? back : fore).push_back(L.offsets[i]);
    auto matrix = [](const std::vector<Eigen::Vector2d>& v) {
      Eigen::Matrix2Xd m(2, static_cast<Eigen::Index>(v.size()));
      for (std::size_t i = 0; i < v.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = v[i];
      return m;
    };
    const double r = tt.success_distance();
    PlotScatter(dir + "/landing_offsets", {{0, matrix(fore)}, {1, matrix(back)}}, {{2, Eigen::Vector2d::Zero()}},
                {{Eigen::Vector2d(-r, -r), Eigen::Vector2d(r, r)}},
                "landing - target, per (context, component): " + std::to_string(fore.size()) + " forehand (blue), " +
                    std::to_string(back.size()) + " backhand (orange); box +-" + FormatDouble(r) + " m",
                "dx [m]", "dy [m]");
  }
}

}  // namespace

void RequireModelFitsTask(const Mixture& model, const Task& task, const std::string& model_path,
                          const std::string& task_name) {
  if (model.context_dim() != task.context_dim() || model.parameter_dim() != task.parameter_dim())
    throw ExitError(kExitBadInput, "--model = '" + ShortenPath(model_path) + "': a model with " +
                                       std::to_string(model.context_dim()) + "-D contexts and " +
                                       std::to_string(model.parameter_dim()) + "-D parameters does not fit --task = '" +
                                       task_name + "' (" + std::to_string(task.context_dim()) + "-D contexts, " +
                                       std::to_string(task.parameter_dim()) +
                                       "-D parameters): a model for another task?");
  if (model.size() < 1) throw ExitError(kExitBadInput, "--model = '" + ShortenPath(model_path) + "': has no component");
}

EvalResult EvaluateAndDraw(const Mixture& model, const Task& task, const SkillEvalOptions& eo, const std::string& dir,
                           bool pictures) {
  EvalResult result;
  result.report = EvaluateSkillLibrary(model, task, eo);
  const SkillEvalReport& rep = result.report;
  result.table = rep.Table();
  result.json = rep.Json();
  const auto* tt = dynamic_cast<const TableTennis*>(&task);
  if (tt) {
    // The landing statistics of the same draws, as one more object of the JSON line.
    const TableTennisLandings landings = EvaluateLandings(model, *tt, eo);
    result.table += landings.Table();
    MOEPS_REQUIRE(!result.json.empty() && result.json.back() == '}', "evaluation JSON", result.json,
                  "must be one object");
    result.json.pop_back();
    result.json +=
        ",\"table_tennis\":" + landings.Json().dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) +
        "}";
    if (pictures) DrawLandings(model, *tt, eo, landings, dir);
  }
  if (!pictures) return result;
  if (task.context_dim() == 2) {
    std::vector<Eigen::Vector2d> means;
    std::vector<Eigen::Matrix2d> covs;
    std::vector<double> weights;
    const Eigen::VectorXd p = model.prior().probabilities();
    for (int o = 0; o < model.size(); ++o) {
      means.push_back(model.context(o).mean());
      covs.push_back(model.context(o).covariance());
      weights.push_back(p(o));
    }
    PlotContextCoverage(dir + "/context_coverage", task.context_lower(), task.context_upper(), means, covs, weights);
    PlotSuccessHeatmap(dir + "/success_heatmap", rep.xs, rep.ys, rep.success_grid,
                       "success rate (" + task.SuccessDescription() + "), per context");
  }
  if (const auto* bp = dynamic_cast<const Beerpong*>(&task)) {
    // The ball's height over time for 20 draws from the gating at one cup position (SVSL Fig. 2g), each the
    // drawn component's mean; different components may throw differently (straight in, one bounce, ...).
    const Eigen::Vector2d cup(0.0, -1.7);
    Eigen::MatrixXd c(20, 2);
    c.rowwise() = cup.transpose();
    std::vector<int> comp;
    Rng rng(eo.seed + 19);
    const Eigen::MatrixXd theta = model.Act(c, rng, true, &comp);
    std::vector<std::tuple<int, std::vector<double>, std::vector<double>>> series;
    int in_cup = 0;
    for (int i = 0; i < c.rows(); ++i) {
      const Beerpong::Trace tr = bp->Replay(cup, theta.row(i).transpose());
      if (tr.time.empty()) continue;  // a draw rejected before simulation
      in_cup += tr.success ? 1 : 0;
      std::vector<double> z;
      for (const Eigen::Vector3d& b : tr.ball) z.push_back(b.z());
      series.emplace_back(comp[i], tr.time, z);
    }
    if (!series.empty())
      PlotSeries(dir + "/ball_heights", series,
                 "ball height, 20 draws at the cup position (0, -1.7), one colour per component; " +
                     std::to_string(in_cup) + " in the cup",
                 "time [s]", "ball z [m]");
    // The distinct ball paths of the successful throws at twelve cup positions, 100 draws each (App. C.2.1).
    const std::vector<BallPathsAtContext> paths =
        BeerpongBallPaths(model, *bp, BallPathContexts(*bp), 100, eo.seed + 23);
    nlohmann::ordered_json pj = nlohmann::ordered_json::array();
    int several = 0;
    std::printf("ball paths of the successful draws (100 draws per cup position, component means):\n");
    for (const BallPathsAtContext& p : paths) {
      nlohmann::ordered_json e;
      e["context"] = {p.context[0], p.context[1]};
      e["draws"] = p.draws;
      e["successes"] = p.successes;
      e["components"] = p.components;
      nlohmann::ordered_json counts = nlohmann::ordered_json::object();
      std::string line;
      for (const auto& [name, n] : p.paths) {
        counts[name] = n;
        line += (line.empty() ? "" : ", ") + name + " " + std::to_string(n);
      }
      e["paths"] = counts;
      pj.push_back(e);
      several += p.paths.size() > 1 ? 1 : 0;
      std::printf("  (%6.3f, %6.3f): %3d successes from %2d components: %s\n", p.context[0], p.context[1], p.successes,
                  p.components, line.empty() ? "-" : line.c_str());
    }
    std::printf("  %d of %zu cup positions show more than one ball path\n", several, paths.size());
    nlohmann::ordered_json doc;
    doc["protocol"] =
        "per cup position 100 components drawn from pi(o|c), each executing its mean; successful draws "
        "grouped by the ball's contacts in flight (table, wall) before it reaches the cup floor";
    doc["positions_with_several_paths"] = several;
    doc["positions"] = pj;
    WriteFileAtomically(dir + "/ball_paths.json",
                        doc.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
  }
  if (const auto* reacher = dynamic_cast<const PlanarReacher*>(&task)) {
    // Six contexts over the box (as in the paper's Fig. 1a); per context the mean posture of every component
    // drawn in 100 draws from the gating.
    const std::vector<Eigen::Vector2d> targets = {{5.0, -4.5}, {6.5, -4.5}, {5.0, 0.0},
                                                  {6.5, 0.0},  {5.0, 4.5},  {6.5, 4.5}};
    std::vector<std::vector<std::pair<int, Eigen::Matrix2Xd>>> postures;
    Rng rng(eo.seed + 17);
    for (const Eigen::Vector2d& t : targets) {
      Eigen::MatrixXd c(100, 2);
      c.rowwise() = t.transpose();
      std::vector<int> comp;
      model.Act(c, rng, true, &comp);
      std::set<int> distinct(comp.begin(), comp.end());
      std::vector<std::pair<int, Eigen::Matrix2Xd>> ps;
      for (int o : distinct) {
        const Eigen::VectorXd theta = model.expert(o).gain() * t + model.expert(o).offset();
        ps.emplace_back(o, reacher->JointPositions(theta));
      }
      postures.push_back(std::move(ps));
    }
    PlotReacherPostures(dir + "/postures", PlanarReacher::Obstacles(), targets, postures);
  }
  return result;
}

int CmdTrain(const TrainOptions& a) {
  // Under mpirun every rank runs this; rank 0 trains, the others serve its rollouts (a no-op without mpirun).
  // The command line was validated before (the same on every rank), --threads among it: no thread starts for
  // an absurd value.
  // Di-SkilL and BBRL (diskill.cc): by --method, or by the checkpoint a resume without --method continues.
  // HiREPS (hireps.cc) likewise.
  // The one check of a resumed run's checkpoint, for every method: bad input (exit 3) before a method is picked by it.
  if (a.resume) RequireResumableRun(a.out);
  // One named path, not a temporary per test: clang 14 (the ASan build) left the temporary of the task test
  // below undestroyed when CheckpointTask threw out of the conditional expression (a 31-byte leak reported).
  const std::string ckpt = a.out + "/checkpoint.txt";
  if (a.method == "hireps" || (a.resume && !a.has_method && IsHirepsCheckpointFile(ckpt))) return CmdTrainHireps(a);
  if (a.resume && a.has_method && a.method != "hireps" && IsHirepsCheckpointFile(ckpt))
    ThrowUsage("--method", "'" + a.method + "'", "the run in '" + a.out + "' trains with hireps");
  // LaDiPS, reconstructed (ladips.cc), likewise.
  if (a.method == "ladips" || (a.resume && !a.has_method && IsLadipsCheckpointFile(ckpt))) return CmdTrainLadips(a);
  if (a.resume && a.has_method && a.method != "ladips" && IsLadipsCheckpointFile(ckpt))
    ThrowUsage("--method", "'" + a.method + "'", "the run in '" + a.out + "' trains with ladips");
  if (a.method != "svsl" || (a.resume && !a.has_method && IsDiskillCheckpointFile(ckpt))) return CmdTrainDiskill(a);
  const mpi::Session mpi_session;
  // A resume without --task trains on the task its checkpoint names.
  std::string task_name = a.task;
  if (a.resume && !a.has_task && FileExists(ckpt))
    task_name = WithExitCode(kExitBadInput, [&] { return SvslTrainer::CheckpointTask(ckpt); });
  const std::unique_ptr<Task> task = WithExitCode(kExitUsage, [&] { return MakeTask(task_name); });
  // Before any check only rank 0 makes: from here on an exception on rank 0 releases the servers (Stop()).
  TrainRollouts rollouts(*task, a.threads);
  if (mpi::Rank() > 0) {
    std::signal(SIGINT, SIG_IGN);  // a server ends when rank 0 stops it (rank 0 checkpoints on SIGINT/SIGTERM)
    std::signal(SIGTERM, SIG_IGN);
    rollouts.distributed.Serve();
    return 0;
  }
  if (mpi::Size() > 1) std::printf("rollouts: %d MPI ranks x %d threads\n", mpi::Size(), rollouts.engine->threads());
  const std::string& dir = a.out;
  const bool resume = a.resume;
  const SampleEvaluator evaluator = MakeEvaluator(*task, &rollouts);

  // Bad input data (exit 3) first, before anything is written.
  std::unique_ptr<SvslTrainer> trainer;
  std::vector<std::string> amended;  // prior-phase keys changed by this resume, for stderr and the step log
  if (resume) {
    trainer = WithExitCode(kExitBadInput, [&] {
      return std::make_unique<SvslTrainer>(SvslTrainer::LoadCheckpoint(
          ckpt, task_name, task->context_lower(), task->context_upper(), task->parameter_dim(), evaluator));
    });
    RequireBackendsBuilt(trainer->config());
    // The settings a resume may change (results do not depend on them; SvslRunSettings).
    WithExitCode(kExitUsage, [&] {
      if (a.has_threads) trainer->set_threads(a.threads);
      if (a.has_checkpoint_every) trainer->set_checkpoint_every(a.checkpoint_every);
      // The prior phase's keys of a run that has not reached it (ValidateTrain let no other key through).
      for (const auto& kv : a.sets) {
        const std::string before = trainer->config().Get(kv.first);
        trainer->SetPriorPhaseKey(kv.first, kv.second);
        amended.push_back(kv.first + " = " + trainer->config().Get(kv.first) + " (was " + before + ")");
      }
    });
  } else {
    if (FileExists(ckpt))
      ThrowUsage("--out", "'" + dir + "'",
                 "already holds a run (checkpoint.txt); use --resume to continue it or choose another directory");
    SvslConfig config = SvslConfig::Preset(a.preset.empty() ? task_name : a.preset);
    SvslRunSettings run;
    run.task = task_name;
    if (!a.config.empty()) {
      RequireInputFile("--config", a.config);
      WithExitCode(kExitBadInput, [&] {
        config.ApplyText(ReadTextFile(a.config), a.config, &run);
        config.Validate();
        run.Validate();
      });
    }
    WithExitCode(kExitUsage, [&] {
      for (const auto& kv : a.sets) {
        if (SvslRunSettings::IsKey(kv.first)) run.Set(kv.first, kv.second);
        else config.Set(kv.first, kv.second);
      }
      if (a.has_seed) run.Set("seed", std::to_string(a.seed));
      if (a.has_threads) run.Set("threads", std::to_string(a.threads));
      if (a.has_checkpoint_every) run.Set("checkpoint_every", std::to_string(a.checkpoint_every));
      config.Validate();
      run.Validate();
    });
    RequireBackendsBuilt(config);
    trainer = std::make_unique<SvslTrainer>(config, task->context_lower(), task->context_upper(), task->parameter_dim(),
                                            evaluator, run);
  }
  MakeDirectories(dir);
  if (resume)
    std::fprintf(stderr, "resuming %s at iteration %ld of %ld\n", dir.c_str(), trainer->iteration(),
                 trainer->total_iterations());
  rollouts.SetThreads(trainer->run_settings().threads);
  WriteFileAtomically(dir + "/config.txt", trainer->config().Serialize() + trainer->run_settings().Serialize());
  // earlier_seconds: training time of the sessions before this one (the wall clock is not in the checkpoint,
  // which stays a function of the seed alone).
  const RunLogs logs = OpenRunLogs(dir, resume, trainer->iteration(), kCsvHeader);
  const double earlier_seconds = logs.earlier_seconds;
  const std::string &csv_path = logs.csv_path, &steps_path = logs.steps_path;
  std::FILE* const csv = logs.csv;
  std::FILE* const steps = logs.steps;
  trainer->set_step_log([steps, &steps_path](const std::string& line) { AppendLine(steps, steps_path, line); });
  for (const std::string& line : amended) {
    std::fprintf(stderr, "changed on resume, before the prior phase: %s\n", line.c_str());
    // The line starts with the iteration, so later resumes keep it.
    AppendLine(steps, steps_path, std::to_string(trainer->iteration()) + " resume: " + line);
  }

  InstallStopSignals();
  const bool tty = isatty(fileno(stderr)) && !a.quiet;
  const long total = trainer->total_iterations();
  const long start_it = trainer->iteration();
  const int every = trainer->run_settings().checkpoint_every;
  const auto t0 = std::chrono::steady_clock::now();
  double last_print = -1;
  double run_seconds = 0;  // training time this session (wall clock without the test-set evaluations)
  // The test-set evaluation (--eval-every): its cost is kept out of the training time (summary.json
  // seconds_test_eval). Its episodes run on the training's rollout engine; their unstable count is kept apart.
  const int eval_every = a.eval_every;
  const Eigen::MatrixXd test_contexts =
      DrawTestContexts(*task, kTestContexts, kTestContextSeed + trainer->run_settings().seed);
  const BatchEvaluate test_evaluate = [&rollouts](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, TaskOutcome* o) {
    rollouts.distributed.Evaluate(c, th, o);
  };
  double test_seconds = 0;
  long test_unstable = 0, test_evaluations = 0;
  TestSetResult last_test;
  IterationMetrics m;
  while (!trainer->done()) {
    m = trainer->Step();
    TestSetResult test;
    const bool evaluate_now = eval_every > 0 && (trainer->iteration() % eval_every == 0 || trainer->done());
    if (evaluate_now) {
      const auto e0 = std::chrono::steady_clock::now();
      test = EvaluateOnTestSet(trainer->model(), *task, test_contexts, kTestDrawSeed + trainer->run_settings().seed,
                               test_evaluate);
      test_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - e0).count();
      test_unstable += test.unstable;
      ++test_evaluations;
      last_test = test;
    }
    run_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - test_seconds;
    m.seconds = earlier_seconds + run_seconds;  // cumulative over sessions
    AppendLine(csv, csv_path, CsvRow(m, evaluate_now ? &test : nullptr));
    const long done_now = trainer->iteration() - start_it;
    const double eta = done_now > 0 ? run_seconds / done_now * (total - trainer->iteration()) : 0;
    if (tty ? run_seconds - last_print > 0.25 || trainer->done()
            : (trainer->iteration() % std::max<long>(1, total / 20) == 0)) {
      last_print = run_seconds;
      char line[256];
      std::snprintf(line, sizeof line,
                    "[%6ld/%ld] %-8s components %3d  reward %9.3f  success %5.2f  rejected %ld  ETA %s", m.iteration,
                    total, m.phase.c_str(), m.components, m.mean_reward, m.success_rate, m.rejected_total,
                    FormatSeconds(eta).c_str());
      PrintProgress(tty, line);
    }
    if (CheckpointOrStop(trainer->iteration(), every, csv, csv_path, steps, steps_path,
                         [&] { trainer->SaveCheckpoint(ckpt); }))
      return kExitInterrupted;
  }
  CloseRunLogs(tty, csv, csv_path, steps, steps_path);
  trainer->SaveCheckpoint(ckpt);
  trainer->model().Save(dir + "/model.txt");

  const TrainerTimings& t = trainer->timings();
  std::printf(
      "trained %d components in %ld iterations (%.1f s this session, %.1f s in all), %ld environment "
      "samples, %ld rejected steps, peak memory %.0f MB\n",
      trainer->model().size(), total, run_seconds, earlier_seconds + run_seconds, trainer->env_samples(),
      trainer->rejected_total(), PeakMemoryMb());
  if (test_evaluations > 0)
    std::printf(
        "test-set evaluation: %ld times on %d fixed contexts, %.2f s this session (beside the training "
        "time above); last: reward %.4f, success %.3f\n",
        test_evaluations, kTestContexts, test_seconds, last_test.mean_reward, last_test.success_rate);
  // Episodes a simulated task ended for an unstable simulation (punished, never a non-finite reward).
  const long unstable = static_cast<long>(rollouts.distributed.counters().unstable) - test_unstable;
  if (unstable > 0)
    std::printf("%ld episodes this session ended by an unstable simulation (punished by the task)\n", unstable);
  std::printf(
      "time this session: sampling %.2f s, evaluation %.2f s, responsibilities %.2f s, fits %.2f s, "
      "duals %.2f s, updates %.2f s, prior %.2f s\n",
      t.sampling, t.evaluation, t.responsibilities, t.fit, t.dual, t.update, t.prior);
  {
    // Deleted and pruned components: all into removed.txt, the first few on the screen.
    const std::vector<std::string> removed = trainer->deleted_log();
    std::string text;
    for (const std::string& d : removed) text += d + "\n";
    if (!removed.empty()) WriteFileAtomically(dir + "/removed.txt", text);
    for (std::size_t i = 0; i < removed.size() && i < 3; ++i) std::printf("  %s\n", removed[i].c_str());
    if (removed.size() > 3)
      std::printf("  ... %zu components removed in all (list in %s/removed.txt)\n", removed.size(), dir.c_str());
  }

  // Components whose context distribution lives outside the task's box: they cover no valid context (a new
  // component's context step can follow its random expert out of the box; bench/RESULTS.md, the SVSL planar-reacher section). Reported,
  // not removed: the prior phase already gives them almost no weight.
  int outside = 0;
  for (int o = 0; o < trainer->model().size(); ++o) {
    const Eigen::VectorXd& mu = trainer->model().context(o).mean();
    if (task->InContextBox(mu)) continue;
    ++outside;
    std::ostringstream os;
    os << "  component " << o << ": context mean (";
    for (Eigen::Index i = 0; i < mu.size(); ++i) os << (i ? ", " : "") << mu(i);
    os << ") lies outside the task's context box, pi(o) = " << trainer->model().prior().probabilities()(o);
    std::printf("%s\n", os.str().c_str());
  }

  SkillEvalOptions eo;
  eo.grid = a.eval_grid;
  eo.draws = a.eval_draws;
  eo.seed = trainer->run_settings().seed;
  eo.threads = trainer->run_settings().threads;
  const EvalResult ev = EvaluateAndDraw(trainer->model(), *task, eo, dir, !a.no_pictures);
  std::printf("evaluation (grid %d x %d, %d draws per context, component means):\n%s", eo.grid, eo.grid, eo.draws,
              ev.table.c_str());
  WriteFileAtomically(dir + "/eval.json", ev.json + "\n");
  if (!a.no_pictures) PlotTrainingCurve(dir + "/learning_curve", dir + "/metrics.csv", "env_samples");
  nlohmann::ordered_json eval_js = nlohmann::ordered_json::parse(ev.json, nullptr, false);
  if (eval_js.is_discarded()) {
    std::fprintf(stderr, "moeps: the evaluation's JSON is not valid JSON; summary.json has \"eval\": null\n");
    eval_js = nullptr;
  }
  const nlohmann::ordered_json js = {{"task", task_name},
                                     {"iterations", total},
                                     {"components", trainer->model().size()},
                                     {"env_samples", trainer->env_samples()},
                                     {"rejected_steps", trainer->rejected_total()},
                                     {"unstable_episodes_this_session", unstable},
                                     {"components_outside_box", outside},
                                     {"seconds", earlier_seconds + run_seconds},
                                     {"seconds_this_session", run_seconds},
                                     {"resumed_from", start_it},
                                     {"peak_memory_mb", PeakMemoryMb()},
                                     {"kernels", kernels::IsaName(kernels::ActiveIsa())},
                                     {"seconds_sampling", t.sampling},
                                     {"seconds_evaluation", t.evaluation},
                                     {"seconds_responsibilities", t.responsibilities},
                                     {"responsibility_densities_computed", t.densities_computed},
                                     {"responsibility_densities_requested", t.densities_requested},
                                     {"seconds_fit", t.fit},
                                     {"seconds_dual", t.dual},
                                     {"seconds_update", t.update},
                                     {"seconds_prior", t.prior},
                                     {"seconds_test_eval", test_seconds},
                                     {"test_evaluations_this_session", test_evaluations},
                                     {"eval_every", eval_every},
                                     {"eval", eval_js}};
  WriteFileAtomically(dir + "/summary.json",
                      js.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
  std::printf(
      "results in %s/: model.txt, metrics.csv, steps.log, eval.json, summary.json, config.txt, "
      "checkpoint.txt, pictures (*.png, *.svg)\n",
      dir.c_str());
  return 0;
}

namespace {

// "HiREPS" or "LaDiPS" when `path` is such a run's checkpoint, or a file in a run directory whose config.txt is
// such a run's; else empty.
std::string BaselineRunOf(const std::string& path) {
  if (IsHirepsCheckpointFile(path)) return "HiREPS";
  if (IsLadipsCheckpointFile(path)) return "LaDiPS";
  const std::size_t slash = path.find_last_of('/');
  std::ifstream config((slash == std::string::npos ? std::string(".") : path.substr(0, slash)) + "/config.txt");
  std::string first;
  std::getline(config, first);
  if (first == HirepsConfig::kHeader) return "HiREPS";
  if (first == LadipsConfig::kHeader) return "LaDiPS";
  return "";
}

// The mixture a model file or a run's checkpoint holds (SVSL, HiREPS or LaDiPS; exit 3 on a bad file): a
// checkpoint gives the model as it stands at its iteration, after the checkpoint's integrity check.
Mixture LoadMixtureModel(const std::string& path, const Task& task, const std::string& task_name) {
  Mixture model;
  std::string first_line;
  {
    std::ifstream f(path);
    std::getline(f, first_line);
  }
  if (IsHirepsCheckpointFile(path)) {
    model = WithExitCode(kExitBadInput, [&] { return LoadHirepsCheckpointModel(path, task); });
  } else if (IsLadipsCheckpointFile(path)) {
    model = WithExitCode(kExitBadInput, [&] { return LoadLadipsCheckpointModel(path, task); });
  } else if (first_line.rfind(kSvslCheckpointMagic, 0) == 0) {
    // The evaluator is never called: the trainer is only read.
    const SampleEvaluator unused = [](const Eigen::MatrixXd&, const Eigen::MatrixXd&, SampleEvaluation*) {
      throw std::logic_error("a checkpoint's trainer must not sample here");
    };
    const SvslTrainer trainer = WithExitCode(kExitBadInput, [&] {
      return SvslTrainer::LoadCheckpoint(path, task_name, task.context_lower(), task.context_upper(),
                                         task.parameter_dim(), unused);
    });
    model = trainer.model();
    std::printf("model of the checkpoint at iteration %ld of %ld (%d components%s)\n", trainer.iteration(),
                trainer.total_iterations(), model.size(),
                trainer.done() ? "" : "; an unfinished run: the prior pi(o) is still the uniform one of training");
  } else {
    model = WithExitCode(kExitBadInput, [&] { return Mixture::Load(path); });
  }
  RequireModelFitsTask(model, task, path, task_name);
  return model;
}

}  // namespace

int CmdEval(const EvalOptions& a) {
  RequireInputFile("--model", a.model);
  if (IsDeepMixtureFile(a.model) || IsDiskillCheckpointFile(a.model)) {
    if (a.has_grid_or_draws || a.exclude_last)
      ThrowUsage(a.exclude_last ? "--exclude-last" : "--grid/--draws", "(given)",
                 "a Di-SkilL/BBRL model is evaluated on --contexts contexts from the task's context distribution");
    return CmdEvalDiskill(a);
  }
  if (a.has_contexts)
    ThrowUsage("--contexts", std::to_string(a.contexts), "is for Di-SkilL/BBRL models; an SVSL model takes --grid");
  const std::unique_ptr<Task> task = WithExitCode(kExitUsage, [&] { return MakeTask(a.task); });
  if (a.exclude_last) {
    const std::string baseline = BaselineRunOf(a.model);
    if (!baseline.empty())
      ThrowUsage("--exclude-last", "(given)",
                 "the model is a " + baseline +
                     " run's: all its options train from the start, none is a newest one still in training "
                     "(SVSL's protocol leaves out the component it added last)");
  }
  Mixture model = LoadMixtureModel(a.model, *task, a.task);
  if (a.exclude_last) {
    if (model.size() < 2)
      throw ExitError(kExitBadInput, "--exclude-last: the model '" + ShortenPath(a.model) + "' has " +
                                         std::to_string(model.size()) + " component; nothing would be left");
    model.Remove(model.size() - 1);  // the prior is renormalised over the rest
    std::printf("the newest component (%d) left out: %d components evaluated\n", model.size(), model.size());
  }
  SkillEvalOptions eo;
  eo.grid = a.grid;
  eo.draws = a.draws;
  eo.seed = static_cast<std::uint64_t>(a.seed);
  eo.threads = a.threads;
  const bool pictures = !a.out.empty();
  if (pictures) MakeDirectories(a.out);
  const EvalResult ev = EvaluateAndDraw(model, *task, eo, pictures ? a.out : ".", pictures);
  std::printf("%s", ev.table.c_str());
  if (!a.json.empty()) WriteFileAtomically(a.json, ev.json + "\n");
  return 0;
}

namespace {

// replay.json's first fields, the same for every task: what was replayed.
nlohmann::ordered_json ReplayHeader(const ReplayOptions& a, const std::vector<double>& values, int o,
                                    const Eigen::VectorXd& theta) {
  nlohmann::ordered_json js;
  js["task"] = a.task;
  js["model"] = a.model;
  js["context"] = values;
  js["component"] = o;
  js["component_drawn"] = a.component < 0;
  js["theta"] = std::vector<double>(theta.data(), theta.data() + theta.size());
  return js;
}

using Series = std::vector<std::tuple<int, std::vector<double>, std::vector<double>>>;

// `moeps replay` for a table-tennis task: one row through TableTennis::Replay (the task's checks, then the
// episode with its trace).
int ReplayTableTennis(const ReplayOptions& a, const TableTennis& tt, const std::vector<double>& values,
                      const Eigen::VectorXd& c, const Eigen::VectorXd& theta, int o) {
  MakeDirectories(a.out);
  const TableTennisReplay rp = tt.Replay(c, theta);
  const TableTennisEpisode& ep = rp.episode;
  const Eigen::MatrixXd& tr = rp.trace;
  const double dt = TableTennis::kTimestep;
  std::ostringstream csv;
  csv << "t,q1,q2,q3,q4,q5,q6,q7,ball_x,ball_y,ball_z,paddle_x,paddle_y,paddle_z\n";
  for (Eigen::Index k = 0; k < tr.rows(); ++k) {
    csv << FormatDouble(k * dt);
    for (Eigen::Index j = 0; j < tr.cols(); ++j) csv << ',' << FormatDouble(tr(k, j));
    csv << '\n';
  }
  WriteFileAtomically(a.out + "/trajectory.csv", csv.str());
  const bool simulated = rp.simulated();
  nlohmann::ordered_json js = ReplayHeader(a, values, o, theta);
  js["simulated"] = simulated;
  js["rejected_by"] = simulated ? nlohmann::ordered_json() : nlohmann::ordered_json(TableTennisCheckName(rp.check));
  js["steps"] = ep.steps;
  js["reward"] = rp.reward;
  js["success"] = rp.success;
  js["hit"] = ep.hit;
  js["hit_step"] = ep.hit_step;
  js["hit_distance"] = simulated ? nlohmann::ordered_json(ep.hit_distance) : nlohmann::ordered_json();
  js["table_first"] = ep.table_first;
  js["floor_first"] = ep.floor_first;
  js["landing_step"] = ep.landing_step;
  js["landing_xy"] =
      ep.table_first ? nlohmann::ordered_json({ep.landing_xy.x(), ep.landing_xy.y()}) : nlohmann::ordered_json();
  js["landing_distance"] = ep.table_first ? nlohmann::ordered_json(ep.landing_distance) : nlohmann::ordered_json();
  js["opponent_half"] = ep.table_first && ep.landing_xy.x() < 0;
  js["unstable"] = rp.unstable;
  js["strike_side"] = StrikeSideName(rp.strike_side);
  js["strike_offset"] = rp.strike_offset;
  WriteFileAtomically(a.out + "/replay.json",
                      js.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
  const std::string where = "(" + FormatDouble(c[0]) + ", " + FormatDouble(c[1]) + ", " + FormatDouble(c[2]) + ", " +
                            FormatDouble(c[3]) + ")";
  std::string outcome;
  if (!simulated) outcome = std::string("not simulated (rejected by the ") + TableTennisCheckName(rp.check) + " check)";
  else if (rp.unstable) outcome = "simulated, unstable";
  else if (!ep.hit) outcome = "simulated, no hit";
  else if (ep.table_first)
    outcome = std::string("simulated, ") + StrikeSideName(rp.strike_side) + ", lands at (" +
              FormatDouble(ep.landing_xy.x()) + ", " + FormatDouble(ep.landing_xy.y()) + "), " +
              FormatDouble(ep.landing_distance) + " m from the target";
  else
    outcome = std::string("simulated, ") + StrikeSideName(rp.strike_side) + ", " +
              (ep.floor_first ? "floor first" : "no landing");
  std::string files;
  if (tr.rows() > 0) {
    std::vector<double> t, z;
    for (Eigen::Index k = 0; k < tr.rows(); ++k) {
      t.push_back(k * dt);
      z.push_back(tr(k, 9));
    }
    const std::string what = "component " + std::to_string(o) + " at " + where + ": reward " + FormatDouble(rp.reward) +
                             (rp.success ? ", success" : ", no success");
    PlotSeries(a.out + "/ball_height", {{o, t, z}}, "ball height, " + what, "time [s]", "ball z [m]");
    Series joints;
    for (int j = 0; j < 7; ++j) {
      std::vector<double> q(tr.col(j).data(), tr.col(j).data() + tr.rows());
      joints.emplace_back(j, t, q);
    }
    PlotSeries(a.out + "/joints", joints, "joint positions q1..q7 (one colour each), " + what, "time [s]", "q [rad]");
    files = ", ball_height.png, joints.png (and .svg)";
  }
  if (tr.rows() > 0 && render::Available()) {
    // Frames from the "side" camera, with the target's success disk on the table top: every 0.05 s for the
    // animation (half size, real time), six evenly spaced from the start to just after the landing (or to the
    // end without one) for the strip.
    render::Offscreen view(tt.model());
    render::Marker target;
    target.position = Eigen::Vector3d(c[0], c[1], 0.771);
    target.radius = tt.success_distance();
    target.half_height = 0.001;
    const std::vector<render::Marker> markers = {target};
    auto frame = [&](Eigen::Index k) {
      return render::Downscale2(view.Render(
          tt.StateQpos(tr.row(k).head<7>().transpose(), tr.row(k).segment<3>(7).transpose()), {}, "side", markers));
    };
    const Eigen::Index n = tr.rows();
    const Eigen::Index every = std::max<Eigen::Index>(1, static_cast<Eigen::Index>(std::lround(0.05 / dt)));
    std::vector<render::Image> frames, strip;
    for (Eigen::Index k = 0; k < n; k += every) frames.push_back(frame(k));
    const Eigen::Index last = ep.landing_step >= 0
                                  ? std::min<Eigen::Index>(n - 1, ep.landing_step + static_cast<Eigen::Index>(0.1 / dt))
                                  : n - 1;
    for (int i = 0; i < 6; ++i) strip.push_back(frame(last * i / 5));
    WriteFileAtomically(a.out + "/strike.gif", render::EncodeGif(frames, 5));
    WriteFileAtomically(a.out + "/strike_strip.png", render::EncodePng(render::Strip(strip)));
    files += ", strike.gif, strike_strip.png";
  }
  std::printf("component %d at context %s: %s, reward %s, %s\n", o, where.c_str(), outcome.c_str(),
              FormatDouble(rp.reward).c_str(), rp.success ? "success" : "no success");
  std::printf("results in %s/: trajectory.csv, replay.json%s\n", a.out.c_str(), files.c_str());
  return 0;
}

}  // namespace

int CmdReplay(const ReplayOptions& a) {
  RequireInputFile("--model", a.model);
  const std::unique_ptr<Task> task = WithExitCode(kExitUsage, [&] { return MakeTask(a.task); });
  const auto* bp = dynamic_cast<const Beerpong*>(task.get());
  const auto* tt = dynamic_cast<const TableTennis*>(task.get());
  if (!bp && !tt)
    throw ExitError(kExitUsage, "--task = '" + a.task +
                                    "': replay is written for the beer-pong tasks (beerpong, "
                                    "beerpong-corrected) and the table-tennis tasks (table-tennis-4d)");
  const Mixture model = LoadMixtureModel(a.model, *task, a.task);
  // The context: m comma-separated numbers.
  std::vector<double> values;
  WithExitCode(kExitUsage, [&] {
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = a.context.find(',', start);
      const std::string item = a.context.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      values.push_back(ParseDouble("--context[" + std::to_string(values.size()) + "]", item));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    MOEPS_REQUIRE(static_cast<int>(values.size()) == task->context_dim(), "--context", "'" + a.context + "'",
                  "must hold " + std::to_string(task->context_dim()) + " comma-separated numbers");
    return 0;
  });
  const Eigen::VectorXd c = Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
  if (a.component >= model.size())
    throw ExitError(kExitUsage, "--component = " + std::to_string(a.component) + ": the model has " +
                                    std::to_string(model.size()) + " components (0.." +
                                    std::to_string(model.size() - 1) + ")");
  int o = a.component;
  Eigen::VectorXd theta;
  if (o >= 0) {
    theta = model.expert(o).gain() * c + model.expert(o).offset();
  } else {
    Rng rng(static_cast<std::uint64_t>(a.seed));
    std::vector<int> comp;
    theta = model.Act(c.transpose(), rng, true, &comp).row(0).transpose();
    o = comp[0];
  }
  if (tt) return ReplayTableTennis(a, *tt, values, c, theta, o);
  MakeDirectories(a.out);
  const Beerpong::Trace tr = bp->Replay(c, theta);
  std::ostringstream csv;
  csv << "t,q1,q2,q3,q4,q5,q6,q7,ball_x,ball_y,ball_z,torque_sq\n";
  for (std::size_t k = 0; k < tr.time.size(); ++k) {
    csv << FormatDouble(tr.time[k]);
    for (int j = 0; j < 7; ++j) csv << ',' << FormatDouble(tr.q[k][j]);
    for (int j = 0; j < 3; ++j) csv << ',' << FormatDouble(tr.ball[k][j]);
    csv << ',' << FormatDouble(tr.torque_sq[k]) << '\n';
  }
  WriteFileAtomically(a.out + "/trajectory.csv", csv.str());
  nlohmann::ordered_json js = ReplayHeader(a, values, o, theta);
  js["simulated"] = !tr.time.empty();
  js["steps"] = tr.time.size();
  js["reward"] = tr.reward;
  js["success"] = tr.success;
  js["in_cup"] = tr.in_cup;
  js["touched"] = tr.touched;
  js["table_contact"] = tr.table_contact;
  js["unstable"] = tr.unstable;
  WriteFileAtomically(a.out + "/replay.json",
                      js.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
  if (!tr.time.empty()) {
    std::vector<double> z;
    for (const Eigen::Vector3d& b : tr.ball) z.push_back(b.z());
    const std::string what = "component " + std::to_string(o) + " at (" + FormatDouble(c[0]) + ", " +
                             FormatDouble(c[1]) + "): reward " + FormatDouble(tr.reward) +
                             (tr.success ? ", in the cup" : ", missed");
    PlotSeries(a.out + "/ball_height", {{o, tr.time, z}}, "ball height, " + what, "time [s]", "ball z [m]");
    std::vector<std::tuple<int, std::vector<double>, std::vector<double>>> joints;
    for (int j = 0; j < 7; ++j) {
      std::vector<double> q;
      for (const auto& qk : tr.q) q.push_back(qk[j]);
      joints.emplace_back(j, tr.time, q);
    }
    PlotSeries(a.out + "/joints", joints, "joint positions q1..q7 (one colour each), " + what, "time [s]", "q [rad]");
  }
  std::string rendered;
  if (!tr.time.empty() && render::Available()) {
    // Frames from the "side" camera: every 0.1 s for the animation (half size), six evenly spaced for the strip.
    render::Offscreen view(bp->model());
    const std::vector<Eigen::Vector3d> cup = {Beerpong::CupPosition(Eigen::Vector2d(c[0], c[1]))};
    std::vector<render::Image> frames, strip;
    const std::size_t n = tr.time.size(), every = 20;  // 20 steps of 5 ms
    for (std::size_t k = 0; k < n; k += every)
      frames.push_back(render::Downscale2(view.Render(bp->StateQpos(tr.q[k], tr.ball[k]), cup, "side")));
    for (int i = 0; i < 6; ++i) {
      const std::size_t k = (n - 1) * static_cast<std::size_t>(i) / 5;
      strip.push_back(render::Downscale2(view.Render(bp->StateQpos(tr.q[k], tr.ball[k]), cup, "side")));
    }
    WriteFileAtomically(a.out + "/throw.gif", render::EncodeGif(frames, 10));
    WriteFileAtomically(a.out + "/throw_strip.png", render::EncodePng(render::Strip(strip)));
    rendered = ", throw.gif, throw_strip.png";
  }
  std::printf("component %d at context (%s, %s): %s, reward %s, %s\n", o, FormatDouble(c[0]).c_str(),
              FormatDouble(c[1]).c_str(), tr.time.empty() ? "not simulated (rejected before simulation)" : "simulated",
              FormatDouble(tr.reward).c_str(), tr.success ? "ball in the cup" : "no success");
  std::printf("results in %s/: trajectory.csv, replay.json%s%s\n", a.out.c_str(),
              tr.time.empty() ? "" : ", ball_height.png, joints.png (and .svg)", rendered.c_str());
  return 0;
}

}  // namespace moeps::cli
