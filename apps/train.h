// `moeps train` and `moeps eval` (see train.cc).
#pragma once

#include <string>
#include <vector>

#include "cli.h"
#include "moeps/models/mixture.h"
#include "moeps/rollouts/skill_eval.h"
#include "moeps/rollouts/task.h"

namespace moeps::cli {

int CmdTrain(const TrainOptions& options);
int CmdEval(const EvalOptions& options);
// `moeps replay`: one episode of the model at one context (beer pong, table tennis), its trajectories as CSV and
// pictures.
int CmdReplay(const ReplayOptions& options);
// A model whose sizes do not match the task (a model trained for another task): ExitError(3) naming both.
void RequireModelFitsTask(const Mixture& model, const Task& task, const std::string& model_path,
                          const std::string& task_name);
// The result of EvaluateAndDraw: the protocol's report and, for the table-tennis tasks, the landing statistics
// of the same draws (train.cc, TableTennisLandings); table and json hold both.
struct EvalResult {
  SkillEvalReport report;
  std::string table;  // report.Table() and the task's own lines
  std::string json;   // report.Json() with the task's own object ("table_tennis"), one line
};
// The evaluation protocol plus the pictures (coverage, success heat map, postures for the planar reacher, ball
// heights for beer pong, landing points for table tennis) in dir.
EvalResult EvaluateAndDraw(const Mixture& model, const Task& task, const SkillEvalOptions& options,
                           const std::string& dir, bool pictures);

}  // namespace moeps::cli
