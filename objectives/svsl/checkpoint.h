// The SVSL trainer's checkpoint: a text file holding everything a run needs to continue bit-identically (the
// config, the counters, the model, every replay buffer and warm start; every number with 17 significant
// digits). SvslTrainer::SerializeCheckpoint / LoadCheckpoint write and read it (checkpoint.cc). Layout:
//   moeps-svsl-checkpoint <version>
//   config <lines>         followed by the config's "key = value" lines
//   iteration, env_samples, removed_rejected, components_created, prior_started, finished   (one line each)
//   warm_prior, frozen_prior, deleted <n> (the messages as '#' lines)
//   model <lines>          followed by the mixture's own text format
//   per component: state <o> <updates> <rejected>, last_reward, warm, component_buffer, context_buffer
//   end
#pragma once

namespace moeps {

constexpr const char* kSvslCheckpointMagic = "moeps-svsl-checkpoint";
constexpr int kSvslCheckpointVersion = 1;

}  // namespace moeps
