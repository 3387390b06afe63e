// `moeps train --method diskill|bbrl` (Di-SkilL and its BBRL baseline on any task), `moeps eval` of their models
// (the paper's protocol), and `moeps report` (seeds aggregated as the paper does: interquartile mean with a 95 %
// stratified-bootstrap interval).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cli.h"
#include "moeps/models/statistics.h"
#include "moeps/models/deep_mixture.h"
#include "moeps/rollouts/task.h"

namespace moeps::cli {

// True if the file starts with the magic line of a Di-SkilL model (models/deep_mixture.h) or checkpoint.
bool IsDeepMixtureFile(const std::string& path);
bool IsDiskillCheckpointFile(const std::string& path);

int CmdTrainDiskill(const TrainOptions& options);
// `moeps eval` for a Di-SkilL/BBRL model.txt or checkpoint.txt.
int CmdEvalDiskill(const EvalOptions& options);

// The evaluation protocol of Di-SkilL (its paper, Sec. 4 and App. D) on `contexts` contexts from the task's
// p(c) (SampleTaskContexts, from Rng(seed)): the gating pi(o|c) normalised over those contexts (the reference's
// batch normaliser), o ~ pi(o|c), theta = mu_o(c) executed. Expert usage from `usage_contexts` further
// contexts: pi(o) ~ mean_c pi(o|c) and the share of contexts with at least two experts above 5 % gating, both
// with the energies normalised over those contexts.
struct DiskillEvaluation {
  int contexts = 0, usage_contexts = 0;
  double mean_return = 0, success_rate = 0;
  long unstable = 0, not_simulated = 0;
  Eigen::VectorXd usage;           // pi(o), K
  Eigen::VectorXi drawn;           // how often each expert was drawn on the test contexts, K
  double two_experts_share = 0;    // contexts with >= 2 experts above 5 % gating
  double mean_active_experts = 0;  // experts above 5 % gating per context
  Eigen::MatrixXd test_contexts;   // contexts x m
  std::vector<int> drawn_expert;   // per test context
  Eigen::VectorXd returns;         // per test context
  std::string Table() const;
  std::string Json() const;  // one line
};
using DiskillBatchEvaluate =
    std::function<void(const Eigen::MatrixXd& contexts, const Eigen::MatrixXd& theta, TaskOutcome* out)>;
DiskillEvaluation EvaluateDiskill(DeepMixture& model, const Task& task, int contexts, int usage_contexts,
                                  std::uint64_t seed, const DiskillBatchEvaluate& evaluate);

// ---------------------------------------------------------------- moeps report
struct ReportOptions {
  std::vector<std::string> runs;       // run directories (metrics.csv; config.txt names method and task)
  std::string column = "test_reward";  // the metrics.csv column aggregated
  std::string out;                     // output directory
  int points = 100;                    // grid points of the curves
  int reps = 50000;                    // bootstrap replicates of the final table (curves: reps / 25, >= 200)
  std::int64_t seed = 0;               // the bootstrap's stream
};
int CmdReport(const ReportOptions& options);

}  // namespace moeps::cli
