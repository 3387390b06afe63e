// Rng: the one source of randomness in moeps. A seed fixes every draw. The engine is std::mt19937_64
// (fully specified by the standard); uniform and normal variates are produced here, not by <random>'s
// distributions (whose algorithms differ between standard libraries), so a seed gives the same numbers
// with every compiler.
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>

namespace moeps {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : engine_(seed) {}

  // Uniform on [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // Uniform integer in [0, n), n >= 1 (rejection sampling, no modulo bias).
  std::uint64_t UniformInt(std::uint64_t n);
  // Standard normal (Marsaglia's polar method; the spare variate is kept).
  double Normal();
  // rows x cols matrix of standard normals, filled row by row.
  Eigen::MatrixXd StandardNormal(int rows, int cols);
  // An independent generator for a sub-task (e.g. one per worker), derived deterministically.
  Rng Split();

  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// The seed of an independent random stream for (seed, iteration, component, purpose): splitmix64's finaliser
// over the four in turn. Trainers draw every number from such streams, so results do not depend on the order
// or the threads in which the streams are used, and a resumed run draws the same numbers.
std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t iteration, std::uint64_t component, std::uint64_t purpose);

}  // namespace moeps
