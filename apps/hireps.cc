// `moeps train --method hireps` (hireps.h): HiREPS's metrics and the shared baseline run (baseline_run.h).
#include "hireps.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "baseline_run.h"
#include "moeps/objectives/hireps_trainer.h"

namespace moeps::cli {

namespace {

constexpr const char* kHirepsCsvHeader =
    "iteration,env_samples,mean_reward,success_rate,options,eta,xi,kl,responsibility_entropy,entropy_bound,"
    "feature_error,deleted,kept,rejected_total,dual_evaluations,test_reward,test_success,seconds_rollouts,"
    "seconds_step,seconds";

std::string Num(double v) {
  if (!std::isfinite(v)) return "";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string CsvRow(const HirepsIterationSummary& s, long env_samples, long rejected, const TestSetResult* test,
                   double seconds) {
  const HirepsStepSummary& st = s.step;
  std::ostringstream os;
  os << s.iteration << ',' << env_samples << ',' << Num(s.mean_reward) << ',' << Num(s.success) << ','
     << st.options_after << ',' << Num(st.eta) << ',' << Num(st.xi) << ',' << Num(st.kl) << ',' << Num(st.entropy_after)
     << ',' << Num(st.entropy_bound) << ',' << Num(st.feature_error) << ',' << st.deleted << ',' << st.kept << ','
     << rejected << ',' << st.solver.evaluations << ',' << (test ? Num(test->mean_reward) : "") << ','
     << (test ? Num(test->success_rate) : "") << ',' << Num(s.seconds_rollouts) << ',' << Num(s.seconds_step) << ','
     << Num(seconds);
  return os.str();
}

struct HirepsRun {
  using Config = HirepsConfig;
  using Trainer = HirepsTrainer;
  using Samples = HirepsSamples;
  static constexpr const char* kName = "HiREPS";
  static constexpr const char* kMethod = "hireps";
  // HiREPS's step is one joint dual and weighted fits (milliseconds per iteration on beer pong): serial.
  static constexpr bool kParallelStep = false;
  static constexpr const char* kCsvHeader = kHirepsCsvHeader;
  static std::string CsvRow(const HirepsIterationSummary& s, long env_samples, long rejected, const TestSetResult* test,
                            double seconds) {
    return moeps::cli::CsvRow(s, env_samples, rejected, test, seconds);
  }
};

}  // namespace

bool IsHirepsCheckpointFile(const std::string& path) { return HirepsTrainer::IsCheckpointFile(path); }

bool IsHirepsConfigText(const std::string& text) { return text.rfind(HirepsConfig::kHeader, 0) == 0; }

std::string HirepsConfigTask(const std::string& text, const std::string& source) {
  HirepsConfig c;
  c.ApplyText(text, source);
  return c.task;
}

int CmdTrainHireps(const TrainOptions& a) { return CmdTrainBaseline<HirepsRun>(a); }

Mixture LoadHirepsCheckpointModel(const std::string& path, const Task& task) {
  return LoadBaselineCheckpointModel<HirepsRun>(path, task);
}

}  // namespace moeps::cli
