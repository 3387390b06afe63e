// Seed-derived random streams of the SVSL trainer: every random draw of a training run comes from a stream
// whose seed is derived from (run seed, iteration, component, purpose), so results do not depend on the thread
// count or on the order in which components are processed, and a resumed run draws the same numbers.
#pragma once

#include <cstdint>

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

// The seed of the random stream for (seed, iteration, component, purpose): splitmix64 over the four.
std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t iteration, std::uint64_t component, std::uint64_t purpose);

}  // namespace moeps
