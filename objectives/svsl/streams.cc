#include "moeps/objectives/svsl/streams.h"

namespace moeps {

namespace {

std::uint64_t Mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t iteration, std::uint64_t component, std::uint64_t purpose) {
  return Mix(Mix(Mix(Mix(seed) ^ iteration) ^ component) ^ purpose);
}

}  // namespace moeps
