// Seed-derived random streams of the SVSL trainer: every random draw of a training run comes from a stream
// whose seed is derived from (run seed, iteration, component, purpose), so results do not depend on the thread
// count or on the order in which components are processed, and a resumed run draws the same numbers.
#pragma once

#include <cstdint>

#include "moeps/models/random.h"  // StreamSeed

namespace moeps {

// What a stream is drawn for (the fourth input of StreamSeed).
enum StreamPurpose : std::uint64_t {
  kComponentSamples = 1,
  kContextSamples = 2,
  kFillComponent = 3,
  kFillContext = 4,
  kInit = 5,
  kPriorSamples = 6,
  kPriorComponentSamples = 7
};

}  // namespace moeps
