// `moeps train --method hireps`: episodic HiREPS (objectives/hireps_trainer.h), the SVSL papers' baseline, with
// SVSL's evaluation protocol and pictures (its model is a moeps::Mixture, so `moeps eval` reads its model.txt).
#pragma once

#include <string>

#include "cli.h"
#include "moeps/models/mixture.h"
#include "moeps/rollouts/task.h"

namespace moeps::cli {

bool IsHirepsCheckpointFile(const std::string& path);
// True if a run's config.txt is a HiREPS config; then HirepsConfigTask reads its task.
bool IsHirepsConfigText(const std::string& text);
std::string HirepsConfigTask(const std::string& text, const std::string& source);

int CmdTrainHireps(const TrainOptions& options);
// The mixture of a HiREPS checkpoint (std::invalid_argument if it is damaged or of another task).
Mixture LoadHirepsCheckpointModel(const std::string& path, const Task& task);

}  // namespace moeps::cli
