// `moeps train --method ladips`: LaDiPS as RECONSTRUCTED from the SVSL paper's description
// (objectives/ladips_step.h; not the authors' algorithm), with SVSL's evaluation protocol and pictures (its model
// is a moeps::Mixture, so `moeps eval` reads its model.txt).
#pragma once

#include <string>

#include "cli.h"
#include "moeps/models/mixture.h"
#include "moeps/rollouts/task.h"

namespace moeps::cli {

bool IsLadipsCheckpointFile(const std::string& path);
// True if a run's config.txt is a LaDiPS config; then LadipsConfigTask reads its task.
bool IsLadipsConfigText(const std::string& text);
std::string LadipsConfigTask(const std::string& text, const std::string& source);

int CmdTrainLadips(const TrainOptions& options);
// The mixture of a LaDiPS checkpoint (std::invalid_argument if it is damaged or of another task).
Mixture LoadLadipsCheckpointModel(const std::string& path, const Task& task);

}  // namespace moeps::cli
