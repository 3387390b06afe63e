// `moeps train` and `moeps eval` (see train.cc).
#pragma once

#include <string>
#include <vector>

#include "moeps/models/mixture.h"
#include "moeps/rollouts/skill_eval.h"
#include "moeps/rollouts/task.h"

namespace moeps::cli {

int CmdTrain(const std::vector<std::string>& args);
int CmdEval(const std::vector<std::string>& args);
// The evaluation protocol plus the pictures (coverage, success heat map, postures for the planar reacher) in dir.
SkillEvalReport EvaluateAndDraw(const Mixture& model, const Task& task, const SkillEvalOptions& options,
                                const std::string& dir, bool pictures);

}  // namespace moeps::cli
