// `moeps train --method ladips` (ladips.h): the reconstruction's metrics and the shared baseline run
// (baseline_run.h).
#include "ladips.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "baseline_run.h"
#include "moeps/objectives/ladips_trainer.h"

namespace moeps::cli {

namespace {

constexpr const char* kLadipsCsvHeader =
    "iteration,env_samples,mean_reward,success_rate,options,experts_updated,experts_kept,experts_rejected,"
    "mean_effective_samples,mean_expert_kl,mean_r_squared,eta,omega,gating_kl,gating_entropy,gating_entropy_min,"
    "gating_error,value_spread,rejected_total,dual_evaluations,test_reward,test_success,seconds_rollouts,seconds_step,seconds";

std::string Num(double v) {
  if (!std::isfinite(v)) return "";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

struct LadipsRun {
  using Config = LadipsConfig;
  using Trainer = LadipsTrainer;
  using Samples = LadipsSamples;
  static constexpr const char* kName = "LaDiPS (reconstruction)";
  static constexpr const char* kMethod = "ladips";
  static constexpr bool kParallelStep = true;  // the options' updates run on --threads
  static constexpr const char* kCsvHeader = kLadipsCsvHeader;
  static std::string CsvRow(const LadipsIterationSummary& s, long env_samples, long rejected, const TestSetResult* test,
                            double seconds) {
    const LadipsStepSummary& st = s.step;
    std::ostringstream os;
    os << s.iteration << ',' << env_samples << ',' << Num(s.mean_reward) << ',' << Num(s.success) << ',' << st.options
       << ',' << st.experts_updated << ',' << st.experts_kept << ',' << st.experts_rejected << ','
       << Num(st.mean_effective_samples) << ',' << Num(st.mean_expert_kl) << ',' << Num(st.mean_r_squared) << ','
       << Num(st.eta) << ',' << Num(st.omega) << ',' << Num(st.gating_kl) << ',' << Num(st.gating_entropy_after) << ','
       << Num(st.gating_entropy_min) << ',' << Num(st.gating_error) << ',' << Num(st.value_spread) << ',' << rejected
       << ',' << st.solver.evaluations << ',' << (test ? Num(test->mean_reward) : "") << ','
       << (test ? Num(test->success_rate) : "") << ',' << Num(s.seconds_rollouts) << ',' << Num(s.seconds_step) << ','
       << Num(seconds);
    return os.str();
  }
};

}  // namespace

bool IsLadipsCheckpointFile(const std::string& path) { return LadipsTrainer::IsCheckpointFile(path); }

bool IsLadipsConfigText(const std::string& text) { return text.rfind(LadipsConfig::kHeader, 0) == 0; }

std::string LadipsConfigTask(const std::string& text, const std::string& source) {
  LadipsConfig c;
  c.ApplyText(text, source);
  return c.task;
}

int CmdTrainLadips(const TrainOptions& a) { return CmdTrainBaseline<LadipsRun>(a); }

Mixture LoadLadipsCheckpointModel(const std::string& path, const Task& task) {
  return LoadBaselineCheckpointModel<LadipsRun>(path, task);
}

}  // namespace moeps::cli
