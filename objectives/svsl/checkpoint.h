// The SVSL trainer's checkpoint: a text file holding everything a run needs to continue bit-identically (the
// task's name, the run settings, the config, the counters, the model, every replay buffer and warm start;
// every number with 17 significant digits). SvslTrainer::SerializeCheckpoint / LoadCheckpoint write and read
// it (checkpoint.cc). Layout:
//   moeps-svsl-checkpoint <version>
//   # integrity: ...       (a comment naming the checksum algorithm)
//   task <name>            the task the run trains on; a resume for another task is refused
//   seed, threads, checkpoint_every <value>   the run settings (config.h: SvslRunSettings)
//   config <lines>         followed by the config's "key = value" lines
//   iteration, env_samples, removed_rejected, components_created, prior_started, finished   (one line each)
//   warm_prior, frozen_prior, deleted <n> (the messages as '#' lines)
//   model <lines>          followed by the mixture's own text format
//   per component: state <o> <updates> <rejected>, last_reward, warm, component_buffer, context_buffer
//   end
//   checksum fnv1a64 <16 lower-case hex digits>
// Integrity: the last line carries the 64-bit FNV-1a hash (offset basis 0xcbf29ce484222325, prime
// 0x100000001b3, over bytes) of every byte of the file before that line. Loading refuses a file whose last line
// is not a complete checksum line ("truncated", naming the line) and a file whose hash differs ("checksum
// mismatch: the file was altered or damaged") before it parses anything else. The hash detects accidental
// damage and hand edits; it is not a signature.
#pragma once

#include <cstdint>
#include <string>

#include "moeps/common/checksum.h"  // Fnv1a64, CheckpointChecksumLine

namespace moeps {

constexpr const char* kSvslCheckpointMagic = "moeps-svsl-checkpoint";
constexpr int kSvslCheckpointVersion = 3;  // 2: task, run settings and checksum lines; 3: in_region per buffer row

}  // namespace moeps
